//! The true dynamics of any [`ChainedSystem`]: its kinematics (4) and reduced dynamics (5)
//! with the real-world options every plant has (a sinusoidal disturbance, viscous friction, a
//! torque limit). A new robot that implements [`ChainedSystem`] is a [`Plant`] through this,
//! without writing its dynamics twice.

use nalgebra::Vector2;

use super::{Plant, PlantState, SinusoidalDisturbance};
use crate::chained::unicycle::HeadingTrig;
use crate::chained::ChainedSystem;
use crate::error::Result;
use crate::validate;

/// The true robot of a [`ChainedSystem`] `S` with `N` coordinates:
///
/// ```text
/// q' = S(q) v,
/// M1(q) v' + C1(q, v) v = B1(q) sat(tau) - d(t) - D v,
/// ```
///
/// M1, C1, B1 from `S` with its true [`ChainedSystem::Inertia`], d(t) a
/// [`SinusoidalDisturbance`], D = diag(d1, d2) >= 0 viscous friction on v and sat each torque
/// clipped to [-limit, limit] when a limit is set ([`Plant::applied_torque`];
/// [`Plant::derivative`] takes the torque it returns, so a caller of `derivative` applies the
/// limit first). M1 must be invertible where the robot goes (it is symmetric positive
/// definite for a mechanical system); the 2 x 2 system is solved in closed form.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemDynamics<S: ChainedSystem<N>, const N: usize> {
    system: S,
    inertia: S::Inertia,
    disturbance: SinusoidalDisturbance,
    friction: Vector2<f64>,
    torque_limit: Option<f64>,
}

impl<S: ChainedSystem<N>, const N: usize> SystemDynamics<S, N> {
    /// A plant from validated parameters; no friction and no torque limit.
    pub fn new(system: S, inertia: S::Inertia, disturbance: SinusoidalDisturbance) -> Self {
        Self {
            system,
            inertia,
            disturbance,
            friction: Vector2::zeros(),
            torque_limit: None,
        }
    }

    /// Viscous friction D = diag(d1, d2) on v, both finite and >= 0.
    ///
    /// # Errors
    ///
    /// [`crate::Error::Negative`] or [`crate::Error::NonFinite`] naming `robot.friction[i]`.
    pub fn with_friction(mut self, friction: [f64; 2]) -> Result<Self> {
        self.friction = super::friction("robot.friction", friction)?;
        Ok(self)
    }

    /// Each torque is clipped to [-limit, limit] [N m] (limit finite and > 0), by
    /// [`Plant::applied_torque`].
    ///
    /// # Errors
    ///
    /// [`crate::Error::NonPositive`] or [`crate::Error::NonFinite`] naming `robot.torque_limit`.
    pub fn with_torque_limit(mut self, limit: f64) -> Result<Self> {
        self.torque_limit = Some(validate::positive("robot.torque_limit", limit)?);
        Ok(self)
    }

    /// The system (what a controller may know: its geometry).
    pub fn system(&self) -> &S {
        &self.system
    }

    /// The true inertial parameters (for baselines that are allowed to know them, and tests).
    pub fn inertia(&self) -> &S::Inertia {
        &self.inertia
    }

    /// The disturbance d(t).
    pub fn disturbance(&self) -> &SinusoidalDisturbance {
        &self.disturbance
    }

    /// Viscous friction coefficients [d1, d2].
    pub fn friction(&self) -> Vector2<f64> {
        self.friction
    }

    /// The torque limit, if any.
    pub fn torque_limit(&self) -> Option<f64> {
        self.torque_limit
    }

    /// The torque really applied for a command `tau` (after saturation).
    #[inline(always)]
    pub fn saturate(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        super::saturate(self.torque_limit, tau)
    }
}

impl<S: ChainedSystem<N>, const N: usize> Plant<N> for SystemDynamics<S, N> {
    /// q' = S(q) v; v' = M1^-1 (B1 tau - C1 v - d(t) - D v) (`trig` is not needed: the
    /// system's kinematics computes its own).
    #[inline(always)]
    fn derivative(
        &self,
        t: f64,
        x: &PlantState<N>,
        _trig: HeadingTrig,
        tau: &Vector2<f64>,
        dx: &mut PlantState<N>,
    ) {
        let s = &self.system;
        dx.q = s.kinematics(&x.q, &x.v);
        let m1 = s.m1(&self.inertia, &x.q);
        let c1 = s.c1(&self.inertia, &x.q, &x.v);
        let rhs = s.b1(&x.q) * tau
            - c1 * x.v
            - self.disturbance.at(t)
            - self.friction.component_mul(&x.v);
        let (a, b, c, d) = (m1[(0, 0)], m1[(0, 1)], m1[(1, 0)], m1[(1, 1)]);
        let inv_det = 1.0 / (a * d - b * c);
        dx.v = Vector2::new(
            (d * rhs[0] - b * rhs[1]) * inv_det,
            (a * rhs[1] - c * rhs[0]) * inv_det,
        );
    }

    /// The command clipped to the torque limit, if any ([`SystemDynamics::saturate`]).
    #[inline(always)]
    fn applied_torque(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        self.saturate(tau)
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Vector2, Vector3};

    use super::*;
    use crate::chained::model::{Geometry, Inertia};
    use crate::chained::Unicycle;
    use crate::plant::UnicycleDynamics;

    /// The unicycle through the generic plant is the paper's closed-form plant (a different
    /// formula: M1 diagonal inverted directly there, the 2 x 2 solve here), with disturbance,
    /// friction and a torque limit.
    #[test]
    fn the_generic_plant_of_the_unicycle_is_the_closed_form_one() {
        let (inertia, geometry) = (
            Inertia::new(0.7, 0.3).unwrap(),
            Geometry::new(0.1, 0.2).unwrap(),
        );
        let d = SinusoidalDisturbance::new([0.3, 0.1], [1.0, 2.0], [0.0, 0.5]).unwrap();
        let closed = UnicycleDynamics::new(inertia, geometry, d)
            .with_friction([0.2, 0.05])
            .unwrap()
            .with_torque_limit(3.0)
            .unwrap();
        let generic = SystemDynamics::new(Unicycle { geometry }, inertia, d)
            .with_friction([0.2, 0.05])
            .unwrap()
            .with_torque_limit(3.0)
            .unwrap();
        for (k, (q, v, tau)) in [
            ([0.3, -1.2, 0.4], [0.8, 1.1], [1.0, -2.0]),
            ([2.0, 0.5, -2.9], [-0.4, 0.2], [5.0, 0.3]),
        ]
        .into_iter()
        .enumerate()
        {
            let x = PlantState::new(Vector3::from(q), Vector2::from(v));
            let tau = Vector2::from(tau);
            let (mut a, mut b) = (x, x);
            let t = 0.7 * k as f64;
            let trig = HeadingTrig::of(x.q[2]);
            closed.derivative(t, &x, trig, &closed.applied_torque(&tau), &mut a);
            generic.derivative(t, &x, trig, &generic.applied_torque(&tau), &mut b);
            assert!(
                (a.q - b.q).norm() < 1e-15 && (a.v - b.v).norm() < 1e-12,
                "{a:?} vs {b:?}"
            );
            assert_eq!(generic.applied_torque(&tau), closed.applied_torque(&tau));
        }
    }
}
