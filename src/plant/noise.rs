//! Seeded random effects on the plant: band-limited disturbance noise and sensor noise.

use nalgebra::{Vector2, Vector3};

use super::{Measurement, PlantState};
use crate::error::Result;
use crate::plant::random;
use crate::validate;

/// Number of sinusoids per channel in [`BandLimitedNoise`].
pub const NOISE_TERMS: usize = 32;

/// A bounded, band-limited random disturbance: per channel, a sum of [`NOISE_TERMS`] sinusoids
/// with frequencies drawn uniformly in (0, 2 pi bandwidth], random phases and positive weights
/// summing to one, times `amplitude`. |d_i(t)| <= amplitude_i always (Assumption 4), and the
/// signal is a smooth function of t, so RK4 integrates it like any other input.
#[derive(Debug, Clone, PartialEq)]
pub struct BandLimitedNoise {
    amplitude: Vector2<f64>,
    /// (weight * amplitude, angular frequency, phase) per channel
    terms: [Vec<(f64, f64, f64)>; 2],
}

impl BandLimitedNoise {
    /// Validated constructor: amplitudes >= 0, bandwidth \[Hz\] > 0.
    pub fn new(amplitude: [f64; 2], bandwidth: f64, seed: u64) -> Result<Self> {
        for (i, a) in amplitude.iter().enumerate() {
            validate::non_negative(&format!("disturbance.noise_amplitude[{i}]"), *a)?;
        }
        validate::positive("disturbance.noise_bandwidth", bandwidth)?;
        let terms = std::array::from_fn(|ch| {
            let stream = 100 + ch as u64;
            let w: Vec<f64> = (0..NOISE_TERMS as u64)
                .map(|k| 0.5 + random::uniform(seed, stream, 3 * k))
                .collect();
            let total: f64 = w.iter().sum();
            (0..NOISE_TERMS)
                .map(|k| {
                    let kk = k as u64;
                    let f = 1.0 - random::uniform(seed, stream, 3 * kk + 1); // (0, 1]
                    let phase = std::f64::consts::TAU * random::uniform(seed, stream, 3 * kk + 2);
                    (
                        amplitude[ch] * w[k] / total,
                        std::f64::consts::TAU * bandwidth * f,
                        phase,
                    )
                })
                .collect()
        });
        Ok(Self {
            amplitude: amplitude.into(),
            terms,
        })
    }

    /// The bound on |d_i(t)|.
    pub fn amplitude(&self) -> Vector2<f64> {
        self.amplitude
    }

    /// d(t).
    #[inline]
    pub fn at(&self, t: f64) -> Vector2<f64> {
        let ch = |c: usize| -> f64 {
            self.terms[c]
                .iter()
                .map(|&(a, w, p)| a * (w * t + p).sin())
                .sum()
        };
        Vector2::new(ch(0), ch(1))
    }
}

/// Gaussian sensor noise on q and v, redrawn at `rate` Hz and held in between (so every RK4
/// stage inside one sample interval sees the same reading), seeded.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorNoise {
    q_std: Vector3<f64>,
    v_std: Vector2<f64>,
    rate: f64,
    seed: u64,
}

impl SensorNoise {
    /// Validated constructor: standard deviations >= 0, rate \[Hz\] > 0.
    pub fn new(q_std: [f64; 3], v_std: [f64; 2], rate: f64, seed: u64) -> Result<Self> {
        for (i, s) in q_std.iter().enumerate() {
            validate::non_negative(&format!("sensor.q_std[{i}]"), *s)?;
        }
        for (i, s) in v_std.iter().enumerate() {
            validate::non_negative(&format!("sensor.v_std[{i}]"), *s)?;
        }
        validate::positive("sensor.rate", rate)?;
        Ok(Self {
            q_std: q_std.into(),
            v_std: v_std.into(),
            rate,
            seed,
        })
    }

    /// True when every standard deviation is zero.
    pub fn is_zero(&self) -> bool {
        self.q_std == Vector3::zeros() && self.v_std == Vector2::zeros()
    }

    /// The reading of state `x` at time `t`.
    #[inline]
    pub fn measure(&self, t: f64, x: &PlantState) -> Measurement {
        if self.is_zero() {
            return Measurement { q: x.q, v: x.v };
        }
        let k = (t * self.rate).floor().max(0.0) as u64;
        let n = |stream: u64| random::normal(self.seed, 200 + stream, k);
        Measurement {
            q: x.q
                + Vector3::new(
                    self.q_std[0] * n(0),
                    self.q_std[1] * n(1),
                    self.q_std[2] * n(2),
                ),
            v: x.v + Vector2::new(self.v_std[0] * n(3), self.v_std[1] * n(4)),
        }
    }
}
