//! The dynamic (torque-level) controllers: the trait, the gains of (22)-(23), and the robust
//! part of (22) that every controller here shares. The controllers themselves:
//! [`NeuralAdaptiveController`] (the paper), [`RobustNoNN`] (the same law without the
//! network), [`ComputedTorque`] (knows the true model: the upper bound), and the classical
//! adaptive baselines [`RegressorAdaptive`] (estimates mass, inertia and friction) and
//! [`IntegralAction`] (integrates u_e).

pub mod computed_torque;
pub mod input_map;
pub mod integral;
pub mod neural;
pub mod rbf;
pub mod regressor;
pub mod robust;
pub mod signals;
pub mod tracker;

use nalgebra::Vector2;

use crate::control::signals::Signals;
use crate::error::{Error, Result};
use crate::validate;

pub use crate::control::computed_torque::{ComputedTorque, SystemComputedTorque};
pub use crate::control::integral::IntegralAction;
pub use crate::control::neural::NeuralAdaptiveController;
pub use crate::control::regressor::RegressorAdaptive;
pub use crate::control::robust::RobustNoNN;

/// What a controller returns at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Wheel torques tau [N m].
    pub tau: Vector2<f64>,
    /// The largest RBF activation max_i psi_i at this instant (0 for controllers without one).
    pub psi_max: f64,
}

/// A torque-level controller with adaptive weights W that are integrated with the plant.
pub trait AdaptiveController<const N: usize = 3> {
    /// Number of adaptive weights (l * m for a network, 0 for none).
    fn weight_len(&self) -> usize;

    /// Initial weights W(0) written into `w` (default: zeros, as in Section 4).
    fn initial_weights(&self, w: &mut [f64]) {
        w.fill(0.0);
    }

    /// Torque for the signals `s` and current weights `w`; the weight rate W' goes into `w_dot`.
    /// Both slices have length [`AdaptiveController::weight_len`], or an error is returned.
    fn control(&mut self, s: &Signals<N>, w: &[f64], w_dot: &mut [f64]) -> Result<ControlOutput>;

    /// The RBF activations psi of the last call to [`AdaptiveController::control`] (default:
    /// none, for controllers without a network).
    fn activations(&self) -> &[f64] {
        &[]
    }
}

/// A mutably borrowed controller is a controller (so a simulator can run over borrowed parts).
impl<const N: usize, T: AdaptiveController<N> + ?Sized> AdaptiveController<N> for &mut T {
    #[inline(always)]
    fn weight_len(&self) -> usize {
        (**self).weight_len()
    }

    #[inline(always)]
    fn initial_weights(&self, w: &mut [f64]) {
        (**self).initial_weights(w)
    }

    #[inline(always)]
    fn control(&mut self, s: &Signals<N>, w: &[f64], w_dot: &mut [f64]) -> Result<ControlOutput> {
        (**self).control(s, w, w_dot)
    }

    #[inline(always)]
    fn activations(&self) -> &[f64] {
        (**self).activations()
    }
}

/// The robust term k2 sgn(u_e) of (22).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Switching {
    /// sgn exactly as written (sgn(0) = 0): the paper's choice.
    Sign,
    /// tanh(u_e / width): a boundary layer that trades exact sliding for a smooth torque.
    BoundaryLayer {
        /// Layer width eps > 0.
        width: f64,
    },
}

impl Switching {
    /// Validated boundary layer.
    pub fn boundary_layer(width: f64) -> Result<Self> {
        Ok(Self::BoundaryLayer {
            width: validate::positive("boundary", width)?,
        })
    }

    /// sgn(e), or tanh(e / width) with a boundary layer.
    #[inline(always)]
    pub fn apply(&self, e: f64) -> f64 {
        match *self {
            Switching::Sign => {
                if e > 0.0 {
                    1.0
                } else if e < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Switching::BoundaryLayer { width } => (e / width).tanh(),
        }
    }
}

/// Gains of (22)-(23).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeuralGains {
    /// k1 > 0, the linear damping on u_e, per channel [u1, u2] (the paper's scalar k1 is equal
    /// entries; a robot whose second channel is light, as the car's steering, needs its own).
    pub k1: [f64; 2],
    /// k2 >= 0, the robust switching gain (k2 >= c3 + c4 in Theorem 2), per channel as k1.
    pub k2: [f64; 2],
    /// Gamma = gamma I, gamma > 0; the adaptation gain is 1 / gamma.
    pub gamma: f64,
    /// Leakage sigma >= 0 (sigma-modification W' = ... - sigma W); 0 is the paper's law.
    pub leakage: f64,
    /// How sgn(u_e) is realised.
    pub switching: Switching,
}

impl NeuralGains {
    /// Section 4: k1 = k2 = 10, Gamma = diag{10}, sgn as written, no leakage.
    pub fn paper() -> Self {
        Self {
            k1: [10.0; 2],
            k2: [10.0; 2],
            gamma: 10.0,
            leakage: 0.0,
            switching: Switching::Sign,
        }
    }

    /// Check every gain.
    pub fn validate(&self) -> Result<()> {
        for i in 0..2 {
            validate::positive("k1", self.k1[i])?;
            validate::non_negative("k2", self.k2[i])?;
        }
        validate::positive("gamma", self.gamma)?;
        validate::non_negative("leakage", self.leakage)?;
        if let Switching::BoundaryLayer { width } = self.switching {
            validate::positive("boundary", width)?;
        }
        Ok(())
    }
}

/// The robust part of (22) shared by every controller:
/// -k1 u_e - k2 sgn(u_e) - 2 (H + G)^T P x_e.
#[inline(always)]
pub fn robust_feedback<const N: usize>(gains: &NeuralGains, s: &Signals<N>) -> Vector2<f64> {
    let u_e = s.u_e();
    let sw = Vector2::new(gains.switching.apply(u_e[0]), gains.switching.apply(u_e[1]));
    let (k1, k2, cross) = (gains.k1, gains.k2, s.plan.cross);
    Vector2::new(
        -u_e[0] * k1[0] - sw[0] * k2[0] - cross[0] * 2.0,
        -u_e[1] * k1[1] - sw[1] * k2[1] - cross[1] * 2.0,
    )
}

/// For controllers without weights: both slices must be empty.
#[inline(always)]
pub fn no_weights(w: &[f64], w_dot: &[f64]) -> Result<()> {
    check_weight_len(0, w, w_dot)
}

/// The weights and their rate must both have `expected` entries; the error names the one
/// that does not.
#[inline(always)]
pub fn check_weight_len(expected: usize, w: &[f64], w_dot: &[f64]) -> Result<()> {
    let (field, got) = if w.len() != expected {
        ("weights", w.len())
    } else if w_dot.len() != expected {
        ("weight_rate", w_dot.len())
    } else {
        return Ok(());
    };
    Err(Error::Length {
        field: field.into(),
        expected,
        got,
    })
}
