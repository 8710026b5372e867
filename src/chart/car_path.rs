//! The car's path chart: the chained form (11) with n = 4 about the reference's own path, so
//! the car can follow roads that turn past 90 degrees (its world chart needs |theta| < pi/2).
//!
//! As for the unicycle ([`super::PathChart`]) the reference's rear-axle path is parameterised
//! by its own time sigma, with speed v_d(sigma) > 0 and yaw rate w_d(sigma); the robot's
//! projection onto it is sigma, d its signed lateral deviation (positive to the left),
//! theta~ = theta - theta_d(sigma) its heading error, and a = v_d - w_d d. Write
//! T = tan(theta~), S = 1 / cos(theta~) = sqrt(1 + T^2), P = tan(phi) / l and primes for
//! d/dsigma. Then
//!
//! ```text
//! x1 = sigma,  x2 = d,  x3 = a T,
//! x4 = g T + a^2 P S^3 - w_d a (1 + 2 T^2),   g = v_d' - w_d' d,
//! u1 = sigma' = v cos(theta~) / a,  u2 = x4'.
//! ```
//!
//! x1' = u1 and x2' = x3 u1 hold as for the unicycle; x3' = a' T + a T' with a' = (g - w_d x3)
//! u1 and T' = S^2 theta~' = S^2 (a P S - w_d) u1 (theta' = v P, v = a S u1) gives x3' = x4 u1.
//! Differentiating x4 along the motion,
//!
//! ```text
//! u2 = alpha u1 + beta w,   beta = dx4/dphi = a^2 S^3 (1 + tan^2(phi)) / l,
//! alpha = dx4/dsigma + a T dx4/dd + S^2 (a P S - w_d) dx4/dT,
//! dx4/dsigma = (v_d'' - w_d'' d) T + 2 a g P S^3 - (w_d' a + w_d g) (1 + 2 T^2),
//! dx4/dd = -w_d' T - 2 a w_d P S^3 + w_d^2 (1 + 2 T^2),
//! dx4/dT = g + 3 a^2 P T S - 4 w_d a T,
//! ```
//!
//! so T2^-1 = [[cos(theta~) / a, 0], [alpha cos(theta~) / a, beta]] (u = T2^-1 v with v =
//! [v, w], w the steering rate). On the path (d = 0, theta~ = 0, tan(phi_d) = l w_d / v_d)
//! x4 = 0: the reference is X_d = [t, 0, 0, 0], u_d = [1, 0] for every path, so P2 of (18) is
//! the constant one and nothing depends on a frame. The chart holds while |theta~| < pi/2,
//! |phi| < pi/2 and a > 0; leaving it is an error naming `planner.chart`.

use nalgebra::{Vector2, Vector4};

use super::path::{outside, positive};
use super::{ChartPoint, InputMatrix};
use crate::error::Result;
use crate::fastmath;
use crate::metrics::wrap_angle;
use crate::plant::Measurement;

/// The reference's rear-axle path at one parameter sigma: the pose and the speed and yaw rate
/// with their first two derivatives in sigma.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathJet {
    /// [x_d, y_d, theta_d]
    pub pose: [f64; 3],
    /// [v_d, v_d', v_d'']
    pub v: [f64; 3],
    /// [w_d, w_d', w_d''] (the yaw rate theta_d')
    pub w: [f64; 3],
}

