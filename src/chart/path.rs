//! The path chart: Samson's chained form about the reference's own path.
//!
//! The reference q_d(sigma) traces a path parameterised by its own time sigma, with speed
//! v_d(sigma) > 0 and turn rate w_d(sigma) (curvature kappa = w_d / v_d). For a robot at
//! q = [x, y, theta] let sigma be its projection onto the path (the nearest point, tracked from
//! the previous one), d its signed lateral deviation (positive to the path's left) and
//! theta~ = theta - theta_d(sigma) its heading error. With a = v_d - w_d d = (1 - kappa d)
//! ds/dsigma:
//!
//!   x1 = sigma, x2 = d, x3 = a tan(theta~);
//!   u1 = sigma' = v1 cos(theta~) / a, u2 = x3'.
//!
//! This is (11) with n = 3 (x1' = u1, x2' = x3 u1, x3' = u2), Samson's chained form written in
//! the path's own parameter instead of its arc length s (ds = v_d dsigma): the reference is
//! X_d = [t, 0, 0] with u_d = [1, 0] for every path, straight or curved, so Assumption 3 holds
//! for any forward motion and P2 of (18) is the constant one. Nothing depends on a frame.
//!
//! With b = v_d' - w_d' d - w_d x3 (primes: d/dsigma, the reference's v_d'),
//! u2 = a / cos^2 (w - w_d u1) + b tan(theta~) u1, so
//! T2^-1 = [[c / a, 0], [(b tan - a w_d / c^2) c / a, a / c^2]] with c = cos(theta~).
//!
//! The chart holds while |theta~| < pi/2 and a > 0 (the robot on the inner side within the
//! radius of curvature 1 / |kappa|); leaving it is an error naming `planner.chart`. Beyond its
//! ends a path with a finite horizon continues as a straight line.

use std::sync::atomic::{AtomicU64, Ordering};

use nalgebra::{Matrix2, Vector2, Vector3};

use super::{ChartPoint, InputMatrix};
use crate::error::{Error, Result, Short};
use crate::fastmath;
use crate::metrics::wrap_angle;
use crate::plant::Measurement;
use crate::reference::{ChainedRef, RefSample, Reference};

/// Newton iterations allowed per projection.
const MAX_ITERATIONS: usize = 30;
/// How far from the current time the first projection looks \[s\].
const SEARCH_WINDOW: f64 = 60.0;
/// Points of the first projection's coarse search.
const SEARCH_POINTS: usize = 2400;

/// No projection yet (a NaN's bits).
const NONE: u64 = 0x7ff8_0000_0000_0001;

/// The local minima of the distance a first projection has found: of those nearly as near as
/// the nearest (within 5 % or 1 mm: a closed path, or a spline through one, passes close to the
/// same point again and again), the one nearest in time to `t`. Allocation-free.
struct Candidates {
    t: f64,
    nearest: f64,
    kept: [(f64, f64); 16],
    count: usize,
}

impl Candidates {
    fn new(t: f64) -> Self {
        Self {
            t,
            nearest: f64::INFINITY,
            kept: [(f64::INFINITY, t); 16],
            count: 0,
        }
    }

    fn near(&self, d: f64) -> bool {
        d <= self.nearest + (0.05 * self.nearest).max(1e-3)
    }

    fn push(&mut self, d: f64, sigma: f64) {
        if d < self.nearest {
            self.nearest = d;
        }
        // drop those no longer near; keep the ones nearest in time when full
        let mut n = 0;
        for i in 0..self.count {
            if self.near(self.kept[i].0) {
                self.kept[n] = self.kept[i];
                n += 1;
            }
        }
        self.count = n;
        if !self.near(d) {
            return;
        }
        if self.count < self.kept.len() {
            self.kept[self.count] = (d, sigma);
            self.count += 1;
        } else if let Some(worst) = (0..self.count)
            .max_by(|&a, &b| {
                (self.kept[a].1 - self.t)
                    .abs()
                    .total_cmp(&(self.kept[b].1 - self.t).abs())
            })
            .filter(|&w| (sigma - self.t).abs() < (self.kept[w].1 - self.t).abs())
        {
            self.kept[worst] = (d, sigma);
        }
    }

    fn choice(&self) -> f64 {
        (0..self.count)
            .filter(|&i| self.near(self.kept[i].0))
            .min_by(|&a, &b| {
                (self.kept[a].1 - self.t)
                    .abs()
                    .total_cmp(&(self.kept[b].1 - self.t).abs())
            })
            .map_or(self.t, |i| self.kept[i].1)
    }
}

