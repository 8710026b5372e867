//! The Gaussian radial-basis-function network of (9)-(10):
//! psi_i(x) = exp(-(x - mu_i)^T (x - mu_i) / eta_i^2), output W^T psi with W in R^{l x m}.

use crate::error::{Error, Result};
use crate::fastmath;
use crate::validate;

/// A Gaussian RBF network with `nodes` centers in R^`dim` and `outputs` columns of weights.
///
/// Centers are stored contiguously twice: node-major for users, dimension-major for the
/// activation loop, whose inner loop then runs over nodes and vectorises.
/// Weights are not owned here: they live in the integrated state as an l x m row-major block.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfNetwork {
    dim: usize,
    nodes: usize,
    outputs: usize,
    centers: Vec<f64>,
    centers_by_dim: Vec<f64>,
    /// When every center has all coordinates equal (the paper's layout), those values: then
    /// |x - c 1|^2 = |x - m 1|^2 + dim (m - c)^2 with m = mean(x), O(dim + l) instead of
    /// O(dim l), exact in algebra and free of cancellation.
    diagonal: Option<Vec<f64>>,
    inv_width_sq: Vec<f64>,
}

impl RbfNetwork {
    /// A network from explicit centers (`nodes * dim` numbers, node-major) and one width per
    /// node (or a single width shared by all nodes).
    pub fn new(dim: usize, outputs: usize, centers: Vec<f64>, widths: &[f64]) -> Result<Self> {
        if dim == 0 {
            return Err(Error::Invalid {
                field: "input_dim".into(),
                reason: "must be >= 1".into(),
            });
        }
        if outputs == 0 {
            return Err(Error::Invalid {
                field: "outputs".into(),
                reason: "must be >= 1".into(),
            });
        }
        if centers.is_empty() {
            return Err(Error::Invalid {
                field: "centers".into(),
                reason: "the network needs at least one node".into(),
            });
        }
        if centers.len() % dim != 0 {
            return Err(Error::Invalid {
                field: "centers".into(),
                reason: format!(
                    "{} numbers is not a whole number of {dim}-dimensional centers",
                    centers.len()
                ),
            });
        }
        validate::all_finite("centers", &centers)?;
        let nodes = centers.len() / dim;
        let inv_width_sq = match widths.len() {
            1 => {
                let w = validate::positive("width", widths[0])?;
                vec![1.0 / (w * w); nodes]
            }
            n if n == nodes => {
                validate::all_positive("width", widths)?;
                widths.iter().map(|w| 1.0 / (w * w)).collect()
            }
            n => {
                return Err(Error::Length {
                    field: "width".into(),
                    expected: nodes,
                    got: n,
                })
            }
        };
        let mut centers_by_dim = vec![0.0; centers.len()];
        for (i, c) in centers.chunks_exact(dim).enumerate() {
            for (j, &cj) in c.iter().enumerate() {
                centers_by_dim[j * nodes + i] = cj;
            }
        }
        let diagonal = centers
            .chunks_exact(dim)
            .all(|c| c.iter().all(|&v| v == c[0]))
            .then(|| centers.chunks_exact(dim).map(|c| c[0]).collect());
        Ok(Self {
            dim,
            nodes,
            outputs,
            centers,
            centers_by_dim,
            diagonal,
            inv_width_sq,
        })
    }

    /// The paper's layout: node i has every coordinate equal to `values[i]`, one shared width.
    pub fn diagonal(dim: usize, outputs: usize, values: &[f64], width: f64) -> Result<Self> {
        validate::all_finite("centers", values)?;
        let centers = values
            .iter()
            .flat_map(|&c| std::iter::repeat_n(c, dim))
            .collect();
        Self::new(dim, outputs, centers, &[width])
    }

