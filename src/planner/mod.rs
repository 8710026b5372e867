//! The kinematic planner of Theorem 1: the near-optimal control (17) with P2 from the Riccati
//! equation (18), for a single chain of length `N` (N = 3 for the unicycle).

pub mod care;
pub mod kanayama;

use nalgebra::{DMatrix, SMatrix, SVector, Vector2};

use crate::error::{Error, Result};
use crate::planner::care::{care_residual, solve_care};
use crate::reference::ChainedRef;
use crate::validate;

/// What the planner hands to the dynamic controller at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan<const N: usize = 3> {
    /// x_e = X - X_d
    pub x_e: SVector<f64, N>,
    /// x_e' = X' - X_d'
    pub x_e_dot: SVector<f64, N>,
    /// u* of (17)
    pub u_star: Vector2<f64>,
    /// u*' (analytic)
    pub u_star_dot: Vector2<f64>,
    /// P x_e with P = diag{p1, P2}
    pub p_xe: SVector<f64, N>,
    /// (H + G)^T P x_e, the cross term of (22) (without its factor 2)
    pub cross: Vector2<f64>,
}

/// Turns the chained state and reference into the kinematic control u* and what (22) needs.
pub trait KinematicPlanner<const N: usize = 3> {
    /// Plan at the chained state `x` moving at `x_dot` (from the measured u) for reference `r`.
    fn plan(&self, x: &SVector<f64, N>, x_dot: &SVector<f64, N>, r: &ChainedRef<N>) -> Plan<N>;
}

/// A borrowed planner is a planner (so a simulator can run over borrowed parts).
impl<const N: usize, T: KinematicPlanner<N> + ?Sized> KinematicPlanner<N> for &T {
    #[inline(always)]
    fn plan(&self, x: &SVector<f64, N>, x_dot: &SVector<f64, N>, r: &ChainedRef<N>) -> Plan<N> {
        (**self).plan(x, x_dot, r)
    }
}

/// Weights of the cost in Theorem 1: Q = diag{q1, Q2}, R = diag{r1, r2}.
///
/// `q2` is the diagonal of Q2 (length N - 1). For a time-varying u1d(t) the planner uses
/// Q2(t) = |u1d(t)| Q2 and r2(t) = r2 / |u1d(t)| (see [`RiccatiPlanner`]); for |u1d| = 1, as in
/// the paper, these are exactly Q2 and r2.
#[derive(Debug, Clone, PartialEq)]
pub struct RiccatiWeights {
    /// q1 > 0
    pub q1: f64,
    /// r1 > 0
    pub r1: f64,
    /// diag(Q2), entries > 0, length N - 1
    pub q2: Vec<f64>,
    /// r2 > 0
    pub r2: f64,
}

impl RiccatiWeights {
    /// Section 4: Q = 10 I, R = 0.01 I, read as q1 = 10, Q2 = 10 I_{N-1}, r1 = r2 = 0.01.
    pub fn paper(n: usize) -> Self {
        Self {
            q1: 10.0,
            r1: 0.01,
            q2: vec![10.0; n.saturating_sub(1)],
            r2: 0.01,
        }
    }
}

/// The Riccati-based planner (17)-(18).
///
/// u1* = -(p1 / r1) x1e + u1d with p1 = sqrt(q1 r1);
/// u2* = -r2(t)^-1 H2^T P2 z + u2d with z = [x2e, ..., xne].
///
/// With F2(t) = u1d(t) F2*, Q2(t) = |u1d| Q2 and r2(t) = r2 / |u1d|, equation (18) holds with
/// P2' = 0 and P2 = P2(sign u1d), the stabilising solution of
/// s (P2 F2* + F2*^T P2) - P2 H2 H2^T P2 / r2 + Q2 = 0, s = sign(u1d).
/// Both signs are solved at construction (P2 for s = -1 equals D P2 D, D = diag(1, -1, 1, ...)),
/// so the planner is exact and causal for any u1d(t) that does not cross zero.
#[derive(Debug, Clone, PartialEq)]
pub struct RiccatiPlanner<const N: usize = 3> {
    weights: RiccatiWeights,
    p1: f64,
    /// p1 / r1 and 1 / r2, precomputed
    gain_x1: f64,
    inv_r2: f64,
    /// diag{p1, P2} for u1d > 0
    p_pos: SMatrix<f64, N, N>,
    /// diag{p1, P2} for u1d < 0
    p_neg: SMatrix<f64, N, N>,
}

impl<const N: usize> RiccatiPlanner<N> {
    /// Validate the weights and solve (18) for both signs of u1d.
    pub fn new(weights: RiccatiWeights) -> Result<Self> {
        if N < 2 {
            return Err(Error::Invalid {
                field: "N".into(),
                reason: format!("chain length must be >= 2, got {N}"),
            });
        }
        validate::positive("q1", weights.q1)?;
        validate::positive("r1", weights.r1)?;
        validate::positive("r2", weights.r2)?;
        validate::length("q2", weights.q2.len(), N - 1)?;
        validate::all_positive("q2", &weights.q2)?;
        let p1 = (weights.q1 * weights.r1).sqrt();
        let p_pos = Self::assemble(p1, &Self::solve_p2(&weights, 1.0)?);
        let p_neg = Self::assemble(p1, &Self::solve_p2(&weights, -1.0)?);
        Ok(Self {
            gain_x1: p1 / weights.r1,
            inv_r2: 1.0 / weights.r2,
            weights,
            p1,
            p_pos,
            p_neg,
        })
    }

