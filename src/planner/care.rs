//! A dense solver for the continuous algebraic Riccati equation
//!
//! A^T P + P A - P G P + Q = 0,  G = B R^-1 B^T,
//!
//! used once, at construction, for (18). No LAPACK: the stabilising solution comes from the
//! matrix sign function of the Hamiltonian [[A, -G], [-Q, -A^T]] (Roberts' method with
//! determinant scaling), polished by Newton-Kleinman steps whose Lyapunov equations are solved
//! by an LU factorisation of their Kronecker form. Sizes here are small (the chain length).
//! Each thread remembers the last few equations it solved, so a batch of runs that share a
//! planner's weights solves them once per thread.

use nalgebra::DMatrix;

use crate::error::{Error, Result};

/// Largest absolute entry of A^T P + P A - P G P + Q.
pub fn care_residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let r = a.transpose() * p + p * a - p * g * p + q;
    r.amax()
}

/// Stabilising solution P = P^T > 0 of A^T P + P A - P G P + Q = 0.
///
/// Requires square `a`, symmetric positive semi-definite `g`, symmetric positive definite `q`,
/// and (A, G) stabilisable; returns [`Error::Riccati`] when the iteration fails or the result is
/// not positive definite.
pub fn solve_care(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    if n == 0 || a.ncols() != n || g.shape() != (n, n) || q.shape() != (n, n) {
        return Err(Error::Riccati(
            "matrices must be square and of one size".into(),
        ));
    }
    if !(a
        .iter()
        .chain(g.iter())
        .chain(q.iter())
        .all(|x| x.is_finite()))
    {
        return Err(Error::Riccati("non-finite coefficient".into()));
    }
    if let Some(p) = solved(a, g, q) {
        return Ok(p);
    }
    let p0 = sign_function_solution(a, g, q)?;
    let p = newton_kleinman(a, g, q, p0)?;
    if p.clone().cholesky().is_none() {
        return Err(Error::Riccati("solution is not positive definite".into()));
    }
    remember(a, g, q, &p);
    Ok(p)
}

/// How many equations (and their solutions) each thread remembers.
const REMEMBERED: usize = 8;

type Solved = ([DMatrix<f64>; 3], DMatrix<f64>);

thread_local! {
    /// The last equations solved on this thread, with their solutions. A batch builds many
    /// planners with the same weights (one per run), and the solution is a function of the
    /// equation's numbers alone, so an equation seen before is not solved again: the same
    /// bits, without the cost that dominated the build of a run.
    static SOLVED: std::cell::RefCell<Vec<Solved>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Whether two matrices hold the same bits (so -0 and 0 differ, as they may in the solution).
fn same_bits(x: &DMatrix<f64>, y: &DMatrix<f64>) -> bool {
    x.shape() == y.shape()
        && x.iter()
            .zip(y.iter())
            .all(|(u, v)| u.to_bits() == v.to_bits())
}

/// The solution of an equation this thread solved before.
fn solved(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    SOLVED.with_borrow(|seen| {
        seen.iter()
            .find(|([sa, sg, sq], _)| same_bits(sa, a) && same_bits(sg, g) && same_bits(sq, q))
            .map(|(_, p)| p.clone())
    })
}

/// Remember an equation and its solution (the oldest is forgotten past [`REMEMBERED`]).
fn remember(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>, p: &DMatrix<f64>) {
    SOLVED.with_borrow_mut(|seen| {
        if seen.len() == REMEMBERED {
            seen.remove(0);
        }
        seen.push(([a.clone(), g.clone(), q.clone()], p.clone()));
    });
}

fn sign_function_solution(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let mut z = DMatrix::<f64>::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-g));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));

    let mut converged = false;
    for _ in 0..200 {
        let lu = z.clone().lu();
        let det = lu.determinant();
        let inv = lu.try_inverse().ok_or_else(|| {
            Error::Riccati("Hamiltonian has eigenvalues on the imaginary axis".into())
        })?;
        let c = if det.is_finite() && det != 0.0 {
            det.abs().powf(-1.0 / (2.0 * n as f64))
        } else {
            1.0
        };
        let next = (&z * c + inv / c) * 0.5;
        let change = (&next - &z).amax();
        let scale = next.amax().max(1.0);
        z = next;
        if !z.iter().all(|x| x.is_finite()) {
            return Err(Error::Riccati("sign iteration overflowed".into()));
        }
        if change <= 1e-13 * scale {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(Error::Riccati("sign iteration did not converge".into()));
    }
    let w11 = z.view((0, 0), (n, n)).into_owned();
    let w12 = z.view((0, n), (n, n)).into_owned();
    let w21 = z.view((n, 0), (n, n)).into_owned();
    let w22 = z.view((n, n), (n, n)).into_owned();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w12);
    lhs.view_mut((n, 0), (n, n)).copy_from(&(w22 + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(w11 + &eye)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-w21));
    let p = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|e| Error::Riccati(format!("least-squares step failed: {e}")))?;
    Ok((&p + p.transpose()) * 0.5)
}

