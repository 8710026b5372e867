//! The adaptive neural controller of Section 3.2: the control law (22) and its weight law (23).

use nalgebra::Vector2;

use crate::chained::model::Geometry;
use crate::chained::Actuation;
use crate::control::input_map::{InputMap, NetworkInput, NetworkSignals};
use crate::control::rbf::RbfNetwork;
use crate::control::signals::Signals;
use crate::control::{
    check_weight_len, robust_feedback, AdaptiveController, ControlOutput, NeuralGains,
};
use crate::error::{Error, Result};
use crate::validate;

/// (22)-(23): tau = B2^+ [W^T psi - k1 u_e - k2 sgn(u_e) - 2 (H + G)^T P x_e],
/// W_i' = -Gamma^-1 psi u_e,i.
///
/// The controller knows the actuation it needs for B2^+ (the unicycle's wheel geometry R, L by
/// default, or the car's wheelbase and wheel radius), never the inertial parameters: the
/// network's W^T psi stands in for h = M2 u*' + C2 u* + G2 of (19). `N` is the chain length
/// (3 for the unicycle), which fixes the network input (20) at 2 N + 4 signals.
#[derive(Debug, Clone, PartialEq)]
pub struct NeuralAdaptiveController<const N: usize = 3, A = Geometry> {
    geometry: A,
    gains: NeuralGains,
    network: RbfNetwork,
    input: NetworkInput,
    /// The network input when it is scaled or a subset (the paper's full, unscaled input is
    /// kept as a local value instead).
    z: Vec<f64>,
    psi: Vec<f64>,
    /// 1 / gamma
    adapt_gain: f64,
}