/// The projection state of the path chart: the last projection, from which the next one starts
/// (a cache behind `&self`, as evaluations take the reference by shared reference; atomic so
/// that a chart can be shared between threads, each access relaxed).
#[derive(Debug)]
pub struct PathChart {
    sigma: AtomicU64,
}

impl Default for PathChart {
    fn default() -> Self {
        Self {
            sigma: AtomicU64::new(NONE),
        }
    }
}

impl Clone for PathChart {
    fn clone(&self) -> Self {
        Self {
            sigma: AtomicU64::new(self.sigma.load(Ordering::Relaxed)),
        }
    }
}

impl PartialEq for PathChart {
    fn eq(&self, other: &Self) -> bool {
        self.last_projection() == other.last_projection()
    }
}

impl PathChart {
    /// A chart with no projection yet (the first one searches the path).
    pub fn new() -> Self {
        Self::default()
    }

    /// The last projection sigma, if any.
    pub fn last_projection(&self) -> Option<f64> {
        let bits = self.sigma.load(Ordering::Relaxed);
        (bits != NONE).then(|| f64::from_bits(bits))
    }

    /// Start the next projection from `sigma` (None: search the path), e.g. to restore a chart.
    pub fn set_projection(&self, sigma: Option<f64>) {
        let bits = sigma.filter(|s| s.is_finite()).map_or(NONE, f64::to_bits);
        self.sigma.store(bits, Ordering::Relaxed);
    }

    /// Forget the last projection.
    pub fn reset(&self) {
        self.set_projection(None);
    }

    /// The reference at path parameter `sigma`, continued as a straight line beyond [0, horizon].
    #[inline]
    pub fn sample_extended<R: Reference + ?Sized>(r: &R, sigma: f64) -> RefSample {
        let end = r.horizon();
        let edge = if sigma < 0.0 {
            0.0
        } else if sigma > end {
            end
        } else {
            return r.sample(sigma);
        };
        let s = r.sample(edge);
        let (sn, cs) = fastmath::sin_cos(s.q[2]);
        let run = (sigma - edge) * s.v[0];
        RefSample {
            q: Vector3::new(s.q[0] + run * cs, s.q[1] + run * sn, s.q[2]),
            v: Vector2::new(s.v[0], 0.0),
            v_dot: Vector2::zeros(),
        }
    }

    /// The nearest point of the path to `p` within SEARCH_WINDOW of `t`: every local minimum
    /// of the distance on a grid, refined by Newton's method; of equally near ones (a closed
    /// path passes the same point again and again) the one nearest in time to `t`.
    fn search<R: Reference + ?Sized>(r: &R, t: f64, p: [f64; 2]) -> f64 {
        let lo = (t - SEARCH_WINDOW).max(0.0);
        let hi = (t + SEARCH_WINDOW).min(r.horizon().max(lo));
        let at = |k: usize| lo + (hi - lo) * k as f64 / SEARCH_POINTS as f64;
        let distance = |sigma: f64| {
            let q = Self::sample_extended(r, sigma).q;
            (q[0] - p[0]).hypot(q[1] - p[1])
        };
        // one pass over the grid with a window of three distances (no allocation)
        let mut candidates = Candidates::new(t);
        let (mut left, mut here) = (f64::INFINITY, distance(at(0)));
        for k in 0..=SEARCH_POINTS {
            let right = if k == SEARCH_POINTS {
                f64::INFINITY
            } else {
                distance(at(k + 1))
            };
            if here <= left && here <= right {
                let sigma = Self::refine(r, at(k), p).unwrap_or(at(k));
                let d = distance(sigma);
                candidates.push(d, sigma);
            }
            (left, here) = (here, right);
        }
        candidates.choice()
    }

    /// Newton's method for the projection from `sigma`; None if it does not converge.
    fn refine<R: Reference + ?Sized>(r: &R, mut sigma: f64, p: [f64; 2]) -> Option<f64> {
        for _ in 0..MAX_ITERATIONS {
            let s = Self::sample_extended(r, sigma);
            let (sn, cs) = fastmath::sin_cos(s.q[2]);
            let (dx, dy) = (p[0] - s.q[0], p[1] - s.q[1]);
            let a = s.v[0] - s.v[1] * (-sn * dx + cs * dy);
            if !positive(a) {
                return None;
            }
            let along = cs * dx + sn * dy;
            let step = along / a;
            sigma += step;
            // converged when the step is at the rounding of sigma, or the along-path offset at
            // the rounding of the coordinates (far from the origin they are large)
            let scale = p[0].abs() + p[1].abs() + s.q[0].abs() + s.q[1].abs() + 1.0;
            if step.abs() <= 1e-13 * sigma.abs().max(1.0) || along.abs() <= 1e-14 * scale {
                return sigma.is_finite().then_some(sigma);
            }
        }
        None
    }

