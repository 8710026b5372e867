//! The robot as a chained system: its physical parameters ([`model`]), the trait that a
//! nonholonomic system reducible to the chained form (11) implements ([`ChainedSystem`]), and
//! the systems themselves: the unicycle of Section 4 ([`unicycle`]) and the car-like robot
//! ([`car`]).

pub mod car;
pub mod model;
pub mod unicycle;

use nalgebra::{Matrix2, SVector, Vector2};

use crate::chained::model::Geometry;
use crate::chart::InputMatrix;
use crate::error::Result;

pub use car::{Car, CarInertia};
pub use unicycle::Unicycle;

/// A nonholonomic mechanical system with `N` configuration coordinates q, two reduced
/// velocities v (the kinematics (4): q' = S(q) v) and two inputs tau, in the single-chain form
/// (11) with n = `N`.
///
/// The reduced dynamics (5) are M1(q) v' + C1(q, v) v = B1(q) tau - d. The transform X = T1(q),
/// v = T2(q) u turns the kinematics into (11) (X' = [`chained_rate`](unicycle::chained_rate)(X,
/// u)) and the dynamics into (7): M2 u' + C2 u = B2 tau - T2^T d with M2 = T2^T M1 T2,
/// C2 = T2^T (M1 T2' + C1 T2), B2 = T2^T B1 (the provided methods). If M1' - 2 C1 is
/// skew-symmetric, so is M2' - 2 C2 (Property 2).
///
/// `self` holds what a controller knows (the kinematic and actuator geometry that T1, T2 and B1
/// need); [`ChainedSystem::Inertia`] what it does not (the parameters in M1 and C1).
///
/// T1 is defined on a part of the configuration space only (the car's |theta| < pi/2, say):
/// [`ChainedSystem::t1`] refuses a configuration outside it with an error naming the coordinate,
/// never a silent NaN.
pub trait ChainedSystem<const N: usize> {
    /// The inertial parameters in M1 and C1 (the unknowns of the paper's h).
    type Inertia;

    /// q' = S(q) v, (4).
    fn kinematics(&self, q: &SVector<f64, N>, v: &Vector2<f64>) -> SVector<f64, N>;

    /// X = T1(q).
    ///
    /// # Errors
    ///
    /// [`crate::Error::Invalid`] naming the coordinate when q is outside the chart.
    fn t1(&self, q: &SVector<f64, N>) -> Result<SVector<f64, N>>;

    /// q = T1^-1(X).
    ///
    /// # Errors
    ///
    /// [`crate::Error::Invalid`] when X is not the image of a configuration in the chart.
    fn t1_inverse(&self, x: &SVector<f64, N>) -> Result<SVector<f64, N>>;

    /// T2(q), with v = T2 u (invertible inside the chart).
    fn t2(&self, q: &SVector<f64, N>) -> Matrix2<f64>;

    /// T2' = d/dt T2(q(t)) along q' = S(q) v.
    fn t2_dot(&self, q: &SVector<f64, N>, v: &Vector2<f64>) -> Matrix2<f64>;

    /// M1(q), symmetric positive definite.
    fn m1(&self, inertia: &Self::Inertia, q: &SVector<f64, N>) -> Matrix2<f64>;

    /// C1(q, v), the velocity terms of (5) as C1 v.
    fn c1(&self, inertia: &Self::Inertia, q: &SVector<f64, N>, v: &Vector2<f64>) -> Matrix2<f64>;

    /// B1(q): how the inputs tau enter (5).
    fn b1(&self, q: &SVector<f64, N>) -> Matrix2<f64>;

    /// T2^-1(q) (NaN entries where T2 is singular, on the chart's edge).
    fn t2_inverse(&self, q: &SVector<f64, N>) -> Matrix2<f64> {
        self.t2(q)
            .try_inverse()
            .unwrap_or_else(|| Matrix2::from_element(f64::NAN))
    }

    /// (X, u) = (T1(q), T2^-1(q) v).
    ///
    /// # Errors
    ///
    /// As [`ChainedSystem::t1`].
    fn to_chained(
        &self,
        q: &SVector<f64, N>,
        v: &Vector2<f64>,
    ) -> Result<(SVector<f64, N>, Vector2<f64>)> {
        Ok((self.t1(q)?, self.t2_inverse(q) * v))
    }

    /// M2 = T2^T M1 T2 of (7).
    fn m2(&self, inertia: &Self::Inertia, q: &SVector<f64, N>) -> Matrix2<f64> {
        let t2 = self.t2(q);
        t2.transpose() * self.m1(inertia, q) * t2
    }

