//! The classical adaptive baseline: certainty equivalence with a regressor. In the world
//! chart h = M2 u*' + C2 u* + D2 u of (19) is linear in the unknown mass, inertia and viscous
//! friction, h = Y(X, X', u*, u*', u) theta with theta = [m, I, d1, d2], so a law that
//! estimates those four numbers needs no network.

use nalgebra::{Matrix2x4, Vector2, Vector4};

use crate::chained::model::Geometry;
use crate::control::signals::Signals;
use crate::control::{
    check_weight_len, robust_feedback, AdaptiveController, ControlOutput, NeuralGains,
};
use crate::error::{Error, Result};
use crate::validate;

/// The regressor Y with h = M2 u*' + C2 u* + D2 u = Y [m, I, d1, d2]^T in the world chart:
/// with A = [[x2^2, x2], [x2, 1]] (M2 = m A + I e1 e1^T, D2 = d1 A + d2 e1 e1^T) and
/// C2 u* = m x2' u*_1 [x2, 1],
///
/// ```text
/// Y = [ A u*' + x2' u*_1 [x2, 1]^T | [u*'_1, 0]^T | A u | [u_1, 0]^T ].
/// ```
#[inline(always)]
pub fn regressor(s: &Signals) -> Matrix2x4<f64> {
    let x2 = s.x[1];
    let x2_dot = s.x_dot[1];
    let (us, us_dot, u) = (s.plan.u_star, s.plan.u_star_dot, s.u);
    let a = |w: &Vector2<f64>| Vector2::new(x2 * x2 * w[0] + x2 * w[1], x2 * w[0] + w[1]);
    let mass = a(&us_dot) + Vector2::new(x2, 1.0) * (x2_dot * us[0]);
    let du = a(&u);
    Matrix2x4::new(
        mass[0], us_dot[0], du[0], u[0], //
        mass[1], 0.0, du[1], 0.0,
    )
}

/// tau = B2^+ [Y theta^ - k1 u_e - k2 sgn(u_e) - 2 (H + G)^T P x_e],
/// theta^' = -Gamma^-1 Y^T u_e - sigma (theta^ - theta_0):
///
/// the law (22) with W^T psi replaced by the regressor's Y theta^ and the weight law (23) by the
/// gradient law that the same Lyapunov function V = u_e^T M2 u_e / 2 + |theta~|^2 Gamma / 2
/// gives. theta^ starts at the model the controller believes (`initial`, the nominal mass,
/// inertia and friction), so at t = 0 it is computed torque with the nominal model; the
/// leakage sigma pulls it back towards that model rather than to zero. Its weights are
/// theta^ = [m, I, d1, d2]. World chart only: Y is written for its M2, C2.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressorAdaptive {
    geometry: Geometry,
    gains: NeuralGains,
    initial: Vector4<f64>,
    adapt_gain: f64,
}

impl RegressorAdaptive {
    /// Validated constructor: the wheel geometry (for B2^+), the gains (Gamma = gamma I,
    /// leakage sigma) and the initial estimate [m, I, d1, d2] (finite).
    ///
    /// # Errors
    ///
    /// A gain out of range, or a non-finite `initial` entry, named.
    pub fn new(geometry: Geometry, gains: NeuralGains, initial: [f64; 4]) -> Result<Self> {
        gains.validate()?;
        validate::all_finite("initial_estimate", &initial)?;
        Ok(Self {
            geometry,
            gains,
            initial: Vector4::from(initial),
            adapt_gain: 1.0 / gains.gamma,
        })
    }

    /// The gains.
    pub fn gains(&self) -> &NeuralGains {
        &self.gains
    }
}

impl AdaptiveController for RegressorAdaptive {
    fn weight_len(&self) -> usize {
        4
    }

    fn initial_weights(&self, w: &mut [f64]) {
        w.copy_from_slice(self.initial.as_slice());
    }

    #[inline(always)]
    fn control(&mut self, s: &Signals, w: &[f64], w_dot: &mut [f64]) -> Result<ControlOutput> {
        check_weight_len(4, w, w_dot)?;
        if !s.input.is_world() {
            return Err(Error::Invalid {
                field: "controller.kind".into(),
                reason: "regressor is written for the world chart (its M2, C2); use \
                         planner.chart = \"world\""
                    .into(),
            });
        }
        let y = regressor(s);
        let theta = Vector4::from_column_slice(w);
        let rate = -(y.transpose() * s.u_e()) * self.adapt_gain
            - (theta - self.initial) * self.gains.leakage;
        w_dot.copy_from_slice(rate.as_slice());
        let f = y * theta + robust_feedback(&self.gains, s);
        Ok(ControlOutput {
            tau: s.input.b2_pinv_mul(&self.geometry, &f),
            psi_max: 0.0,
        })
    }
}
