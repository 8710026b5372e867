//! The chained form of the unicycle (Section 4): the state transform X = T1(q), the input map
//! v = T2(q) u, their inverses, the chained kinematics (6)/(11), and the transformed dynamics
//! M2, C2, B2 of (7).
//!
//! Reading adopted (see the README): x1 = theta, x2 = x sin(theta) - y cos(theta),
//! x3 = x cos(theta) + y sin(theta); u1 = v2, u2 = v1 - v2 x2.

use nalgebra::{Matrix2, SVector, Vector2, Vector3};

use crate::fastmath;
use crate::system::model::{Geometry, Inertia};

/// sin and cos of the heading, computed once per evaluation and shared by every user.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingTrig {
    /// sin(theta)
    pub sin: f64,
    /// cos(theta)
    pub cos: f64,
}

impl HeadingTrig {
    /// sin and cos of `theta` with one [`fastmath::sin_cos`] call.
    #[inline(always)]
    pub fn of(theta: f64) -> Self {
        let (sin, cos) = fastmath::sin_cos(theta);
        Self { sin, cos }
    }
}

/// X = T1(q) with the heading's sin/cos supplied.
#[inline(always)]
pub fn t1_with(q: &Vector3<f64>, trig: HeadingTrig) -> Vector3<f64> {
    Vector3::new(
        q[2],
        q[0] * trig.sin - q[1] * trig.cos,
        q[0] * trig.cos + q[1] * trig.sin,
    )
}

/// X = T1(q): chained coordinates of the configuration q = [x, y, theta].
pub fn t1(q: &Vector3<f64>) -> Vector3<f64> {
    t1_with(q, HeadingTrig::of(q[2]))
}

/// q = T1^-1(X).
pub fn t1_inverse(x: &Vector3<f64>) -> Vector3<f64> {
    let HeadingTrig { sin, cos } = HeadingTrig::of(x[0]);
    Vector3::new(x[1] * sin + x[2] * cos, -x[1] * cos + x[2] * sin, x[0])
}

/// T2(X) with v = T2 u: [[x2, 1], [1, 0]].
pub fn t2(x2: f64) -> Matrix2<f64> {
    Matrix2::new(x2, 1.0, 1.0, 0.0)
}

/// T2^-1(X) with u = T2^-1 v: [[0, 1], [1, -x2]].
pub fn t2_inverse(x2: f64) -> Matrix2<f64> {
    Matrix2::new(0.0, 1.0, 1.0, -x2)
}

/// u = T2^-1 v: u1 = v2, u2 = v1 - v2 x2.
#[inline(always)]
pub fn velocity_to_chained(x2: f64, v: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(v[1], v[0] - v[1] * x2)
}

/// v = T2 u: v1 = u2 + x2 u1, v2 = u1.
#[inline]
pub fn chained_to_velocity(x2: f64, u: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(u[1] + x2 * u[0], u[0])
}

/// The single-chain kinematics (11): x1' = u1, x_i' = x_{i+1} u1 (2 <= i <= n-1), x_n' = u2.
#[inline(always)]
pub fn chained_rate<const N: usize>(x: &SVector<f64, N>, u: &Vector2<f64>) -> SVector<f64, N> {
    let mut dx = SVector::<f64, N>::zeros();
    if N == 0 {
        return dx;
    }
    dx[0] = u[0];
    for i in 1..N.saturating_sub(1) {
        dx[i] = x[i + 1] * u[0];
    }
    if N >= 2 {
        dx[N - 1] = u[1];
    }
    dx
}

/// M2(X) = T2^T M1 T2 = [[x2^2 m0 + I0, x2 m0], [x2 m0, m0]].
pub fn m2(inertia: &Inertia, x2: f64) -> Matrix2<f64> {
    let m0 = inertia.mass;
    Matrix2::new(x2 * x2 * m0 + inertia.inertia, x2 * m0, x2 * m0, m0)
}

/// C2(X, X') = T2^T M1 T2' = [[x2 x2' m0, 0], [m0 x2', 0]].
pub fn c2(inertia: &Inertia, x2: f64, x2_dot: f64) -> Matrix2<f64> {
    let m0 = inertia.mass;
    Matrix2::new(x2 * x2_dot * m0, 0.0, m0 * x2_dot, 0.0)
}

/// B2(X) = T2^T B1 = 1/R [[x2 + L, x2 - L], [1, 1]].
pub fn b2(geometry: &Geometry, x2: f64) -> Matrix2<f64> {
    let l = geometry.half_axle;
    Matrix2::new(x2 + l, x2 - l, 1.0, 1.0) / geometry.wheel_radius
}

/// B2^+ = B2^T (B2 B2^T)^-1, which for the square, always invertible B2 (det = 2L/R^2) is
/// B2^-1 = R/(2L) [[1, -(x2 - L)], [-1, x2 + L]].
pub fn b2_pinv(geometry: &Geometry, x2: f64) -> Matrix2<f64> {
    let l = geometry.half_axle;
    let s = geometry.wheel_radius / (2.0 * l);
    Matrix2::new(s, -(x2 - l) * s, -s, (x2 + l) * s)
}

/// B2^+ f without forming the matrix.
#[inline(always)]
pub fn b2_pinv_mul(geometry: &Geometry, x2: f64, f: &Vector2<f64>) -> Vector2<f64> {
    let l = geometry.half_axle;
    let s = geometry.wheel_radius / (2.0 * l);
    Vector2::new(s * (f[0] - (x2 - l) * f[1]), s * (-f[0] + (x2 + l) * f[1]))
}