    /// C2 = T2^T (M1 T2' + C1 T2) of (7).
    fn c2(&self, inertia: &Self::Inertia, q: &SVector<f64, N>, v: &Vector2<f64>) -> Matrix2<f64> {
        let t2 = self.t2(q);
        t2.transpose() * (self.m1(inertia, q) * self.t2_dot(q, v) + self.c1(inertia, q, v) * t2)
    }

    /// B2 = T2^T B1 of (7).
    fn b2(&self, q: &SVector<f64, N>) -> Matrix2<f64> {
        self.t2(q).transpose() * self.b1(q)
    }
}

/// What a controller knows of how its two inputs act: B2^+ f = (T2^T B1)^-1 f, the inputs that
/// produce the chained-form force f, from the chart's input map (T2 at the measured state).
/// The unicycle's [`Geometry`] and the [`Car`] implement it.
pub trait Actuation {
    /// B2^+ f at the input map `input`.
    fn b2_pinv_mul(&self, input: &InputMatrix, f: &Vector2<f64>) -> Vector2<f64>;
}

impl Actuation for Geometry {
    #[inline(always)]
    fn b2_pinv_mul(&self, input: &InputMatrix, f: &Vector2<f64>) -> Vector2<f64> {
        input.b2_pinv_mul(self, f)
    }
}

/// Checks every [`ChainedSystem`] must pass, for a new robot's tests: at `q` moving with `v`,
/// M2 symmetric positive definite, M2' - 2 C2 skew-symmetric (M2' by central differences along
/// the motion), the chained kinematics (11) against finite differences of T1 along the motion,
/// T1^-1 T1 = id, T2 T2^-1 = id and T2' against finite differences. `tol` bounds each residual
/// (the differences' step is 1e-6: their truncation error grows with the curvature of T1 and
/// T2, so near a chart's edge a larger `tol` is needed).
///
/// # Errors
///
/// The first check that fails, with the numbers (or T1's error for a `q` outside the chart).
pub fn check_system<const N: usize, S: ChainedSystem<N>>(
    system: &S,
    inertia: &S::Inertia,
    q: SVector<f64, N>,
    v: Vector2<f64>,
    tol: f64,
) -> std::result::Result<(), String> {
    let fail = |what: String| Err(what);
    let chart = |e: crate::error::Error| e.to_string();
    let h = 1e-6;
    let q_dot = system.kinematics(&q, &v);
    let (qa, qb) = (q - q_dot * h, q + q_dot * h);
    // M2 symmetric positive definite
    let m2 = system.m2(inertia, &q);
    if (m2 - m2.transpose()).norm() >= tol {
        return fail(format!("M2 not symmetric: {m2}"));
    }
    if !(m2[(0, 0)] > 0.0 && m2.determinant() > 0.0) {
        return fail(format!("M2 not positive definite: {m2}"));
    }
    // Property 2
    let m2_dot = (system.m2(inertia, &qb) - system.m2(inertia, &qa)) / (2.0 * h);
    let s = m2_dot - system.c2(inertia, &q, &v) * 2.0;
    if (s + s.transpose()).norm() >= tol {
        return fail(format!("M2' - 2 C2 not skew-symmetric: {s}"));
    }
    // the chained kinematics (11) along the motion
    let (x, u) = system.to_chained(&q, &v).map_err(chart)?;
    let x_dot = (system.t1(&qb).map_err(chart)? - system.t1(&qa).map_err(chart)?) / (2.0 * h);
    let chained = unicycle::chained_rate(&x, &u);
    if (x_dot - chained).norm() >= tol {
        return fail(format!("X' = {x_dot} but (11) gives {chained}"));
    }
    // inverses
    let back = system.t1_inverse(&x).map_err(chart)?;
    if (back - q).norm() >= tol {
        return fail(format!("T1^-1 T1 q = {back}, q = {q}"));
    }
    let id = system.t2(&q) * system.t2_inverse(&q);
    if (id - Matrix2::identity()).norm() >= tol {
        return fail(format!("T2 T2^-1 = {id}"));
    }
    // T2' along the motion
    let t2_dot = (system.t2(&qb) - system.t2(&qa)) / (2.0 * h);
    if (t2_dot - system.t2_dot(&q, &v)).norm() >= tol {
        return fail(format!(
            "T2' = {t2_dot} by differences, {} analytic",
            system.t2_dot(&q, &v)
        ));
    }
    Ok(())
}
