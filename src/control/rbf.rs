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
    /// 1 / eta_i^2 per node, padded with ones to a multiple of [`LANES`].
    inv_width_sq_padded: Vec<f64>,
    inv_dim: f64,
    /// Run the activation loop in a copy compiled for AVX2 (detected at construction). The
    /// arithmetic is the same IEEE operations on wider registers, so results are identical.
    wide: bool,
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
        if !centers.len().is_multiple_of(dim) {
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
        let padded = nodes.div_ceil(LANES) * LANES;
        let diagonal = centers
            .chunks_exact(dim)
            .all(|c| c.iter().all(|&v| v == c[0]))
            .then(|| {
                let mut v: Vec<f64> = centers.chunks_exact(dim).map(|c| c[0]).collect();
                v.resize(padded, PAD_CENTER);
                v
            });
        let mut inv_width_sq_padded = inv_width_sq;
        inv_width_sq_padded.resize(padded, 1.0);
        Ok(Self {
            dim,
            nodes,
            outputs,
            centers,
            centers_by_dim,
            diagonal,
            inv_width_sq_padded,
            inv_dim: 1.0 / dim as f64,
            wide: wide_simd_available(),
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

    /// A tensor grid: `points` values per input, evenly spaced on [lo, hi] (the midpoint when
    /// `points` = 1), every combination a node: l = points^dim nodes (at most 1,000,000).
    pub fn grid(
        dim: usize,
        outputs: usize,
        points: usize,
        lo: f64,
        hi: f64,
        width: f64,
    ) -> Result<Self> {
        validate::finite("network.grid_min", lo)?;
        validate::finite("network.grid_max", hi)?;
        if points == 0 {
            return Err(Error::Invalid {
                field: "network.grid_points".into(),
                reason: "must be >= 1".into(),
            });
        }
        if hi < lo {
            return Err(Error::Invalid {
                field: "network.grid_max".into(),
                reason: format!("must be >= grid_min = {lo}, got {hi}"),
            });
        }
        let nodes = (points as f64).powi(dim as i32);
        if nodes > MAX_GRID_NODES {
            return Err(Error::Invalid {
                field: "network.grid_points".into(),
                reason: format!(
                    "{points}^{dim} = {} nodes is more than {MAX_GRID_NODES} (every step \
                     evaluates every node: 3 points on 12 inputs, 531441 nodes, take about half \
                     an hour per 10 s run); grid fewer inputs (network.signals), fewer points, \
                     or use layout = \"diagonal\"",
                    if nodes < 1e15 {
                        format!("{nodes}")
                    } else {
                        format!("{nodes:.3e}")
                    }
                ),
            });
        }
        let nodes = nodes as usize;
        let value = |k: usize| {
            if points == 1 {
                0.5 * (lo + hi)
            } else {
                lo + (hi - lo) * k as f64 / (points - 1) as f64
            }
        };
        let mut centers = Vec::with_capacity(nodes * dim);
        for i in 0..nodes {
            let mut rest = i;
            for _ in 0..dim {
                centers.push(value(rest % points));
                rest /= points;
            }
        }
        Self::new(dim, outputs, centers, &[width])
    }

    /// Section 4's width eta of (10).
    pub const PAPER_WIDTH: f64 = 1.0;

    /// Section 4: l = 9 nodes at {-0.8, -0.5, -0.2, -0.1, 0, 0.1, 0.2, 0.5, 0.8} on the diagonal,
    /// width eta = 1, for an input of dimension `dim` and m = 2 outputs.
    pub fn paper(dim: usize) -> Result<Self> {
        Self::diagonal(dim, 2, &PAPER_CENTERS, Self::PAPER_WIDTH)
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

    /// Length of an activation buffer for [`RbfNetwork::activations_padded`]: l rounded up to a
    /// multiple of [`LANES`].
    pub fn padded_nodes(&self) -> usize {
        self.inv_width_sq_padded.len()
    }

    /// Number of weights l * m.
    pub fn weight_len(&self) -> usize {
        self.nodes * self.outputs
    }

    /// Centers, node-major.
    pub fn centers(&self) -> &[f64] {
        &self.centers
    }

    /// The diagonal layout's values (node i centred at `values[i]` in every coordinate), and
    /// 1 / dim, when the network has that layout.
    #[cfg(feature = "scenario")]
    pub(crate) fn diagonal_values(&self) -> Option<(&[f64], f64)> {
        self.diagonal
            .as_deref()
            .map(|v| (&v[..self.nodes], self.inv_dim))
    }

    /// 1 / eta_i^2 per node.
    pub fn inv_width_sq(&self) -> &[f64] {
        &self.inv_width_sq_padded[..self.nodes]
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

    /// [`RbfNetwork::activations`] into a buffer of [`RbfNetwork::padded_nodes`] entries (the
    /// entries past l are set to 0), processed in fixed blocks of [`LANES`] so the exp loop
    /// vectorises, without the copy into a buffer of l. Returns max_i psi_i.
    ///
    /// # Errors
    ///
    /// [`Error::Length`] naming `x` or `psi`.
    #[inline]
    pub fn activations_padded(&self, x: &[f64], psi: &mut [f64]) -> Result<f64> {
        self.check("x", x.len(), self.dim)?;
        self.check("psi", psi.len(), self.padded_nodes())?;
        Ok(self.activations_padded_unchecked(x, psi))
    }

    /// [`RbfNetwork::activations_padded`] for lengths the caller has checked (`x` of the
    /// network's dimension, `psi` of [`RbfNetwork::padded_nodes`]; the controller sizes them at
    /// construction): other lengths give wrong numbers, never a panic.
    #[inline(always)]
    pub(crate) fn activations_padded_unchecked(&self, x: &[f64], psi: &mut [f64]) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if self.wide && psi.len() == self.padded_nodes() {
            if let Some(values) = &self.diagonal {
                // the input's moments are taken here, in the caller's code, so an input that was
                // just computed is used from registers rather than stored and reloaded on the way
                // into the AVX2 code (a store-forwarding stall on the critical path)
                let (mean, spread) = mean_and_spread_of(x, self.inv_dim);
                let (d, widths) = (self.dim as f64, &self.inv_width_sq_padded);
                // SAFETY: `wide` is set only when the CPU reports AVX2.
                let max = unsafe {
                    crate::fastmath::simd::diagonal_activations(
                        mean, spread, d, values, widths, psi,
                    )
                };
                return fastmath::max_of_lanes(max);
            }
            // SAFETY: as above.
            return unsafe { self.general_activations_avx2(x, psi) };
        }
        self.activations_portable(x, psi)
    }

    #[inline]
    fn activations_unchecked(&self, x: &[f64], psi: &mut [f64]) -> f64 {
        let mut padded = [0.0; 64];
        if self.padded_nodes() <= padded.len() {
            let buf = &mut padded[..self.padded_nodes()];
            let m = self.activations_padded_unchecked(x, buf);
            psi.copy_from_slice(&buf[..self.nodes]);
            m
        } else {
            let mut buf = vec![0.0; self.padded_nodes()];
            let m = self.activations_padded_unchecked(x, &mut buf);
            psi.copy_from_slice(&buf[..self.nodes]);
            m
        }
    }

    /// The general layout's activations on AVX2; `psi` has [`RbfNetwork::padded_nodes`] entries.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn general_activations_avx2(&self, x: &[f64], psi: &mut [f64]) -> f64 {
        self.general_distances(x, psi);
        fastmath::max_of_lanes(crate::fastmath::simd::exp_neg_scaled(
            psi,
            &self.inv_width_sq_padded,
        ))
    }

    #[inline(always)]
    fn activations_portable(&self, x: &[f64], psi: &mut [f64]) -> f64 {
        self.distances(x, psi);
        // the running maximum stays in registers, lane by lane (reading back the stored
        // activations as scalars would stall on store forwarding)
        let mut max = [0.0f64; LANES];
        for (p, s) in psi
            .chunks_exact_mut(LANES)
            .zip(self.inv_width_sq_padded.chunks_exact(LANES))
        {
            for k in 0..LANES {
                let e = fastmath::exp(-p[k] * s[k]);
                p[k] = e;
                max[k] = if e > max[k] { e } else { max[k] };
            }
        }
        fastmath::max_of_lanes(max)
    }

    /// The squared distance of `x` to every (padded) center, into `psi`.
    #[inline(always)]
    fn distances(&self, x: &[f64], psi: &mut [f64]) {
        if let Some(values) = &self.diagonal {
            let d = self.dim as f64;
            let (mean, spread) = mean_and_spread_of(x, self.inv_dim);
            for (p, c) in psi.chunks_exact_mut(LANES).zip(values.chunks_exact(LANES)) {
                for k in 0..LANES {
                    let off = mean - c[k];
                    p[k] = spread + d * off * off;
                }
            }
        } else {
            self.general_distances(x, psi);
        }
    }

    /// |x - c_i|^2 per node for general centers; padded lanes get +inf, so their activation is
    /// exactly 0.
    #[inline(always)]
    fn general_distances(&self, x: &[f64], psi: &mut [f64]) {
        let n = self.nodes;
        for (i, p) in psi.iter_mut().enumerate() {
            *p = if i < n { 0.0 } else { f64::INFINITY };
        }
        for (xj, col) in x.iter().zip(self.centers_by_dim.chunks_exact(n)) {
            for (p, c) in psi.iter_mut().zip(col) {
                let d = xj - c;
                *p += d * d;
            }
        }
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

    #[inline(always)]
    pub(crate) fn output_unchecked(&self, psi: &[f64], w: &[f64], y: &mut [f64]) {
        if self.outputs == 2 && y.len() == 2 {
            // the unicycle's case, with a chunk size the compiler can see
            // four accumulators per output: a short dependency chain
            let n = (w.len() / 2).min(psi.len());
            let (mut a, mut b) = ([0.0f64; 4], [0.0f64; 4]);
            let mut pc = psi[..n].chunks_exact(4);
            let mut wc = w[..2 * n].chunks_exact(8);
            for (p, ww) in (&mut pc).zip(&mut wc) {
                for k in 0..4 {
                    a[k] += ww[2 * k] * p[k];
                    b[k] += ww[2 * k + 1] * p[k];
                }
            }
            for (k, (p, ww)) in pc
                .remainder()
                .iter()
                .zip(wc.remainder().chunks_exact(2))
                .enumerate()
            {
                a[k] += ww[0] * p;
                b[k] += ww[1] * p;
            }
            y[0] = (a[0] + a[1]) + (a[2] + a[3]);
            y[1] = (b[0] + b[1]) + (b[2] + b[3]);
            return;
        }
        y.fill(0.0);
        for (p, row) in psi.iter().zip(w.chunks_exact(self.outputs)) {
            for (yj, wij) in y.iter_mut().zip(row) {
                *yj += wij * p;
            }
        }
    }
}

/// [`mean_and_spread`], unrolled for the paper's ten inputs (the same operations in the same
/// order: only the loop bounds become constants).
#[inline(always)]
fn mean_and_spread_of(x: &[f64], inv_dim: f64) -> (f64, f64) {
    match <&[f64; 10]>::try_from(x) {
        Ok(ten) => mean_and_spread(ten, inv_dim),
        Err(_) => mean_and_spread(x, inv_dim),
    }
}

/// mean(x) and sum_j (x_j - mean)^2 in one pass with four accumulators each (the evaluation
/// is latency-bound), shifted by x_0 so the one-pass formula does not cancel.
#[inline(always)]
fn mean_and_spread(x: &[f64], inv_dim: f64) -> (f64, f64) {
    let shift = x.first().copied().unwrap_or(0.0);
    let (mut s, mut s2) = ([0.0f64; 4], [0.0f64; 4]);
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            let e = c[k] - shift;
            s[k] += e;
            s2[k] += e * e;
        }
    }
    for (k, &v) in chunks.remainder().iter().enumerate() {
        let e = v - shift;
        s[k] += e;
        s2[k] += e * e;
    }
    let sum = (s[0] + s[1]) + (s[2] + s[3]);
    let sum2 = (s2[0] + s2[1]) + (s2[2] + s2[3]);
    let offset = sum * inv_dim;
    let spread = sum2 - sum * offset;
    (shift + offset, if spread > 0.0 { spread } else { 0.0 })
}

fn wide_simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Where padded lanes of the diagonal layout sit: far enough that their activation is exactly 0.
const PAD_CENTER: f64 = 1e300;

/// Block width of the activation loop (four doubles: one AVX2 register).
pub const LANES: usize = 4;

/// The most nodes [`RbfNetwork::grid`] builds: every step evaluates every node, so a grid
/// past this costs minutes per second simulated.
pub const MAX_GRID_NODES: f64 = 1e5;

/// The nine center values of Section 4.
pub const PAPER_CENTERS: [f64; 9] = [-0.8, -0.5, -0.2, -0.1, 0.0, 0.1, 0.2, 0.5, 0.8];

#[cfg(test)]
mod tests {
    use super::*;

    /// The run-time-chosen copy (AVX2 where the CPU has it) and the portable code agree bit for
    /// bit, for diagonal and general centers, across block counts and input dimensions.
    #[test]
    fn wide_and_portable_activations_are_identical() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for nodes in [1, 3, 4, 5, 9, 12, 17, 30] {
            for dim in [1, 4, 10] {
                let values: Vec<f64> = (0..nodes).map(|_| 2.0 * uniform() - 1.0).collect();
                let centers: Vec<f64> = (0..nodes * dim).map(|_| 2.0 * uniform() - 1.0).collect();
                let widths: Vec<f64> = (0..nodes).map(|_| 0.3 + uniform()).collect();
                let nets = [
                    RbfNetwork::diagonal(dim, 2, &values, 0.7).unwrap(),
                    RbfNetwork::new(dim, 2, centers, &widths).unwrap(),
                ];
                for net in &nets {
                    for scale in [0.1, 1.0, 30.0] {
                        let x: Vec<f64> =
                            (0..dim).map(|_| scale * (2.0 * uniform() - 1.0)).collect();
                        let mut a = vec![0.0; net.padded_nodes()];
                        let mut b = vec![0.0; net.padded_nodes()];
                        let ma = net.activations_padded(&x, &mut a).unwrap();
                        let mb = net.activations_portable(&x, &mut b);
                        assert_eq!(ma.to_bits(), mb.to_bits(), "max, l = {nodes}, dim = {dim}");
                        for (p, q) in a.iter().zip(&b) {
                            assert_eq!(p.to_bits(), q.to_bits(), "l = {nodes}, dim = {dim}");
                        }
                        assert!(a[nodes..].iter().all(|&p| p == 0.0), "padding is zero");
                    }
                }
            }
        }
    }

    #[test]
    fn a_grid_too_large_to_run_is_refused_saying_what_to_do() {
        // the car's 12 inputs on 3 points: 531441 nodes
        let e = RbfNetwork::grid(12, 2, 3, -1.0, 1.0, 1.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("network.grid_points") && e.contains("531441") && e.contains("signals"),
            "{e}"
        );
        // 3^10 = 59049 nodes are built
        assert_eq!(
            RbfNetwork::grid(10, 2, 3, -1.0, 1.0, 1.0).unwrap().nodes(),
            59049
        );
    }
}
