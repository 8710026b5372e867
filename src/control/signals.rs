//! The signals of one control evaluation: the measured state in chained form, the reference,
//! and the planner's output. Computed in one place and shared by the continuous simulation and
//! the sampled-data controller, so (17) is evaluated by the same code in both.

use nalgebra::{SVector, Vector2};

use crate::chained::unicycle::chained_rate;
use crate::chart::{ChartPoint, InputMatrix};
use crate::planner::{KinematicPlanner, Plan};
use crate::plant::Measurement;
use crate::reference::ChainedRef;

/// Everything a dynamic controller may use at one instant, for a chain of length `N` (3 for the
/// unicycle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signals<const N: usize = 3> {
    /// Measured configuration q.
    pub q: SVector<f64, N>,
    /// Measured velocities v.
    pub v: Vector2<f64>,
    /// X = T1(q)
    pub x: SVector<f64, N>,
    /// X' from the chained kinematics (11) under the measured u
    pub x_dot: SVector<f64, N>,
    /// u = T2^-1(q) v
    pub u: Vector2<f64>,
    /// The input map v = T2 u of the chart, for B2^+
    pub input: InputMatrix,
    /// The reference in chained form at this instant.
    pub reference: ChainedRef<N>,
    /// The planner's output.
    pub plan: Plan<N>,
}

impl<const N: usize> Signals<N> {
    /// The measurement `m` in its chart (`point`, from [`crate::Reference::chart_point`]),
    /// the reference in the same chart, and the planner's output.
    #[inline(always)]
    pub fn compute<K: KinematicPlanner<N> + ?Sized>(
        m: &Measurement<N>,
        point: ChartPoint<N>,
        reference: ChainedRef<N>,
        planner: &K,
    ) -> Self {
        let ChartPoint { x, u, input } = point;
        let x_dot = chained_rate(&x, &u);
        let plan = planner.plan(&x, &x_dot, &reference);
        Self {
            q: m.q,
            v: m.v,
            x,
            x_dot,
            u,
            input,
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
