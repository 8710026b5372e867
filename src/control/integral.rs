//! The simplest adaptive baseline: integral action on u_e.

use crate::chained::model::Geometry;
use crate::control::signals::Signals;
use crate::control::{
    check_weight_len, robust_feedback, AdaptiveController, ControlOutput, NeuralGains,
};
use crate::error::Result;
use crate::validate;

/// tau = B2^+ [-ki z - k1 u_e - k2 sgn(u_e) - 2 (H + G)^T P x_e], z' = u_e - sigma z:
///
/// the law (22) with W^T psi replaced by -ki times the integral z of u_e (the leakage sigma
/// bleeds it off). Where h is nearly constant once the robot has converged (a circle at
/// constant speed) the integral learns it; where h keeps changing it lags. Its weights are
/// z = [z1, z2], starting at zero. Any chart.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegralAction {
    geometry: Geometry,
    gains: NeuralGains,
    ki: f64,
}

impl IntegralAction {
    /// Validated constructor: the wheel geometry (for B2^+), the gains (the leakage sigma;
    /// gamma is not used) and the integral gain `ki` > 0.
    ///
    /// # Errors
    ///
    /// A gain out of range, named (`ki` included).
    pub fn new(geometry: Geometry, gains: NeuralGains, ki: f64) -> Result<Self> {
        gains.validate()?;
        Ok(Self {
            geometry,
            gains,
            ki: validate::positive("ki", ki)?,
        })
    }

    /// The integral gain.
    pub fn ki(&self) -> f64 {
        self.ki
    }
}

impl AdaptiveController for IntegralAction {
    fn weight_len(&self) -> usize {
        2
    }

    #[inline(always)]
    fn control(&mut self, s: &Signals, w: &[f64], w_dot: &mut [f64]) -> Result<ControlOutput> {
        check_weight_len(2, w, w_dot)?;
        let u_e = s.u_e();
        for i in 0..2 {
            w_dot[i] = u_e[i] - self.gains.leakage * w[i];
        }
        let f = robust_feedback(&self.gains, s) - nalgebra::Vector2::new(w[0], w[1]) * self.ki;
        Ok(ControlOutput {
            tau: s.input.b2_pinv_mul(&self.geometry, &f),
            psi_max: 0.0,
        })
    }
}