    /// The projection sigma of the point `p` onto reference `r`'s path, from the last one (the
    /// first searches the path near `t`); remembered for the next.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `planner.chart` when the projection does not converge.
    pub fn project<R: Reference + ?Sized>(&self, r: &R, t: f64, p: [f64; 2]) -> Result<f64> {
        let start = match self.last_projection() {
            Some(s) => s,
            None => Self::search(r, t, p),
        };
        let sigma = Self::refine(r, start, p).ok_or_else(|| {
            outside(
                t,
                "the projection onto the path did not converge (the robot is beyond the path's \
                 radius of curvature, or moved too far since the last evaluation)"
                    .into(),
            )
        })?;
        self.set_projection(Some(sigma));
        Ok(sigma)
    }

    /// The chart point of measurement `m` about reference `r`'s path (`t`: the current time,
    /// used only by the first projection's search).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `planner.chart` when the robot is outside the chart
    /// (|theta~| >= pi/2, or beyond the radius of curvature) or the projection fails.
    pub fn point<R: Reference + ?Sized>(
        &self,
        r: &R,
        t: f64,
        m: &Measurement,
    ) -> Result<ChartPoint> {
        let p = [m.q[0], m.q[1]];
        let sigma = self.project(r, t, p)?;
        let s = Self::sample_extended(r, sigma);
        let (sn, cs) = fastmath::sin_cos(s.q[2]);
        let d = -sn * (p[0] - s.q[0]) + cs * (p[1] - s.q[1]);
        let (vd, wd) = (s.v[0], s.v[1]);
        let a = vd - wd * d;
        let heading_error = wrap_angle(m.q[2] - s.q[2]);
        let (st, ct) = fastmath::sin_cos(heading_error);
        if !positive(ct - 1e-9) || !positive(a) {
            return Err(outside(
                t,
                format!(
                    "heading error {heading_error:.3} rad (|theta~| must be < pi/2), lateral \
                 deviation {d:.3e} m"
                ),
            ));
        }
        let tan = st / ct;
        let x3 = a * tan;
        let b = s.v_dot[0] - s.v_dot[1] * d - wd * x3;
        let coupling = (b * tan - a * wd / (ct * ct)) * ct / a;
        let t2_inv = Matrix2::new(ct / a, 0.0, coupling, a / (ct * ct));
        let u = t2_inv * m.v;
        Ok(ChartPoint {
            x: Vector3::new(sigma, d, x3),
            u,
            input: InputMatrix::General {
                t2_inv_t: t2_inv.transpose(),
            },
        })
    }
}

/// Every reference in its own path chart: X_d = [t, 0, 0], X_d' = [1, 0, 0], u_d = [1, 0],
/// u_d' = 0.
#[inline]
pub fn path_reference(t: f64) -> ChainedRef {
    ChainedRef {
        x: Vector3::new(t, 0.0, 0.0),
        x_dot: Vector3::new(1.0, 0.0, 0.0),
        u: Vector2::new(1.0, 0.0),
        u_dot: Vector2::zeros(),
    }
}

/// x > 0 (false for NaN).
pub(crate) fn positive(x: f64) -> bool {
    x > 0.0
}

/// T1^-1 of the path chart: the configuration [x, y, theta] at chart coordinates
/// X = [sigma, d, x3] about reference `r`'s path (the inverse of [`PathChart::point`]'s X).
pub fn configuration<R: Reference + ?Sized>(r: &R, x: &Vector3<f64>) -> Vector3<f64> {
    let s = PathChart::sample_extended(r, x[0]);
    let (sn, cs) = fastmath::sin_cos(s.q[2]);
    let a = s.v[0] - s.v[1] * x[1];
    Vector3::new(
        s.q[0] - sn * x[1],
        s.q[1] + cs * x[1],
        s.q[2] + (x[2] / a).atan(),
    )
}

