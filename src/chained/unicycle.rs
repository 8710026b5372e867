//! The chained form of the unicycle (Section 4): the state transform X = T1(q), the input map
//! v = T2(q) u, their inverses, the chained kinematics (6)/(11), and the transformed dynamics
//! M2, C2, B2 of (7).
//!
//! Reading adopted (see the README): x1 = theta, x2 = x sin(theta) - y cos(theta),
//! x3 = x cos(theta) + y sin(theta); u1 = v2, u2 = v1 - v2 x2.

use nalgebra::{Matrix2, SVector, Vector2, Vector3};

use super::ChainedSystem;
use crate::chained::model::{Geometry, Inertia};
use crate::error::Result;
use crate::fastmath;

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

/// The unicycle (29) as a [`ChainedSystem`] in the world chart of Section 4 (the functions
/// above, in the world frame): q = [x, y, theta], v = [v1, v2] (speed along the heading, yaw
/// rate), M1 = diag(m0, I0), C1 = 0, B1 = 1/R [[1, 1], [L, -L]].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unicycle {
    /// Wheel radius and half axle, what B1 needs.
    pub geometry: Geometry,
}

impl ChainedSystem<3> for Unicycle {
    type Inertia = Inertia;

    fn kinematics(&self, q: &Vector3<f64>, v: &Vector2<f64>) -> Vector3<f64> {
        let HeadingTrig { sin, cos } = HeadingTrig::of(q[2]);
        Vector3::new(v[0] * cos, v[0] * sin, v[1])
    }

    fn t1(&self, q: &Vector3<f64>) -> Result<Vector3<f64>> {
        Ok(t1(q))
    }

    fn t1_inverse(&self, x: &Vector3<f64>) -> Result<Vector3<f64>> {
        Ok(t1_inverse(x))
    }

    fn t2(&self, q: &Vector3<f64>) -> Matrix2<f64> {
        t2(t1(q)[1])
    }

    fn t2_inverse(&self, q: &Vector3<f64>) -> Matrix2<f64> {
        t2_inverse(t1(q)[1])
    }

    /// T2' = [[x2', 0], [0, 0]] with x2' = x3 u1 = x3 v2.
    fn t2_dot(&self, q: &Vector3<f64>, v: &Vector2<f64>) -> Matrix2<f64> {
        Matrix2::new(t1(q)[2] * v[1], 0.0, 0.0, 0.0)
    }

    fn m1(&self, inertia: &Inertia, _q: &Vector3<f64>) -> Matrix2<f64> {
        inertia.m1()
    }

    fn c1(&self, _inertia: &Inertia, _q: &Vector3<f64>, _v: &Vector2<f64>) -> Matrix2<f64> {
        Matrix2::zeros()
    }

    fn b1(&self, _q: &Vector3<f64>) -> Matrix2<f64> {
        self.geometry.b1()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chained::check_system;

    #[test]
    fn the_unicycle_as_a_chained_system_is_the_paper_s_m2_c2_b2_and_passes_every_check() {
        let unicycle = Unicycle {
            geometry: Geometry::new(0.1, 0.2).unwrap(),
        };
        let inertia = Inertia::new(0.7, 0.3).unwrap();
        for (i, (q, v)) in [
            ([0.3, -1.2, 0.4], [0.8, 1.1]),
            ([2.0, 0.5, -2.9], [-0.4, 0.2]),
            ([-1.5, 3.0, 7.0], [1.5, -2.0]),
        ]
        .into_iter()
        .enumerate()
        {
            let (q, v) = (Vector3::from(q), Vector2::from(v));
            let x = t1(&q);
            let x2_dot = x[2] * v[1];
            let cases = [
                (unicycle.m2(&inertia, &q), m2(&inertia, x[1])),
                (unicycle.c2(&inertia, &q, &v), c2(&inertia, x[1], x2_dot)),
                (unicycle.b2(&q), b2(&unicycle.geometry, x[1])),
            ];
            for (from_trait, paper) in cases {
                assert!(
                    (from_trait - paper).norm() < 1e-12,
                    "case {i}: {from_trait} vs {paper}"
                );
            }
            check_system(&unicycle, &inertia, q, v, 1e-6).unwrap();
        }
    }

    /// check_system finds what is wrong: a T2' that is not T2's derivative, a Coriolis matrix
    /// that breaks Property 2.
    #[test]
    fn check_system_names_the_check_that_fails() {
        /// The unicycle with one formula spoiled.
        struct Spoiled(Unicycle, &'static str);
        impl ChainedSystem<3> for Spoiled {
            type Inertia = Inertia;
            fn kinematics(&self, q: &Vector3<f64>, v: &Vector2<f64>) -> Vector3<f64> {
                self.0.kinematics(q, v)
            }
            fn t1(&self, q: &Vector3<f64>) -> Result<Vector3<f64>> {
                self.0.t1(q)
            }
            fn t1_inverse(&self, x: &Vector3<f64>) -> Result<Vector3<f64>> {
                self.0.t1_inverse(x)
            }
            fn t2(&self, q: &Vector3<f64>) -> Matrix2<f64> {
                self.0.t2(q)
            }
            fn t2_dot(&self, q: &Vector3<f64>, v: &Vector2<f64>) -> Matrix2<f64> {
                let d = self.0.t2_dot(q, v);
                if self.1 == "t2_dot" {
                    d * 1.01
                } else {
                    d
                }
            }
            fn m1(&self, inertia: &Inertia, q: &Vector3<f64>) -> Matrix2<f64> {
                self.0.m1(inertia, q)
            }
            fn c1(&self, inertia: &Inertia, q: &Vector3<f64>, v: &Vector2<f64>) -> Matrix2<f64> {
                let c = self.0.c1(inertia, q, v);
                if self.1 == "c1" {
                    c + Matrix2::new(0.0, 0.0, 0.3, 0.0)
                } else {
                    c
                }
            }
            fn b1(&self, q: &Vector3<f64>) -> Matrix2<f64> {
                self.0.b1(q)
            }
        }
        let unicycle = Unicycle {
            geometry: Geometry::new(0.1, 0.2).unwrap(),
        };
        let inertia = Inertia::new(0.7, 0.3).unwrap();
        let (q, v) = (Vector3::new(0.3, -1.2, 0.4), Vector2::new(0.8, 1.1));
        // a wrong T2' spoils C2 = T2^T (M1 T2' + C1 T2) too: Property 2 is the first to fail
        for spoiled in ["t2_dot", "c1"] {
            let e = check_system(&Spoiled(unicycle, spoiled), &inertia, q, v, 1e-6).unwrap_err();
            assert!(
                e.contains("M2' - 2 C2 not skew-symmetric"),
                "{spoiled}: {e}"
            );
        }
        assert!(check_system(&Spoiled(unicycle, "none"), &inertia, q, v, 1e-6).is_ok());
    }
}