impl NeuralAdaptiveController {
    /// Validated constructor for the unicycle. The network's input dimension must match the
    /// input map's, and it must have m = 2 outputs.
    ///
    /// # Errors
    ///
    /// As [`NeuralAdaptiveController::for_system`].
    pub fn new(
        geometry: Geometry,
        gains: NeuralGains,
        network: RbfNetwork,
        input: impl Into<NetworkInput>,
    ) -> Result<Self> {
        Self::for_system(geometry, gains, network, input)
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
}

impl<const N: usize, A: Actuation> NeuralAdaptiveController<N, A> {
    /// Validated constructor for a chain of length `N` driven through `actuation` (a
    /// [`crate::chained::Car`], say). The input must read that chain's signals
    /// ([`NetworkInput::full_for`], [`NetworkInput::new_for`]); a bare [`InputMap`] is the
    /// unicycle's, so pass `NetworkInput::full_for(map, N)` for another chain.
    ///
    /// # Errors
    ///
    /// Invalid gains; `network.input` when the input is for another chain length;
    /// `network.input_dim` when the network's dimension is not the input's; `network.outputs`
    /// unless m = 2.
    pub fn for_system(
        geometry: A,
        gains: NeuralGains,
        network: RbfNetwork,
        input: impl Into<NetworkInput>,
    ) -> Result<Self> {
        let input = input.into();
        gains.validate()?;
        if input.chain() != N {
            return Err(Error::Invalid {
                field: "network.input".into(),
                reason: format!(
                    "reads the signals of a chain of length {}, the system's has length {N} \
                     (NetworkInput::full_for(map, {N}))",
                    input.chain()
                ),
            });
        }
        validate::length("network.input_dim", network.dim(), input.dim())?;
        if network.outputs() != 2 {
            return Err(Error::Invalid {
                field: "network.outputs".into(),
                reason: format!(
                    "the chained form has m = 2 inputs, got {}",
                    network.outputs()
                ),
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

    /// The gains.
    pub fn gains(&self) -> &NeuralGains {
        &self.gains
    }

    /// The network.
    pub fn network(&self) -> &RbfNetwork {
        &self.network
    }

    /// The network input.
    pub fn input(&self) -> &NetworkInput {
        &self.input
    }

    /// The actuation B2^+ is taken from.
    #[cfg(feature = "scenario")]
    pub(crate) fn actuation(&self) -> &A {
        &self.geometry
    }

    /// 1 / gamma, as the weight law uses it.
    #[cfg(feature = "scenario")]
    pub(crate) fn adapt_gain(&self) -> f64 {
        self.adapt_gain
    }

    /// The activations psi of the last call to `control`.
    pub fn last_activations(&self) -> &[f64] {
        &self.psi[..self.network.nodes()]
    }
}

impl<const N: usize, A: Actuation> AdaptiveController<N> for NeuralAdaptiveController<N, A>
where
    Signals<N>: NetworkSignals,
{
    fn weight_len(&self) -> usize {
        self.network.weight_len()
    }

    fn activations(&self) -> &[f64] {
        self.last_activations()
    }

    #[inline(always)]
    fn control(&mut self, s: &Signals<N>, w: &[f64], w_dot: &mut [f64]) -> Result<ControlOutput> {
        check_weight_len(self.network.weight_len(), w, w_dot)?;
        // z and psi were sized at construction
        let psi_max = match self.input.identity_values(s) {
            // the paper's input stays a local value on its way into the network (no store and
            // reload of z on the critical path of the step)
            Some(z) => self
                .network
                .activations_padded_unchecked(z.as_ref(), &mut self.psi),
            None => {
                self.input.fill(s, &mut self.z);
                self.network
                    .activations_padded_unchecked(&self.z, &mut self.psi)
            }
        };
        let mut nn = [0.0; 2];
        self.network.output_unchecked(&self.psi, w, &mut nn);
        let u_e = s.u_e();
        // psi has the padded length: the law stops at the weights' l rows
        weight_rate_unchecked(
            &self.psi,
            u_e.as_slice(),
            self.adapt_gain,
            self.gains.leakage,
            w,
            w_dot,
        );
        let f = Vector2::new(nn[0], nn[1]) + robust_feedback(&self.gains, s);
        Ok(ControlOutput {
            tau: self.geometry.b2_pinv_mul(&s.input, &f),
            psi_max,
        })
    }
}

/// Adaptation law (23) with Gamma = gamma I: W_i' = -gamma^-1 psi u_e,i, i.e.
/// w_dot[k, j] = -gain * psi\[k\] * u_e\[j\] with gain = 1 / gamma; minus `leakage * W` when a
/// sigma-modification is wanted (0 gives the paper's law). The weights are node-major (l rows
/// of m = `u_e.len()`).
///
/// # Errors
///
/// [`Error::Length`] naming `weights` or `weight_rate` when they are not l * m long.
#[inline]
pub fn weight_rate(
    psi: &[f64],
    u_e: &[f64],
    gain: f64,
    leakage: f64,
    w: &[f64],
    w_dot: &mut [f64],
) -> Result<()> {
    validate::length("weights", w.len(), psi.len() * u_e.len())?;
    validate::length("weight_rate", w_dot.len(), psi.len() * u_e.len())?;
    weight_rate_unchecked(psi, u_e, gain, leakage, w, w_dot);
    Ok(())
}

#[inline(always)]
pub(crate) fn weight_rate_unchecked(
    psi: &[f64],
    u_e: &[f64],
    gain: f64,
    leakage: f64,
    w: &[f64],
    w_dot: &mut [f64],
) {
    if u_e.len() == 2 {
        let (e0, e1) = (gain * u_e[0], gain * u_e[1]);
        if leakage == 0.0 {
            // the paper's law, which does not involve W (the leakage term would add zeros
            // for finite weights; a non-finite state is caught by the divergence check)
            for (p, row) in psi.iter().zip(w_dot.chunks_exact_mut(2)) {
                row[0] = -p * e0;
                row[1] = -p * e1;
            }
            return;
        }
        for ((p, row), wrow) in psi
            .iter()
            .zip(w_dot.chunks_exact_mut(2))
            .zip(w.chunks_exact(2))
        {
            row[0] = -p * e0 - leakage * wrow[0];
            row[1] = -p * e1 - leakage * wrow[1];
        }
        return;
    }
    for ((p, row), wrow) in psi
        .iter()
        .zip(w_dot.chunks_exact_mut(u_e.len()))
        .zip(w.chunks_exact(u_e.len()))
    {
        for ((d, e), wk) in row.iter_mut().zip(u_e).zip(wrow) {
            *d = -gain * p * e - leakage * wk;
        }
    }
}