pub(crate) fn outside(t: f64, why: String) -> Error {
    Error::Invalid {
        field: "planner.chart".into(),
        reason: format!("the robot left the path chart at t = {}: {why}", Short(t)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chained::unicycle::chained_rate;
    use crate::reference::{Circle, Sines, SpeedProfile};

    /// Move a unicycle exactly (RK4, fine steps) and compare the chart's X' by central
    /// differences with the chained kinematics (11) under the chart's u.
    fn kinematics_match<R: Reference>(r: &R, q0: [f64; 3], v: [f64; 2]) {
        let chart = PathChart::new();
        let f = |q: &Vector3<f64>| Vector3::new(v[0] * q[2].cos(), v[0] * q[2].sin(), v[1]);
        let step = |q: Vector3<f64>, h: f64| {
            let k1 = f(&q);
            let k2 = f(&(q + k1 * (h / 2.0)));
            let k3 = f(&(q + k2 * (h / 2.0)));
            let k4 = f(&(q + k3 * h));
            q + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
        };
        let mut q = Vector3::from(q0);
        let h = 1e-4;
        let point = |q: Vector3<f64>| {
            chart
                .point(
                    r,
                    0.0,
                    &Measurement {
                        q,
                        v: Vector2::from(v),
                    },
                )
                .unwrap()
        };
        for _ in 0..200 {
            let before = point(step(q, -h));
            let after = point(step(q, h));
            let here = point(q);
            let fd = (after.x - before.x) / (2.0 * h);
            let rate = chained_rate(&here.x, &here.u);
            assert!(
                (fd - rate).norm() < 1e-6 * (1.0 + rate.norm()),
                "{fd} vs {rate}"
            );
            // T2 maps u back to v
            let back = here.input.t2() * here.u;
            assert!((back - Vector2::from(v)).norm() < 1e-12);
            q = step(q, 10.0 * h);
        }
    }

    /// X -> q -> X, and M2 = T2^T M1 T2 symmetric positive definite with M2' - 2 C2
    /// skew-symmetric (Property 2, C2 = T2^T M1 T2' with T2' by central differences along a
    /// motion).
    #[test]
    fn round_trip_m2_and_property_2() {
        let circle = Circle::paper();
        let m1 = nalgebra::Matrix2::new(0.5, 0.0, 0.0, 0.7);
        let chart = PathChart::new();
        let v = Vector2::new(1.6, 0.8);
        let mut q = Vector3::new(2.2, 0.3, 1.3);
        let point = |q: Vector3<f64>| chart.point(&circle, 0.0, &Measurement { q, v }).unwrap();
        let h = 1e-5;
        for _ in 0..50 {
            let here = point(q);
            let back = configuration(&circle, &here.x);
            assert!((back - q).norm() < 1e-12, "{back} vs {q}");
            let t2 = here.input.t2();
            let m2 = t2.transpose() * m1 * t2;
            assert!((m2 - m2.transpose()).norm() < 1e-12);
            assert!(m2.determinant() > 0.0 && m2[(0, 0)] > 0.0);
            let f = |q: &Vector3<f64>| Vector3::new(v[0] * q[2].cos(), v[0] * q[2].sin(), v[1]);
            let (qa, qb) = (q + f(&q) * h, q - f(&q) * h);
            let t2_dot = (point(qa).input.t2() - point(qb).input.t2()) / (2.0 * h);
            let m2a = point(qa).input.t2().transpose() * m1 * point(qa).input.t2();
            let m2b = point(qb).input.t2().transpose() * m1 * point(qb).input.t2();
            let m2_dot = (m2a - m2b) / (2.0 * h);
            let c2 = t2.transpose() * m1 * t2_dot;
            let skew = m2_dot - c2 * 2.0;
            assert!(
                (skew + skew.transpose()).norm() < 1e-6 * (1.0 + m2_dot.norm()),
                "{skew}"
            );
            q += f(&q) * 0.01;
        }
    }

    #[test]
    fn chained_kinematics_match_finite_differences() {
        let circle = Circle::paper();
        kinematics_match(&circle, [2.3, 0.1, 1.4], [1.7, 0.6]);
        kinematics_match(&circle, [1.8, -0.2, 1.9], [2.2, 1.3]);
        // a speed profile with varying speed and turn rate (v_d', w_d' non-zero)
        let profile = SpeedProfile::with_requirement(
            0.0,
            0.0,
            0.3,
            Sines::new(1.5, &[0.4], &[0.7], &[0.2]).unwrap(),
            Sines::new(0.2, &[0.5], &[0.5], &[0.0]).unwrap(),
            40.0,
            crate::reference::Requirement::ForwardSpeed,
        )
        .unwrap();
        kinematics_match(&profile, [0.2, 0.3, 0.5], [1.2, 0.1]);
    }
}
