//! The adaptive neural controller of Section 3.2, (22)-(23).

use nalgebra::Vector2;

use crate::chained::b2_pinv_mul;
use crate::error::{Error, Result};
use crate::input_map::InputMap;
use crate::model::Geometry;
use crate::rbf::RbfNetwork;
use crate::signals::Signals;
use crate::validate;

/// What a controller returns at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Wheel torques tau [N m].
    pub tau: Vector2<f64>,
    /// The largest RBF activation max_i psi_i at this instant (0 for controllers without one).
    pub psi_max: f64,
}

/// A torque-level controller with adaptive weights W that are integrated with the plant.
pub trait AdaptiveController {
    /// Number of adaptive weights (l * m for a network, 0 for none).
    fn weight_len(&self) -> usize;

    /// Initial weights W(0) written into `w` (default: zeros, as in Section 4).
    fn initial_weights(&self, w: &mut [f64]) {
        w.fill(0.0);
    }

    /// Torque for the signals `s` and current weights `w`; the weight rate W' goes into `w_dot`.
    /// Both slices have length [`AdaptiveController::weight_len`], or an error is returned.
    fn control(&mut self, s: &Signals, w: &[f64], w_dot: &mut [f64]) -> Result<ControlOutput>;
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
            width: validate::positive("boundary_layer", width)?,
        })
    }

    #[inline]
    fn apply(&self, e: f64) -> f64 {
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
    /// k1 > 0, the linear damping on u_e.
    pub k1: f64,
    /// k2 >= 0, the robust switching gain (k2 >= c3 + c4 in Theorem 2).
    pub k2: f64,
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
            k1: 10.0,
            k2: 10.0,
            gamma: 10.0,
            leakage: 0.0,
            switching: Switching::Sign,
        }
    }

    /// Check every gain.
    pub fn validate(&self) -> Result<()> {
        validate::positive("k1", self.k1)?;
        validate::non_negative("k2", self.k2)?;
        validate::positive("gamma", self.gamma)?;
        validate::non_negative("leakage", self.leakage)?;
        if let Switching::BoundaryLayer { width } = self.switching {
            validate::positive("boundary_layer", width)?;
        }
        Ok(())
    }
}

/// (22)-(23): tau = B2^+ [W^T psi - k1 u_e - k2 sgn(u_e) - 2 (H + G)^T P x_e],
/// W_i' = -Gamma^-1 psi u_e,i.
///
/// The controller knows the wheel geometry (R, L) it needs for B2^+, never the inertial
/// parameters: the network's W^T psi stands in for h = M2 u*' + C2 u* + G2 of (19).
#[derive(Debug, Clone, PartialEq)]
pub struct NeuralAdaptiveController {
    geometry: Geometry,
    gains: NeuralGains,
    network: RbfNetwork,
    input: InputMap,
    z: Vec<f64>,
    psi: Vec<f64>,
    /// 1 / gamma
    adapt_gain: f64,
}

impl NeuralAdaptiveController {
    /// Validated constructor. The network's input dimension must match the input map's, and
    /// it must have m = 2 outputs.
    pub fn new(
        geometry: Geometry,
        gains: NeuralGains,
        network: RbfNetwork,
        input: InputMap,
    ) -> Result<Self> {
        gains.validate()?;
        validate::length("network.input_dim", network.dim(), input.dim())?;
        if network.outputs() != 2 {
            return Err(Error::Invalid {
                field: "network.outputs".into(),
                reason: format!("the unicycle has m = 2 inputs, got {}", network.outputs()),
            });
        }
        let z = vec![0.0; network.dim()];
        let psi = vec![0.0; network.padded_nodes()];
        Ok(Self {
            geometry,
            gains,
            network,
            input,
            z,
            psi,
            adapt_gain: 1.0 / gains.gamma,
        })
    }

    /// Section 4's controller for the given wheel geometry.
    pub fn paper(geometry: Geometry) -> Result<Self> {
        let input = InputMap::Paper;
        Self::new(
            geometry,
            NeuralGains::paper(),
            RbfNetwork::paper(input.dim())?,
            input,
        )
    }

    /// The gains.
    pub fn gains(&self) -> &NeuralGains {
        &self.gains
    }

    /// The network.
    pub fn network(&self) -> &RbfNetwork {
        &self.network
    }

    /// The input map.
    pub fn input_map(&self) -> InputMap {
        self.input
    }

    /// The activations psi of the last call to `control`.
    pub fn last_activations(&self) -> &[f64] {
        &self.psi[..self.network.nodes()]
    }
}

impl AdaptiveController for NeuralAdaptiveController {
    fn weight_len(&self) -> usize {
        self.network.weight_len()
    }

    #[inline]
    fn control(&mut self, s: &Signals, w: &[f64], w_dot: &mut [f64]) -> Result<ControlOutput> {
        let n = self.network.weight_len();
        if w.len() != n || w_dot.len() != n {
            return Err(Error::Length {
                field: if w.len() != n {
                    "weights"
                } else {
                    "weight_rate"
                }
                .into(),
                expected: n,
                got: if w.len() != n { w.len() } else { w_dot.len() },
            });
        }
        // z and psi were sized at construction
        self.input.fill(s, &mut self.z);
        let psi_max = self.network.activations_padded(&self.z, &mut self.psi);
        let mut nn = [0.0; 2];
        self.network.output_unchecked(&self.psi, w, &mut nn);
        let u_e = s.u_e();
        self.network.weight_rate_unchecked(
            &self.psi,
            u_e.as_slice(),
            self.adapt_gain,
            self.gains.leakage,
            w,
            w_dot,
        );
        let g = &self.gains;
        let sw = Vector2::new(g.switching.apply(u_e[0]), g.switching.apply(u_e[1]));
        let f = Vector2::new(nn[0], nn[1]) - u_e * g.k1 - sw * g.k2 - s.plan.cross * 2.0;
        Ok(ControlOutput {
            tau: b2_pinv_mul(&self.geometry, s.x[1], &f),
            psi_max,
        })
    }
}