    /// Section 4: l = 9 nodes at {-0.8, -0.5, -0.2, -0.1, 0, 0.1, 0.2, 0.5, 0.8} on the diagonal,
    /// width eta = 1, for an input of dimension `dim` and m = 2 outputs.
    pub fn paper(dim: usize) -> Result<Self> {
        Self::diagonal(dim, 2, &PAPER_CENTERS, 1.0)
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of nodes l.
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// Number of outputs m (columns of W).
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Number of weights l * m.
    pub fn weight_len(&self) -> usize {
        self.nodes * self.outputs
    }

    /// Centers, node-major.
    pub fn centers(&self) -> &[f64] {
        &self.centers
    }

    /// 1 / eta_i^2 per node.
    pub fn inv_width_sq(&self) -> &[f64] {
        &self.inv_width_sq
    }

    fn check(&self, field: &str, got: usize, expected: usize) -> Result<()> {
        validate::length(field, got, expected)
    }

    /// psi(x) into `psi` (length l); returns max_i psi_i.
    #[inline]
    pub fn activations(&self, x: &[f64], psi: &mut [f64]) -> Result<f64> {
        self.check("x", x.len(), self.dim)?;
        self.check("psi", psi.len(), self.nodes)?;
        Ok(self.activations_unchecked(x, psi))
    }

    /// [`RbfNetwork::activations`] without the length checks (callers that sized their buffers
    /// at construction). Mismatched lengths give wrong numbers, never a panic.
    #[inline]
    pub(crate) fn activations_unchecked(&self, x: &[f64], psi: &mut [f64]) -> f64 {
        if let Some(values) = &self.diagonal {
            let d = self.dim as f64;
            let mean = x.iter().sum::<f64>() / d;
            let spread: f64 = x.iter().map(|xj| (xj - mean) * (xj - mean)).sum();
            for (p, c) in psi.iter_mut().zip(values) {
                let off = mean - c;
                *p = spread + d * off * off;
            }
        } else {
            psi.fill(0.0);
            for (xj, col) in x.iter().zip(self.centers_by_dim.chunks_exact(self.nodes)) {
                for (p, c) in psi.iter_mut().zip(col) {
                    let d = xj - c;
                    *p += d * d;
                }
            }
        }
        for (p, s) in psi.iter_mut().zip(&self.inv_width_sq) {
            *p = fastmath::exp(-*p * s);
        }
        psi.iter().fold(0.0, |m, &p| if p > m { p } else { m })
    }

    /// y = W^T psi for W stored row-major as l x m in `w`; `y` has length m.
    #[inline]
    pub fn output(&self, psi: &[f64], w: &[f64], y: &mut [f64]) -> Result<()> {
        self.check("psi", psi.len(), self.nodes)?;
        self.check("weights", w.len(), self.weight_len())?;
        self.check("output", y.len(), self.outputs)?;
        self.output_unchecked(psi, w, y);
        Ok(())
    }

    #[inline]
    pub(crate) fn output_unchecked(&self, psi: &[f64], w: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for (p, row) in psi.iter().zip(w.chunks_exact(self.outputs)) {
            for (yj, wij) in y.iter_mut().zip(row) {
                *yj += wij * p;
            }
        }
    }

    /// Adaptation law (23) with Gamma = gamma I: W_i' = -gamma^-1 psi u_e,i, i.e.
    /// w_dot[k, j] = -gain * psi[k] * u_e[j] with gain = 1 / gamma; minus `leakage * W` when a
    /// sigma-modification is wanted (0 gives the paper's law).
    #[inline]
    pub fn weight_rate(
        &self,
        psi: &[f64],
        u_e: &[f64],
        gain: f64,
        leakage: f64,
        w: &[f64],
        w_dot: &mut [f64],
    ) -> Result<()> {
        self.check("psi", psi.len(), self.nodes)?;
        self.check("u_e", u_e.len(), self.outputs)?;
        self.check("weights", w.len(), self.weight_len())?;
        self.check("weight_rate", w_dot.len(), self.weight_len())?;
        self.weight_rate_unchecked(psi, u_e, gain, leakage, w, w_dot);
        Ok(())
    }

    #[inline]
    pub(crate) fn weight_rate_unchecked(
        &self,
        psi: &[f64],
        u_e: &[f64],
        gain: f64,
        leakage: f64,
        w: &[f64],
        w_dot: &mut [f64],
    ) {
        for ((p, row), wrow) in psi
            .iter()
            .zip(w_dot.chunks_exact_mut(self.outputs))
            .zip(w.chunks_exact(self.outputs))
        {
            for ((d, e), wk) in row.iter_mut().zip(u_e).zip(wrow) {
                *d = -gain * p * e - leakage * wk;
            }
        }
    }
}

/// The nine center values of Section 4.
pub const PAPER_CENTERS: [f64; 9] = [-0.8, -0.5, -0.2, -0.1, 0.0, 0.1, 0.2, 0.5, 0.8];