    /// The paper's planner for this chain length (Section 4 weights).
    pub fn paper() -> Result<Self> {
        Self::new(RiccatiWeights::paper(N))
    }

    /// F2* of (13): ones on the superdiagonal, size N - 1.
    pub fn f2_star() -> DMatrix<f64> {
        let nz = N - 1;
        DMatrix::from_fn(nz, nz, |i, j| if j == i + 1 { 1.0 } else { 0.0 })
    }

    /// H2 H2^T: a single one in the last diagonal entry, size N - 1.
    fn h2h2t() -> DMatrix<f64> {
        let nz = N - 1;
        DMatrix::from_fn(
            nz,
            nz,
            |i, j| if i == nz - 1 && j == nz - 1 { 1.0 } else { 0.0 },
        )
    }

    fn solve_p2(w: &RiccatiWeights, sign: f64) -> Result<DMatrix<f64>> {
        let a = Self::f2_star() * sign;
        let g = Self::h2h2t() / w.r2;
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&w.q2));
        solve_care(&a, &g, &q)
    }

    fn assemble(p1: f64, p2: &DMatrix<f64>) -> SMatrix<f64, N, N> {
        let mut p = SMatrix::<f64, N, N>::zeros();
        p[(0, 0)] = p1;
        for i in 1..N {
            for j in 1..N {
                p[(i, j)] = p2[(i - 1, j - 1)];
            }
        }
        p
    }

    /// The weights this planner was built with.
    pub fn weights(&self) -> &RiccatiWeights {
        &self.weights
    }

    /// p1 = sqrt(q1 r1).
    pub fn p1(&self) -> f64 {
        self.p1
    }

    /// p1 / r1 and 1 / r2, as [`KinematicPlanner::plan`] uses them.
    #[cfg(feature = "scenario")]
    pub(crate) fn gains(&self) -> (f64, f64) {
        (self.gain_x1, self.inv_r2)
    }

    /// P = diag{p1, P2} in use when the reference's u1d has the sign of `u1d`.
    #[inline(always)]
    pub fn p(&self, u1d: f64) -> &SMatrix<f64, N, N> {
        if u1d < 0.0 {
            &self.p_neg
        } else {
            &self.p_pos
        }
    }

    /// P2 (size N - 1) in use for this sign of u1d.
    pub fn p2(&self, u1d: f64) -> DMatrix<f64> {
        let p = self.p(u1d);
        DMatrix::from_fn(N - 1, N - 1, |i, j| p[(i + 1, j + 1)])
    }

    /// Largest absolute entry of the left side of (18) at an instant where the reference has
    /// u1d(t) = `u1d` (P2' = 0 by construction): P2 F2 + F2^T P2 - P2 H2 r2(t)^-1 H2^T P2 + Q2(t).
    pub fn riccati_residual(&self, u1d: f64) -> f64 {
        let scale = u1d.abs();
        let a = Self::f2_star() * u1d;
        let g = Self::h2h2t() * (scale / self.weights.r2);
        let q =
            DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&self.weights.q2)) * scale;
        care_residual(&a, &g, &q, &self.p2(u1d))
    }
}

impl<const N: usize> KinematicPlanner<N> for RiccatiPlanner<N> {
    #[inline(always)]
    fn plan(&self, x: &SVector<f64, N>, x_dot: &SVector<f64, N>, r: &ChainedRef<N>) -> Plan<N> {
        let x_e = x - r.x;
        let x_e_dot = x_dot - r.x_dot;
        let (u1d, u1d_dot) = (r.u[0], r.u_dot[0]);
        let p = self.p(u1d);
        let (p_xe, p_xe_dot) = (mat_vec(p, &x_e), mat_vec(p, &x_e_dot));
        let k1 = self.gain_x1;
        // r2(t)^-1 = |u1d| / r2 and its derivative sign(u1d) u1d' / r2.
        let g = u1d.abs() * self.inv_r2;
        let sign = if u1d < 0.0 {
            -1.0
        } else if u1d > 0.0 {
            1.0
        } else {
            0.0
        };
        let g_dot = sign * u1d_dot * self.inv_r2;
        let last = N - 1;
        let u_star = Vector2::new(-k1 * x_e[0] + r.u[0], -g * p_xe[last] + r.u[1]);
        let u_star_dot = Vector2::new(
            -k1 * x_e_dot[0] + r.u_dot[0],
            -g_dot * p_xe[last] - g * p_xe_dot[last] + r.u_dot[1],
        );
        // (H + G)^T P x_e: H = diag{1, H2}, G's first column is [0, x3, ..., xn, 0].
        let mut first = p_xe[0];
        for i in 1..last {
            first += x[i + 1] * p_xe[i];
        }
        Plan {
            x_e,
            x_e_dot,
            u_star,
            u_star_dot,
            p_xe,
            cross: Vector2::new(first, p_xe[last]),
        }
    }
}

/// P x for a small fixed-size P, written out so that it is always inlined and unrolled.
#[inline(always)]
fn mat_vec<const N: usize>(p: &SMatrix<f64, N, N>, x: &SVector<f64, N>) -> SVector<f64, N> {
    let mut y = SVector::<f64, N>::zeros();
    for i in 0..N {
        // from the first product, as nalgebra's product does (signed zeros included)
        let mut acc = p[(i, 0)] * x[0];
        for j in 1..N {
            acc += p[(i, j)] * x[j];
        }
        y[i] = acc;
    }
    y
}