/// The car's path-chart point of the measurement `m` = ([x, y, theta, phi], [v, w]) about the
/// path point `jet` at its projection `sigma`, for wheelbase `l` (`t`: the time, for the
/// error).
///
/// # Errors
///
/// [`crate::Error::Invalid`] naming `planner.chart` when the car is outside the chart
/// (|theta~| or |phi| >= pi/2, or beyond the radius of curvature, a <= 0).
pub fn car_path_point(
    jet: &PathJet,
    sigma: f64,
    l: f64,
    t: f64,
    m: &Measurement<4>,
) -> Result<ChartPoint<4>> {
    let [xd, yd, thd] = jet.pose;
    let (sn, cs) = fastmath::sin_cos(thd);
    let d = -sn * (m.q[0] - xd) + cs * (m.q[1] - yd);
    let [v0, v1, v2] = jet.v;
    let [w0, w1, w2] = jet.w;
    let a = v0 - w0 * d;
    let heading_error = wrap_angle(m.q[2] - thd);
    let (st, ct) = fastmath::sin_cos(heading_error);
    let (sp, cp) = fastmath::sin_cos(m.q[3]);
    if !positive(ct - 1e-9) || !positive(cp - 1e-9) || !positive(a) {
        return Err(outside(
            t,
            format!(
                "heading error {heading_error:.3} rad, steering angle {:.3} rad (both must be \
                 within pi/2), lateral deviation {d:.3e} m",
                m.q[3]
            ),
        ));
    }
    let tan = st / ct;
    let sec = 1.0 / ct;
    let tan_phi = sp / cp;
    let (g, p) = (v1 - w1 * d, tan_phi / l);
    let sec3 = sec * sec * sec;
    let bend = 1.0 + 2.0 * tan * tan;
    let dx4_dsigma = (v2 - w2 * d) * tan + 2.0 * a * g * p * sec3 - (w1 * a + w0 * g) * bend;
    let dx4_dd = -w1 * tan - 2.0 * a * w0 * p * sec3 + w0 * w0 * bend;
    let dx4_dtan = g + 3.0 * a * a * p * tan * sec - 4.0 * w0 * a * tan;
    let alpha = dx4_dsigma + a * tan * dx4_dd + sec * sec * (a * p * sec - w0) * dx4_dtan;
    let beta = a * a * sec3 * (1.0 + tan_phi * tan_phi) / l;
    let x4 = g * tan + a * a * p * sec3 - w0 * a * bend;
    let x = Vector4::new(sigma, d, a * tan, x4);
    let t2_inv = nalgebra::Matrix2::new(ct / a, 0.0, alpha * ct / a, beta);
    Ok(ChartPoint {
        x,
        u: t2_inv * Vector2::new(m.v[0], m.v[1]),
        input: InputMatrix::General {
            t2_inv_t: t2_inv.transpose(),
        },
    })
}

