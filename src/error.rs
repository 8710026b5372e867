//! The crate's error type. Every constructor validates its input and names the offending field.

use thiserror::Error;

/// Everything that can go wrong in `nhtrack`.
///
/// Each variant names the field (or configuration key) that caused it, so a user can find the
/// bad number without reading the source.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// A number that must be finite was NaN or infinite.
    #[error("{field} must be finite, got {value:?}")]
    NonFinite {
        /// Name of the field.
        field: String,
        /// The offending value.
        value: f64,
    },
    /// A number that must be strictly positive was not.
    #[error("{field} must be > 0, got {value:?}")]
    NonPositive {
        /// Name of the field.
        field: String,
        /// The offending value.
        value: f64,
    },
    /// A number that must be non-negative was negative.
    #[error("{field} must be >= 0, got {value:?}")]
    Negative {
        /// Name of the field.
        field: String,
        /// The offending value.
        value: f64,
    },
    /// An array had the wrong length.
    #[error("{field} must have length {expected}, got {got}")]
    Length {
        /// Name of the field.
        field: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A value is out of its admissible set for a reason other than sign or finiteness.
    #[error("{field}: {reason}")]
    Invalid {
        /// Name of the field.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The algebraic Riccati equation (18) could not be solved to the required accuracy.
    #[error("Riccati equation (18) could not be solved: {0}")]
    Riccati(String),
    /// The closed loop produced a non-finite state, or one beyond the configured bound.
    #[error("simulation diverged at t = {} (step {step}): {reason}", Short(*.t))]
    Divergence {
        /// Time of the last finite state.
        t: f64,
        /// Index of the step that failed (0-based, counted from the start of the call).
        step: u64,
        /// Why the state was rejected.
        reason: String,
        /// The last finite joint state [q, v, W].
        last_state: Vec<f64>,
    },
    /// A run would need more memory than the budget ([`crate::sim::memory`]), or the allocator
    /// refused it.
    #[error("{field}: {reason}")]
    Memory {
        /// The setting to change.
        field: String,
        /// How much, and what the budget is.
        reason: String,
    },
    /// A run was stopped by its interrupt callback (e.g. Ctrl-C from Python).
    #[error("interrupted at t = {}", Short(*.t))]
    Interrupted {
        /// Time at which the run stopped.
        t: f64,
    },
}

impl Error {
    /// A divergence with what may help appended to its reason, for a run integrated with
    /// `method`: a smaller step or the adaptive integrator for a fixed step, tighter
    /// tolerances for the adaptive one. Any other error is returned as it is.
    pub(crate) fn with_hint(self, method: crate::sim::integrate::Method) -> Self {
        use crate::sim::integrate::Method;
        self.hinted(match method {
            Method::Rk45 => "smaller simulation.rtol and simulation.atol may help",
            Method::Rk4 | Method::Euler => {
                "a smaller step may help, or simulation.integrator = \"rk45\" with a boundary \
                 layer"
            }
        })
    }

    /// As [`Error::with_hint`] for a sampled-data run, where the torque is held over a whole
    /// control period: a shorter period is what may help.
    pub(crate) fn with_sampled_hint(self) -> Self {
        self.hinted(
            "a shorter simulation.control_period may help (the law is held over a whole period; \
             a fast adaptation, a small controller.gamma, needs a short one)",
        )
    }

    fn hinted(self, hint: &str) -> Self {
        match self {
            Error::Divergence {
                t,
                step,
                reason,
                last_state,
            } => Error::Divergence {
                t,
                step,
                reason: format!("{reason} (if the closed loop should be stable here, {hint})"),
                last_state,
            },
            other => other,
        }
    }

    /// A run that leaves a chart (the path chart's |heading error| < pi/2 and its radius of
    /// curvature) has gone where its control law is not defined, and one whose adaptive step
    /// cannot meet its tolerance has no trustworthy next state: for the simulators both are a
    /// divergence at (`t`, `step`), with the last good state.
    pub(crate) fn runtime_failure_as_divergence(
        self,
        t: f64,
        step: u64,
        last_state: &[f64],
    ) -> Self {
        match self {
            Error::Invalid { field, reason }
                if field == "planner.chart" || field == "simulation.integrator" =>
            {
                Error::Divergence {
                    t,
                    step,
                    reason: format!("{field}: {reason}"),
                    last_state: last_state.to_vec(),
                }
            }
            other => other,
        }
    }
}

/// A number as a message shows it: rounded to 12 significant digits, so a time that is a sum of
/// steps reads `0.036`, not `0.036000000000000004`, and 1e300 is not 301 digits.
pub(crate) struct Short(pub f64);

impl std::fmt::Display for Short {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match format!("{:.11e}", self.0).parse::<f64>() {
            // Debug: exponents for the very large and small, 1e300 rather than 301 digits
            Ok(x) if self.0.is_finite() => write!(f, "{x:?}"),
            _ => write!(f, "{:?}", self.0),
        }
    }
}

/// Short alias used throughout the crate.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers_drop_the_rounding_noise_of_a_sum_of_steps() {
        let t = (0..36).fold(0.0, |t, _| t + 1e-3);
        assert_ne!(format!("{t}"), "0.036");
        assert_eq!(Short(t).to_string(), "0.036");
        assert_eq!(Short(1.5e-13).to_string(), "1.5e-13");
        assert_eq!(Short(1e300).to_string(), "1e300");
        assert_eq!(Short(2.0).to_string(), "2.0");
        assert_eq!(Short(f64::NAN).to_string(), "NaN");
        let e = Error::Divergence {
            t,
            step: 36,
            reason: "x".into(),
            last_state: vec![],
        };
        assert_eq!(
            e.to_string(),
            "simulation diverged at t = 0.036 (step 36): x"
        );
        assert_eq!(
            Error::Interrupted { t }.to_string(),
            "interrupted at t = 0.036"
        );
    }
}
