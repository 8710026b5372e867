//! The baseline "no network": (22) with W^T psi removed.

use crate::control::signals::Signals;
use crate::control::{no_weights, robust_feedback, AdaptiveController, ControlOutput, NeuralGains};
use crate::error::Result;
use crate::system::model::Geometry;

/// tau = B2^+ [-k1 u_e - k2 sgn(u_e) - 2 (H + G)^T P x_e]: the paper's law with the network
/// switched off. It has no weights.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustNoNN {
    geometry: Geometry,
    gains: NeuralGains,
}

impl RobustNoNN {
    /// Validated constructor (the adaptation gain and leakage are ignored).
    pub fn new(geometry: Geometry, gains: NeuralGains) -> Result<Self> {
        gains.validate()?;
        Ok(Self { geometry, gains })
    }

    /// The gains.
    pub fn gains(&self) -> &NeuralGains {
        &self.gains
    }
}

impl AdaptiveController for RobustNoNN {
    fn weight_len(&self) -> usize {
        0
    }

    #[inline(always)]
    fn control(&mut self, s: &Signals, w: &[f64], w_dot: &mut [f64]) -> Result<ControlOutput> {
        no_weights(w, w_dot)?;
        Ok(ControlOutput {
            tau: s
                .input
                .b2_pinv_mul(&self.geometry, &robust_feedback(&self.gains, s)),
            psi_max: 0.0,
        })
    }
}
