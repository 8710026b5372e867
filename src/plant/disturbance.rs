//! Bounded disturbances d(t) acting on the reduced dynamics (5).

use nalgebra::Vector2;

use crate::error::Result;
use crate::validate;

/// d1(t) = a ⊙ sin(w t + phi), one sinusoid per channel (force along the heading \[N\], yaw torque
/// [N m]), entering (5) as M1 v' = B1 tau - d1(t). Bounded by |a|, as Assumption 4 requires.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SinusoidalDisturbance {
    /// Amplitudes a [N, N m].
    pub amplitude: Vector2<f64>,
    /// Angular frequencies w [rad/s].
    pub frequency: Vector2<f64>,
    /// Phases phi \[rad\].
    pub phase: Vector2<f64>,
}

impl SinusoidalDisturbance {
    /// Validated constructor: all numbers finite, amplitudes and frequencies >= 0.
    pub fn new(amplitude: [f64; 2], frequency: [f64; 2], phase: [f64; 2]) -> Result<Self> {
        for i in 0..2 {
            validate::non_negative(&format!("disturbance.amplitude[{i}]"), amplitude[i])?;
            validate::non_negative(&format!("disturbance.frequency[{i}]"), frequency[i])?;
            validate::finite(&format!("disturbance.phase[{i}]"), phase[i])?;
        }
        Ok(Self {
            amplitude: amplitude.into(),
            frequency: frequency.into(),
            phase: phase.into(),
        })
    }

    /// No disturbance.
    pub fn zero() -> Self {
        Self {
            amplitude: Vector2::zeros(),
            frequency: Vector2::zeros(),
            phase: Vector2::zeros(),
        }
    }

    /// True when both amplitudes are zero (the evaluation is then skipped).
    pub fn is_zero(&self) -> bool {
        self.amplitude == Vector2::zeros()
    }

    /// d1(t).
    #[inline(always)]
    pub fn at(&self, t: f64) -> Vector2<f64> {
        if self.is_zero() {
            return Vector2::zeros();
        }
        Vector2::new(
            self.amplitude[0] * (self.frequency[0] * t + self.phase[0]).sin(),
            self.amplitude[1] * (self.frequency[1] * t + self.phase[1]).sin(),
        )
    }
}

impl Default for SinusoidalDisturbance {
    fn default() -> Self {
        Self::zero()
    }
}