/// T1^-1 of the car's path chart: the configuration [x, y, theta, phi] at chart coordinates
/// X = [sigma, d, x3, x4] with `jet` the path at sigma (the inverse of [`car_path_point`]'s X;
/// a non-positive a = v_d - w_d d gives NaN).
pub fn car_path_configuration(jet: &PathJet, x: &Vector4<f64>, l: f64) -> Vector4<f64> {
    let [xd, yd, thd] = jet.pose;
    let (sn, cs) = fastmath::sin_cos(thd);
    let d = x[1];
    let a = jet.v[0] - jet.w[0] * d;
    if !positive(a) {
        return Vector4::from_element(f64::NAN);
    }
    let tan = x[2] / a;
    let sec = (1.0 + tan * tan).sqrt();
    let g = jet.v[1] - jet.w[1] * d;
    let p = (x[3] - g * tan + jet.w[0] * a * (1.0 + 2.0 * tan * tan)) / (a * a * sec * sec * sec);
    Vector4::new(xd - sn * d, yd + cs * d, thd + tan.atan(), (l * p).atan())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path with every derivative non-zero: a spiral-like curve with varying speed and turn
    /// rate, given in closed form so that the jet is exact. theta_d = int w, (x, y) = int v
    /// (cos, sin) by fine quadrature.
    struct Curve;

    impl Curve {
        fn v(s: f64) -> [f64; 3] {
            [
                1.2 + 0.3 * (0.7 * s).sin(),
                0.21 * (0.7 * s).cos(),
                -0.147 * (0.7 * s).sin(),
            ]
        }
        fn w(s: f64) -> [f64; 3] {
            [
                0.4 + 0.25 * (0.9 * s).cos(),
                -0.225 * (0.9 * s).sin(),
                -0.2025 * (0.9 * s).cos(),
            ]
        }
        /// theta_d in closed form, (x, y) by Simpson's rule from 0.
        fn jet(s: f64) -> PathJet {
            let theta = |s: f64| 0.4 * s + 0.25 / 0.9 * (0.9 * s).sin();
            let n = 2000;
            let h = s / n as f64;
            let (mut x, mut y) = (0.0, 0.0);
            for k in 0..=n {
                let z = k as f64 * h;
                let c = if k == 0 || k == n {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                x += c * Self::v(z)[0] * theta(z).cos();
                y += c * Self::v(z)[0] * theta(z).sin();
            }
            PathJet {
                pose: [x * h / 3.0, y * h / 3.0, theta(s)],
                v: Self::v(s),
                w: Self::w(s),
            }
        }
    }

    const L: f64 = 0.5;

    /// The projection of `q` onto the curve by Newton's method on the along-path offset.
    fn project(q: &Vector4<f64>, mut s: f64) -> f64 {
        for _ in 0..50 {
            let j = Curve::jet(s);
            let (sn, cs) = j.pose[2].sin_cos();
            let (dx, dy) = (q[0] - j.pose[0], q[1] - j.pose[1]);
            let a = j.v[0] - j.w[0] * (-sn * dx + cs * dy);
            s += (cs * dx + sn * dy) / a;
        }
        s
    }

    fn point(q: &Vector4<f64>, v: &Vector2<f64>, s0: f64) -> ChartPoint<4> {
        let s = project(q, s0);
        car_path_point(&Curve::jet(s), s, L, 0.0, &Measurement { q: *q, v: *v }).unwrap()
    }

    fn car_rate(q: &Vector4<f64>, v: &Vector2<f64>) -> Vector4<f64> {
        Vector4::new(
            v[0] * q[2].cos(),
            v[0] * q[2].sin(),
            v[0] * q[3].tan() / L,
            v[1],
        )
    }

    /// The chart's X along an exact motion of the car (central differences) is the chained
    /// kinematics (11) with n = 4 under the chart's u, and T2 u gives back v.
    #[test]
    fn chained_kinematics_match_finite_differences() {
        // (sigma, d, theta~, phi) of the start, and v
        for (start, v) in [
            ([0.5, 0.2, 0.3, 0.2], [1.1, 0.4]),
            ([2.0, -0.3, 1.2, -0.3], [0.9, -0.7]),
            ([4.0, 0.4, -0.5, 0.5], [1.6, 0.2]),
        ] {
            let [s, d, e, phi] = start;
            let j = Curve::jet(s);
            let (sn, cs) = j.pose[2].sin_cos();
            let mut q = Vector4::new(j.pose[0] - sn * d, j.pose[1] + cs * d, j.pose[2] + e, phi);
            let v = Vector2::from(v);
            let h = 1e-5;
            let mut s0 = s;
            for _ in 0..12 {
                let here = point(&q, &v, s0);
                s0 = here.x[0];
                let fd = (point(&(q + car_rate(&q, &v) * h), &v, s0).x
                    - point(&(q - car_rate(&q, &v) * h), &v, s0).x)
                    / (2.0 * h);
                let (x, u) = (here.x, here.u);
                let rate = Vector4::new(u[0], x[2] * u[0], x[3] * u[0], u[1]);
                assert!(
                    (fd - rate).norm() < 1e-6 * (1.0 + rate.norm()),
                    "{fd} vs {rate} at {q}"
                );
                let back = here.input.t2() * here.u;
                assert!(
                    (back - v).norm() < 1e-12 * (1.0 + v.norm()),
                    "{back} vs {v}"
                );
                q += car_rate(&q, &v) * 0.05;
            }
        }
    }

    /// T1^-1 inverts T1, and on the path with the reference's own steering angle X = [s, 0, 0,
    /// 0] (the reference is X_d = [t, 0, 0, 0]).
    #[test]
    fn round_trip_and_the_reference_at_the_origin_of_the_chart() {
        for (s, d, e, phi) in [
            (0.5, 0.1, 0.2, 0.1),
            (3.0, -0.2, -0.9, -0.6),
            (7.0, 0.0, 1.3, 0.4),
        ] {
            let j = Curve::jet(s);
            let (sn, cs) = j.pose[2].sin_cos();
            let q = Vector4::new(j.pose[0] - sn * d, j.pose[1] + cs * d, j.pose[2] + e, phi);
            let p = car_path_point(
                &j,
                s,
                L,
                0.0,
                &Measurement {
                    q,
                    v: Vector2::zeros(),
                },
            )
            .unwrap();
            assert!((p.x[0] - s).abs() < 1e-15 && (p.x[1] - d).abs() < 1e-12);
            let back = car_path_configuration(&j, &p.x, L);
            assert!((back - q).norm() < 1e-12, "{back} vs {q}");
            // the reference: d = 0, theta~ = 0, tan(phi_d) = l w_d / v_d
            let on = Vector4::new(
                j.pose[0],
                j.pose[1],
                j.pose[2],
                (L * j.w[0] / j.v[0]).atan(),
            );
            let x = car_path_point(
                &j,
                s,
                L,
                0.0,
                &Measurement {
                    q: on,
                    v: Vector2::zeros(),
                },
            )
            .unwrap()
            .x;
            assert!((x - Vector4::new(s, 0.0, 0.0, 0.0)).norm() < 1e-13, "{x}");
        }
    }

    /// Out of the chart: the error names planner.chart and says which angle.
    #[test]
    fn outside_the_chart_is_refused_naming_planner_chart() {
        let j = Curve::jet(1.0);
        for q in [
            Vector4::new(j.pose[0], j.pose[1], j.pose[2] + 1.6, 0.0),
            Vector4::new(j.pose[0], j.pose[1], j.pose[2], 1.58),
        ] {
            let e = car_path_point(
                &j,
                1.0,
                L,
                2.5,
                &Measurement {
                    q,
                    v: Vector2::zeros(),
                },
            )
            .unwrap_err()
            .to_string();
            assert!(e.contains("planner.chart") && e.contains("t = 2.5"), "{e}");
        }
    }
}
