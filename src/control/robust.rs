//! The baseline "no network": (22) with W^T psi removed.

use crate::chained::model::Geometry;
use crate::chained::Actuation;
use crate::control::signals::Signals;
use crate::control::{no_weights, robust_feedback, AdaptiveController, ControlOutput, NeuralGains};
use crate::error::Result;

/// tau = B2^+ [-k1 u_e - k2 sgn(u_e) - 2 (H + G)^T P x_e]: the paper's law with the network
/// switched off. It has no weights. `A` is what it knows of the robot's actuation (the
/// unicycle's [`Geometry`] by default, or the car); it runs on any chain length.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustNoNN<A = Geometry> {
    geometry: A,
    gains: NeuralGains,
}

impl<A: Actuation> RobustNoNN<A> {
    /// Validated constructor (the adaptation gain and leakage are ignored).
    pub fn new(geometry: A, gains: NeuralGains) -> Result<Self> {
        gains.validate()?;
        Ok(Self { geometry, gains })
    }

    /// The gains.
    pub fn gains(&self) -> &NeuralGains {
        &self.gains
    }
}

impl<const N: usize, A: Actuation> AdaptiveController<N> for RobustNoNN<A> {
    fn weight_len(&self) -> usize {
        0
    }

    #[inline(always)]
    fn control(&mut self, s: &Signals<N>, w: &[f64], w_dot: &mut [f64]) -> Result<ControlOutput> {
        no_weights(w, w_dot)?;
        Ok(ControlOutput {
            tau: self
                .geometry
                .b2_pinv_mul(&s.input, &robust_feedback(&self.gains, s)),
            psi_max: 0.0,
        })
    }
}
