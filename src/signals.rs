//! The signals of one control evaluation: the measured state in chained form, the reference,
//! and the planner's output. Computed in one place and shared by the continuous simulation and
//! the sampled-data controller, so (17) is evaluated by the same code in both.

use nalgebra::{Vector2, Vector3};

use crate::chained::{chained_rate, t1_with, velocity_to_chained, HeadingTrig};
use crate::planner::{KinematicPlanner, Plan};
use crate::plant::Measurement;
use crate::reference::ChainedRef;

/// Everything a dynamic controller may use at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signals {
    /// Measured configuration q.
    pub q: Vector3<f64>,
    /// Measured velocities v.
    pub v: Vector2<f64>,
    /// X = T1(q)
    pub x: Vector3<f64>,
    /// X' from the chained kinematics (11) under the measured u
    pub x_dot: Vector3<f64>,
    /// u = T2^-1(q) v
    pub u: Vector2<f64>,
    /// The reference in chained form at this instant.
    pub reference: ChainedRef,
    /// The planner's output.
    pub plan: Plan<3>,
}

impl Signals {
    /// Transform the measurement, evaluate the planner. `trig` holds sin/cos of `m.q[2]`.
    #[inline(always)]
    pub fn compute<K: KinematicPlanner<3> + ?Sized>(
        m: &Measurement,
        trig: HeadingTrig,
        reference: ChainedRef,
        planner: &K,
    ) -> Self {
        let x = t1_with(&m.q, trig);
        let u = velocity_to_chained(x[1], &m.v);
        let x_dot = chained_rate(&x, &u);
        let plan = planner.plan(&x, &x_dot, &reference);
        Self {
            q: m.q,
            v: m.v,
            x,
            x_dot,
            u,
            reference,
            plan,
        }
    }

    /// u_e = u - u*.
    #[inline(always)]
    pub fn u_e(&self) -> Vector2<f64> {
        self.u - self.plan.u_star
    }
}
