//! Traction: the tyre friction coefficient a run needs at each wheel.
//!
//! The reduced model (29) assumes the wheels roll without slipping; a real tyre transmits a
//! ground force only up to mu times its normal load. For the unicycle with its centre of mass
//! on the axle midpoint (casters carrying no load), each wheel carries m0 g / 2. Wheel i pushes
//! along the heading with tau_i / R (a massless wheel), and the two wheels together hold the
//! chassis on its curved path with the lateral force m0 v1 v2 (the centripetal force; lateral
//! forces on the axle make no yaw moment, so how they split is not fixed by the model: an even
//! split is taken). The friction coefficient wheel i needs is then
//!
//! mu_i(t) = sqrt((tau_i / R)^2 + (m0 v1 v2 / 2)^2) / (m0 g / 2).
//!
//! A run is feasible on a floor of friction mu only if max_t mu_i(t) < mu for both wheels. The
//! start-up transient of a tracking controller is mostly yaw (opposite wheel torques), so the
//! chassis acceleration a / g alone understates the need.

use crate::error::{Error, Result};
use crate::validate;

/// Standard gravity \[m/s^2\].
pub const GRAVITY: f64 = 9.81;

/// The friction coefficient one wheel needs over a run: its peak and when.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelTraction {
    /// max_t mu_i(t)
    pub peak: f64,
    /// the first recorded time of that peak \[s\]
    pub time: f64,
}

/// The friction coefficient each wheel needs: [right wheel (tau1), left wheel (tau2)].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Traction {
    /// per wheel
    pub wheels: [WheelTraction; 2],
}

impl Traction {
    /// From a run's columns: t (N), v (N x 2, row-major [v1, v2]) and the applied torques
    /// tau_applied (N x 2), for a robot of mass `mass` \[kg\] and wheel radius `wheel_radius`
    /// \[m\].
    ///
    /// # Errors
    ///
    /// [`Error::Length`] naming `v` or `tau_applied`; [`Error::NonPositive`] naming `mass` or
    /// `wheel_radius`; [`Error::Invalid`] for an empty run.
    pub fn compute(
        t: &[f64],
        v: &[f64],
        tau_applied: &[f64],
        mass: f64,
        wheel_radius: f64,
    ) -> Result<Self> {
        let n = t.len();
        if n == 0 {
            return Err(Error::Invalid {
                field: "trajectory".into(),
                reason: "is empty".into(),
            });
        }
        validate::length("v", v.len(), 2 * n)?;
        validate::length("tau_applied", tau_applied.len(), 2 * n)?;
        validate::positive("mass", mass)?;
        validate::positive("wheel_radius", wheel_radius)?;
        let normal = mass * GRAVITY / 2.0;
        let mut wheels = [WheelTraction::default(); 2];
        for k in 0..n {
            let lateral = mass * v[2 * k] * v[2 * k + 1] / 2.0;
            for (i, w) in wheels.iter_mut().enumerate() {
                let longitudinal = tau_applied[2 * k + i] / wheel_radius;
                let mu = longitudinal.hypot(lateral) / normal;
                if mu.is_nan() && !w.peak.is_nan() {
                    // a non-finite torque or speed: the need is unknown, not zero
                    *w = WheelTraction {
                        peak: f64::NAN,
                        time: t[k],
                    };
                } else if mu > w.peak {
                    *w = WheelTraction {
                        peak: mu,
                        time: t[k],
                    };
                }
            }
        }
        Ok(Self { wheels })
    }

    /// From a log, for a robot of mass `mass` and wheel radius `wheel_radius`.
    ///
    /// # Errors
    ///
    /// As [`Traction::compute`].
    pub fn from_log(log: &crate::sim::log::Log, mass: f64, wheel_radius: f64) -> Result<Self> {
        Self::compute(&log.t, &log.v, &log.tau_applied, mass, wheel_radius)
    }

    /// The larger of the two wheels' peaks.
    pub fn peak(&self) -> f64 {
        self.wheels[0].peak.max(self.wheels[1].peak)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_forces_give_known_coefficients() {
        // m = 0.5, R = 0.1: normal load 2.4525 N per wheel
        let t = [0.0, 1.0, 2.0];
        // record 0: pure yaw torque 0.1 N m per wheel -> 1 N, mu = 1 / 2.4525
        // record 1: straight at 2 m/s, no torque -> 0
        // record 2: a turn v1 v2 = 2 (lateral 0.5 N per wheel) and 0.03 N m (0.3 N)
        let v = [0.0, 0.0, 2.0, 0.0, 2.0, 1.0];
        let tau = [0.1, -0.1, 0.0, 0.0, 0.03, 0.03];
        let tr = Traction::compute(&t, &v, &tau, 0.5, 0.1).unwrap();
        let normal = 0.5 * GRAVITY / 2.0;
        assert!((tr.wheels[0].peak - 1.0 / normal).abs() < 1e-12);
        assert_eq!(tr.wheels[0].time, 0.0);
        assert!((tr.wheels[1].peak - 1.0 / normal).abs() < 1e-12);
        let turn = (0.3f64.powi(2) + 0.5f64.powi(2)).sqrt() / normal;
        assert!(turn < 1.0 / normal);
        assert!((tr.peak() - 1.0 / normal).abs() < 1e-12);
        assert!(Traction::compute(&t, &v[..4], &tau, 0.5, 0.1).is_err());
        assert!(Traction::compute(&t, &v, &tau, 0.0, 0.1).is_err());
    }
}