/// Newton-Kleinman refinement: (A - G P)^T P+ + P+ (A - G P) = -(Q + P G P).
fn newton_kleinman(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    mut p: DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut best = care_residual(a, g, q, &p);
    for _ in 0..8 {
        let ak = a - g * &p;
        let akt = ak.transpose();
        let lyap = eye.kronecker(&akt) + akt.kronecker(&eye);
        let rhs = -(q + &p * g * &p);
        let vec_rhs = DMatrix::from_column_slice(n * n, 1, rhs.as_slice());
        let Some(sol) = lyap.lu().solve(&vec_rhs) else {
            break;
        };
        let next = DMatrix::from_column_slice(n, n, sol.as_slice());
        let next = (&next + next.transpose()) * 0.5;
        let res = care_residual(a, g, q, &next);
        if res.is_nan() || res >= best {
            break;
        }
        p = next;
        best = res;
        if best <= 1e-15 * p.amax().max(1.0) {
            break;
        }
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn equation(q: f64) -> [DMatrix<f64>; 3] {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let g = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 100.0]);
        [a, g, DMatrix::identity(2, 2) * q]
    }

    #[test]
    fn a_remembered_solution_is_the_solution_bit_for_bit() {
        let [a, g, q] = equation(10.0);
        // solved on a fresh thread, which has seen nothing
        let (fresh, seen) = {
            let (a, g, q) = (a.clone(), g.clone(), q.clone());
            std::thread::spawn(move || {
                let p = solve_care(&a, &g, &q).unwrap();
                (p, SOLVED.with_borrow(|s| s.len()))
            })
            .join()
            .unwrap()
        };
        assert_eq!(seen, 1);
        let first = solve_care(&a, &g, &q).unwrap();
        let again = solve_care(&a, &g, &q).unwrap();
        assert!(same_bits(&first, &fresh) && same_bits(&again, &fresh));
        assert!(care_residual(&a, &g, &q, &again) < 1e-9);
        // the bits of -0 are another equation (its solution may differ in its last bits)
        let mut a_neg = a.clone();
        a_neg[(0, 0)] = -0.0;
        assert!(solved(&a_neg, &g, &q).is_none());
    }

    #[test]
    fn the_memory_is_bounded_and_every_answer_solves_its_equation() {
        for round in 0..2 {
            for k in 0..2 * REMEMBERED {
                let [a, g, q] = equation(1.0 + k as f64);
                let p = solve_care(&a, &g, &q).unwrap();
                assert!(
                    care_residual(&a, &g, &q, &p) < 1e-8,
                    "round {round}, q = {}",
                    1 + k
                );
                assert!(SOLVED.with_borrow(|s| s.len()) <= REMEMBERED);
            }
        }
    }
}
