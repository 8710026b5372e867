//! Dormand-Prince 5(4): an embedded Runge-Kutta pair with step-size control, for runs whose
//! fixed step would have to be small everywhere because it must be small somewhere (a robot
//! far from its reference, a stiff start).
//!
//! One call covers a whole output interval [t, t + h] in as many accepted substeps as the
//! tolerance needs (error per substep: the RMS over the state of e_i / (atol + rtol |y_i|) must
//! be <= 1), so a run's records stay on its output grid. The substep size carries over from one
//! interval to the next. It is first-same-as-last: the seventh stage of a substep is the first
//! of the next. With sgn switching the right-hand side jumps inside every substep, the error
//! estimate never falls and the substep shrinks towards the floor: use a boundary layer.

use super::OdeSystem;
use crate::error::{Error, Result, Short};

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// The fifth-order weights (the last row of A; the seventh stage has weight 0).
const B: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
/// Fifth- minus fourth-order weights: the local error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Substeps allowed per output interval before the step is declared stuck.
const MAX_SUBSTEPS: usize = 1_000_000;

/// Tolerances of the adaptive step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// relative tolerance
    pub rtol: f64,
    /// absolute tolerance
    pub atol: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
        }
    }
}

/// The stage buffers and the carried substep size, allocated once.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Dopri {
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    next: Vec<f64>,
    substep: Option<f64>,
    pub(crate) tolerance: Tolerance,
}

impl Dopri {
    pub(crate) fn new(dim: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; dim]),
            tmp: vec![0.0; dim],
            next: vec![0.0; dim],
            substep: None,
            tolerance: Tolerance::default(),
        }
    }

    /// Advance `y` from `t` to `t + h` in accepted substeps; `first` receives f(t, y) (the
    /// derivative the caller reports as the step's first). Returns the first stage's
    /// by-product; `on_stage` receives every accepted stage's by-product with its weight in the
    /// mean over [t, t + h].
    ///
    /// # Errors
    ///
    /// The system's errors; [`Error::Invalid`] naming `simulation.integrator` when the substep
    /// falls below 1e-14 of the interval without meeting the tolerance.
    pub(crate) fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
        first: &mut [f64],
    ) -> Result<S::Output> {
        let end = t + h;
        let out0 = sys.first_stage(t, y, first)?;
        self.k[0].copy_from_slice(first);
        // by-products of stages 1..=6 of the current substep, and of its stage 0 after the
        // first substep (the previous substep's stage 6)
        let mut outs: [Option<S::Output>; 6] = Default::default();
        let mut carried: Option<S::Output> = None;
        let mut s = t;
        let mut hs = self.substep.unwrap_or(h).min(h);
        let mut reported = false;
        let floor = 1e-14 * h.abs();
        for _ in 0..MAX_SUBSTEPS {
            let last = s + hs >= end - 1e-12 * h.abs();
            if last {
                hs = end - s;
            }
            for i in 1..7 {
                for (j, tj) in self.tmp.iter_mut().enumerate() {
                    let mut acc = y[j];
                    for (m, a) in A[i].iter().enumerate().take(i) {
                        acc += hs * a * self.k[m][j];
                    }
                    *tj = acc;
                }
                let (_, rest) = self.k.split_at_mut(i);
                outs[i - 1] = Some(sys.rhs(s + C[i] * hs, &self.tmp, &mut rest[0])?);
            }
            // the fifth-order solution is the seventh stage's input
            self.next.copy_from_slice(&self.tmp);
            let tol = self.tolerance;
            let mut sum = 0.0;
            for (j, (&yj, &nj)) in y.iter().zip(&self.next).enumerate() {
                let e: f64 = hs * (0..7).map(|m| E[m] * self.k[m][j]).sum::<f64>();
                let scale = tol.atol + tol.rtol * yj.abs().max(nj.abs());
                sum += (e / scale).powi(2);
            }
            let err = (sum / y.len().max(1) as f64).sqrt();
            let accepted = err <= 1.0;
            if !accepted {
                hs *= if err.is_finite() {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 1.0)
                } else {
                    0.25
                };
                if hs <= floor {
                    break;
                }
                continue;
            }
            let grow = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            // accepted: report its stages, weighted by their share of the interval
            let mut report = |b: f64, o: &S::Output| {
                if b != 0.0 {
                    sys.on_stage(usize::from(reported), b * hs / h, o);
                    reported = true;
                }
            };
            match &carried {
                None => report(B[0], &out0),
                Some(o) => report(B[0], o),
            }
            for (m, o) in outs.iter().enumerate() {
                if let Some(o) = o {
                    report(B[m + 1], o);
                }
            }
            y.copy_from_slice(&self.next);
            s += hs;
            if last {
                return Ok(out0);
            }
            self.substep = Some(hs * grow);
            // first same as last
            let (k0, rest) = self.k.split_at_mut(1);
            k0[0].copy_from_slice(&rest[5]);
            carried = outs[5].take();
            hs = (hs * grow).min(end - s);
        }
        Err(Error::Invalid {
            field: "simulation.integrator".into(),
            reason: format!(
                "rk45 could not meet its tolerance (rtol {}, atol {}) between t = {} and {}: \
                 the step fell below 1e-14 of the interval (a right-hand side that jumps, as sgn \
                 switching does, defeats step control: use a boundary layer; a state that blows \
                 up does too)",
                self.tolerance.rtol,
                self.tolerance.atol,
                Short(t),
                Short(end)
            ),
        })
    }

    /// Forget the carried substep size.
    pub(crate) fn reset(&mut self) {
        self.substep = None;
    }
}
