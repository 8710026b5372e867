//! References for the car-like robot ([`Car`]) from a flat output: the rear-axle path
//! (x_d(t), y_d(t)), driven forward along +x (x_d' > 0).
//!
//! The car's world chart is X = [`Car::t1`](ChainedSystem::t1)(q) = [x, y, tan(theta),
//! tan(phi) / (l cos^3(theta))], u = T2^-1(q) v, with input map T2^-T
//! ([`InputMatrix::General`]). With the flat output the whole reference follows from x_d, y_d
//! and their derivatives (primes are d/dt):
//!
//! ```text
//! theta_d = atan2(y', x'),  v_d = sqrt(x'^2 + y'^2),
//! kappa = N / v_d^3 with N = x' y'' - y' x'',  phi_d = atan(l kappa),  w_d = phi_d',
//! ```
//!
//! and the chained form directly, x being the flat output's independent variable (x3 = dy/dx,
//! x4 = d^2y/dx^2):
//!
//! ```text
//! x1d = x,  x2d = y,  x3d = y' / x',  x4d = x3d' / x' = N / x'^3,
//! u1d = x',  u2d = x4d' = N' / x'^3 - 3 N x'' / x'^4,
//! u1d' = x'',
//! u2d' = x4d'' = N'' / x'^3 - 6 N' x'' / x'^4 - 3 N x''' / x'^4 + 12 N x''^2 / x'^5,
//! N' = x' y''' - y' x''',  N'' = x'' y''' + x' y'''' - y'' x''' - y' x''''.
//! ```
//!
//! (x4d = tan(phi_d) / (l cos^3(theta_d)) = kappa / cos^3(theta_d) with cos(theta_d) = x' / v_d,
//! which is N / x'^3.) Hence the flat output needs derivatives up to order 4 ([`FlatOutput`]).
//! Assumption 3 needs u1d = x_d' away from 0: [`CarReference::new`] checks it, and that the
//! reference stays inside the chart |theta_d|, |phi_d| < pi/2 - [`CHART_MARGIN`], over its whole
//! horizon.
//!
//! In the car's path chart ([`CarChart::Path`], [`crate::chart::car_path_point`]) the
//! reference is X_d = [t, 0, 0, 0], u_d = [1, 0] for every path: only forward motion, v_d > 0,
//! and |phi_d| < pi/2 - [`CHART_MARGIN`] are needed, so the path may turn any way (a circle,
//! [`Circle`], is a flat output too).

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Vector2, Vector4};

use super::{ChainedRef, ChainedReference, Circle, RefSample, Reference};
use crate::chained::car::Car;
use crate::chained::unicycle::HeadingTrig;
use crate::chained::ChainedSystem;
use crate::chart::{car_path_point, ChartPoint, InputMatrix, PathChart, PathJet};
use crate::error::{Error, Result, Short};
use crate::plant::Measurement;
use crate::validate;

/// How far from the chart's edge (|theta| or |phi| = pi/2) a reference must stay \[rad\]: near
/// the edge x3 = tan(theta) and x4 ~ 1 / cos^3(theta) blow up.
pub const CHART_MARGIN: f64 = 0.1;

/// The grid step on which [`CarReference::new`] checks the reference \[s\].
pub const CHECK_STEP: f64 = 1e-3;

/// Most grid points [`CarReference::new`] checks (a horizon of 10^4 s).
const MAX_CHECKS: f64 = 1e7;

/// A flat output of the car: the rear-axle path (x_d(t), y_d(t)) with its time derivatives.
pub trait FlatOutput {
    /// ([x, x', x'', x''', x''''], [y, y', y'', y''', y'''']) at time `t`.
    fn at(&self, t: f64) -> ([f64; 5], [f64; 5]);

    /// A time after which the output holds no new shape (a lane change ends straight, a
    /// periodic road repeats its first period): [`CarReference::new`] checks the chart up to
    /// there, and the reference may then run for ever. `None` (the default): check the whole
    /// horizon, which must be finite.
    fn settles_after(&self) -> Option<f64> {
        None
    }

    /// An interval where the output changes fast (a manoeuvre), checked on a finer grid than
    /// [`CHECK_STEP`]; `None` (the default): none.
    fn fast_window(&self) -> Option<(f64, f64)> {
        None
    }

    /// The heading theta_d(t) as a continuous angle, for an output that turns past pi (a
    /// circle's w t): the reference's q_d then winds as the robot's heading does. `None` (the
    /// default): atan2(y', x') in (-pi, pi].
    fn heading(&self, _t: f64) -> Option<f64> {
        None
    }
}

/// Points of the finer check across [`FlatOutput::fast_window`].
const FAST_CHECKS: u32 = 2000;

/// The smooth step s(tau) = 126 tau^5 - 420 tau^6 + 540 tau^7 - 315 tau^8 + 70 tau^9 on
/// [0, 1] (0 before, 1 after) and its derivatives 0..4 in tau: s' = 630 tau^4 (1 - tau)^4, so
/// the derivatives 1 to 4 vanish at both ends and s'''' is continuous everywhere.
fn smooth_step(tau: f64) -> [f64; 5] {
    if tau <= 0.0 {
        return [0.0; 5];
    }
    if tau >= 1.0 {
        return [1.0, 0.0, 0.0, 0.0, 0.0];
    }
    let (p, q) = (tau, 1.0 - tau);
    let (pq, r) = (p * q, q - p);
    // s(tau) = 1 - s(1 - tau): evaluate the polynomial on the nearer end, so s meets 0 and 1
    // without rounding
    let poly = |z: f64| z.powi(5) * (126.0 + z * (-420.0 + z * (540.0 + z * (-315.0 + 70.0 * z))));
    let s = if p <= 0.5 { poly(p) } else { 1.0 - poly(q) };
    [
        s,
        630.0 * pq.powi(4),
        2520.0 * pq.powi(3) * r,
        2520.0 * pq * pq * (3.0 * r * r - 2.0 * pq),
        15120.0 * pq * r * (r * r - 3.0 * pq),
    ]
}

/// A lane change: x_d = speed t, y_d = width s((t - start) / duration) with the smooth step s
/// of order 9 (derivatives 1 to 4 zero at both ends, so y_d'''' is continuous).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneChange {
    /// Forward speed x_d' [m/s] (> 0).
    pub speed: f64,
    /// Lateral offset at the end \[m\] (> 0: to the left).
    pub width: f64,
    /// When the manoeuvre starts \[s\].
    pub start: f64,
    /// How long it takes \[s\] (> 0).
    pub duration: f64,
}

impl LaneChange {
    /// Validated constructor: speed and duration finite and > 0, width and start finite (the
    /// error names the field).
    pub fn new(speed: f64, width: f64, start: f64, duration: f64) -> Result<Self> {
        Ok(Self {
            speed: validate::positive("reference.speed", speed)?,
            width: validate::finite("reference.width", width)?,
            start: validate::finite("reference.start", start)?,
            duration: validate::positive("reference.duration", duration)?,
        })
    }
}

impl Default for LaneChange {
    /// 1 m to the left at 1 m/s, from t = 2 s to t = 6 s.
    fn default() -> Self {
        Self {
            speed: 1.0,
            width: 1.0,
            start: 2.0,
            duration: 4.0,
        }
    }
}

impl FlatOutput for LaneChange {
    /// Straight at the new lateral offset after `start + duration`.
    fn settles_after(&self) -> Option<f64> {
        Some((self.start + self.duration).max(0.0))
    }

    fn fast_window(&self) -> Option<(f64, f64)> {
        Some((self.start, self.start + self.duration))
    }

    #[inline]
    fn at(&self, t: f64) -> ([f64; 5], [f64; 5]) {
        let s = smooth_step((t - self.start) / self.duration);
        let mut y = [0.0; 5];
        let mut scale = self.width;
        for (yk, sk) in y.iter_mut().zip(s) {
            *yk = scale * sk;
            scale /= self.duration;
        }
        ([self.speed * t, self.speed, 0.0, 0.0, 0.0], y)
    }
}

/// A sinusoidal road: x_d = speed t, y_d = amplitude sin(2 pi x_d / wavelength).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineRoad {
    /// Forward speed x_d' [m/s] (> 0).
    pub speed: f64,
    /// Lateral amplitude \[m\].
    pub amplitude: f64,
    /// Wavelength along x \[m\] (> 0).
    pub wavelength: f64,
}

impl SineRoad {
    /// Validated constructor: speed and wavelength finite and > 0, amplitude finite (the error
    /// names the field).
    pub fn new(speed: f64, amplitude: f64, wavelength: f64) -> Result<Self> {
        Ok(Self {
            speed: validate::positive("reference.speed", speed)?,
            amplitude: validate::finite("reference.amplitude", amplitude)?,
            wavelength: validate::positive("reference.wavelength", wavelength)?,
        })
    }
}

impl Default for SineRoad {
    /// 0.5 m either side, 8 m wavelength, at 1 m/s.
    fn default() -> Self {
        Self {
            speed: 1.0,
            amplitude: 0.5,
            wavelength: 8.0,
        }
    }
}

impl FlatOutput for SineRoad {
    /// Periodic in time with period wavelength / speed (the derivatives the checks read
    /// repeat; x grows, which the world chart allows).
    fn settles_after(&self) -> Option<f64> {
        Some(self.wavelength / self.speed)
    }

    #[inline]
    fn at(&self, t: f64) -> ([f64; 5], [f64; 5]) {
        let x = self.speed * t;
        let k = 2.0 * PI / self.wavelength;
        let w = k * self.speed;
        let (s, c) = (k * x).sin_cos();
        let a = self.amplitude;
        (
            [x, self.speed, 0.0, 0.0, 0.0],
            [
                a * s,
                a * w * c,
                -a * w * w * s,
                -a * w * w * w * c,
                a * w * w * w * w * s,
            ],
        )
    }
}

/// The unicycle's circle as the car's rear-axle path: x_d = r sin(w t), y_d = -r cos(w t).
/// It turns past 90 degrees, so the car follows it in its path chart ([`CarChart::Path`]).
impl FlatOutput for Circle {
    /// Periodic with period 2 pi / |w|.
    fn settles_after(&self) -> Option<f64> {
        Some(2.0 * PI / self.rate().abs())
    }

    /// w t (and pi more clockwise), winding with the circle.
    fn heading(&self, t: f64) -> Option<f64> {
        let w = self.rate();
        Some(w * t + if w < 0.0 { PI } else { 0.0 })
    }

    #[inline]
    fn at(&self, t: f64) -> ([f64; 5], [f64; 5]) {
        let (r, w) = (self.radius(), self.rate());
        let (s, c) = (w * t).sin_cos();
        let (rw, rw2, rw3, rw4) = (r * w, r * w * w, r * w * w * w, r * w * w * w * w);
        (
            [r * s, rw * c, -rw2 * s, -rw3 * c, rw4 * s],
            [-r * c, rw * s, rw2 * c, -rw3 * s, -rw4 * c],
        )
    }
}

/// N = x' y'' - y' x'' and its first two derivatives.
#[inline(always)]
fn cross(x: &[f64; 5], y: &[f64; 5]) -> [f64; 3] {
    [
        x[1] * y[2] - y[1] * x[2],
        x[1] * y[3] - y[1] * x[3],
        x[2] * y[3] + x[1] * y[4] - y[2] * x[3] - y[1] * x[4],
    ]
}

/// The chained form of the module documentation from the flat output's derivatives.
#[inline]
fn chained_of(x: &[f64; 5], y: &[f64; 5]) -> ChainedRef<4> {
    let [n0, n1, n2] = cross(x, y);
    let xp = x[1];
    let inv = 1.0 / xp;
    let inv3 = inv * inv * inv;
    let inv4 = inv3 * inv;
    let x3 = y[1] * inv;
    let x4 = n0 * inv3;
    let u2 = n1 * inv3 - 3.0 * n0 * x[2] * inv4;
    let u2_dot = n2 * inv3 - 6.0 * n1 * x[2] * inv4 - 3.0 * n0 * x[3] * inv4
        + 12.0 * n0 * x[2] * x[2] * inv4 * inv;
    ChainedRef {
        x: Vector4::new(x[0], y[0], x3, x4),
        // [u1, x3 u1, x4 u1, u2] = [x', y', N / x'^2, x4']
        x_dot: Vector4::new(xp, y[1], n0 * inv * inv, u2),
        u: Vector2::new(xp, u2),
        u_dot: Vector2::new(x[2], u2_dot),
    }
}

/// q_d, v_d, v_d' of the module documentation from the flat output's derivatives.
#[inline]
fn sample_of(l: f64, x: &[f64; 5], y: &[f64; 5]) -> RefSample<4> {
    let [n0, n1, n2] = cross(x, y);
    let v = x[1].hypot(y[1]);
    let inv = 1.0 / v;
    let v_dot = (x[1] * x[2] + y[1] * y[2]) * inv;
    let v_ddot = (x[2] * x[2] + x[1] * x[3] + y[2] * y[2] + y[1] * y[3] - v_dot * v_dot) * inv;
    let inv3 = inv * inv * inv;
    let inv4 = inv3 * inv;
    let kappa = n0 * inv3;
    let kappa_dot = n1 * inv3 - 3.0 * n0 * v_dot * inv4;
    let kappa_ddot = n2 * inv3 - 6.0 * n1 * v_dot * inv4 - 3.0 * n0 * v_ddot * inv4
        + 12.0 * n0 * v_dot * v_dot * inv4 * inv;
    let g = l * kappa;
    let den = 1.0 + g * g;
    let w = l * kappa_dot / den;
    let w_dot =
        l * kappa_ddot / den - 2.0 * l * l * l * kappa * kappa_dot * kappa_dot / (den * den);
    RefSample {
        q: Vector4::new(x[0], y[0], y[1].atan2(x[1]), g.atan()),
        v: Vector2::new(v, w),
        v_dot: Vector2::new(v_dot, w_dot),
    }
}

/// The rear-axle path's pose, speed and yaw rate with two derivatives from the flat output:
/// v = |(x', y')|, w = N / v^2 (module documentation).
#[inline]
fn jet_of(x: &[f64; 5], y: &[f64; 5]) -> PathJet {
    let [n0, n1, n2] = cross(x, y);
    let v = x[1].hypot(y[1]);
    let inv = 1.0 / v;
    let v1 = (x[1] * x[2] + y[1] * y[2]) * inv;
    let v2 = (x[2] * x[2] + x[1] * x[3] + y[2] * y[2] + y[1] * y[3] - v1 * v1) * inv;
    let inv2 = inv * inv;
    let inv3 = inv2 * inv;
    let w0 = n0 * inv2;
    let w1 = n1 * inv2 - 2.0 * n0 * v1 * inv3;
    let w2 =
        n2 * inv2 - 4.0 * n1 * v1 * inv3 - 2.0 * n0 * v2 * inv3 + 6.0 * n0 * v1 * v1 * inv3 * inv;
    PathJet {
        pose: [x[0], y[0], y[1].atan2(x[1])],
        v: [v, v1, v2],
        w: [w0, w1, w2],
    }
}

/// The chart a car reference gives the car.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CarChart {
    /// The car's world chart (Murray and Sastry about the world's x axis): the reference must
    /// drive along +x with |theta_d| < pi/2 - [`CHART_MARGIN`].
    #[default]
    World,
    /// The path chart ([`crate::chart::car_path_point`]): any forward motion, v_d > 0.
    Path,
}

/// The rear-axle path of a flat output as a unicycle reference (pose, speed, yaw rate), for
/// the path chart's projection.
struct RearAxle<'a, F> {
    output: &'a F,
    horizon: f64,
}

impl<F: FlatOutput> Reference for RearAxle<'_, F> {
    #[inline]
    fn sample(&self, t: f64) -> RefSample {
        let (x, y) = self.output.at(t);
        let j = jet_of(&x, &y);
        RefSample {
            q: nalgebra::Vector3::from(j.pose),
            v: Vector2::new(j.v[0], j.w[0]),
            v_dot: Vector2::new(j.v[1], j.w[1]),
        }
    }

    fn horizon(&self) -> f64 {
        self.horizon
    }
}

/// A reference for the car from a flat output, checked over `[0, horizon]` at construction:
/// x_d' > 0 (u1d away from 0, Assumption 3) and |theta_d|, |phi_d| < pi/2 - [`CHART_MARGIN`]
/// on a grid of [`CHECK_STEP`]. Its chart is the car's world chart (module documentation) or,
/// from [`CarReference::with_chart`], the path chart;
/// [`ChainedReference::sample`] and [`ChainedReference::chained`] evaluate for any t, but are
/// checked only on the horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct CarReference<F: FlatOutput> {
    car: Car,
    output: F,
    horizon: f64,
    /// The path chart's projection state; None: the world chart.
    path: Option<PathChart>,
}

impl<F: FlatOutput> CarReference<F> {
    /// The reference of `output` for `car` over `[0, horizon]` (`f64::INFINITY` when the output
    /// says where it settles, [`FlatOutput::settles_after`]: it is checked up to there), with a
    /// finer check across its [`FlatOutput::fast_window`].
    ///
    /// # Errors
    ///
    /// [`Error::NonPositive`] / [`Error::NonFinite`] naming `reference.horizon`, or
    /// [`Error::Invalid`] naming it for a horizon over 10^4 s (10^7 grid points);
    /// [`Error::Invalid`] naming `reference`, with the first grid time at which the flat output
    /// or the reference is not finite, x_d' <= 0, or |theta_d| or |phi_d| >= pi/2 -
    /// [`CHART_MARGIN`].
    pub fn new(car: Car, output: F, horizon: f64) -> Result<Self> {
        Self::with_chart(car, output, horizon, CarChart::World)
    }

    /// As [`CarReference::new`], in the chart `chart`: in the path chart the reference needs
    /// v_d > 0 instead of x_d' > 0 and has no limit on theta_d.
    ///
    /// # Errors
    ///
    /// As [`CarReference::new`]; in the path chart "v_d vanishes" instead of x_d'.
    pub fn with_chart(car: Car, output: F, horizon: f64, chart: CarChart) -> Result<Self> {
        if horizon.is_nan() || horizon <= 0.0 {
            validate::positive("reference.horizon", horizon)?;
        }
        // an output that settles (a lane change ends straight, a sine road repeats) is checked
        // up to where it settles: the conditions hold at every later time too
        let checked = match output.settles_after() {
            Some(ts) => horizon.min(ts.max(CHECK_STEP)),
            None => horizon,
        };
        if checked.is_infinite() {
            return Err(Error::Invalid {
                field: "reference.horizon".into(),
                reason: "is infinite, but the flat output does not say where it settles \
                         (FlatOutput::settles_after), so it cannot be checked"
                    .into(),
            });
        }
        let steps = (checked / CHECK_STEP).ceil();
        if steps > MAX_CHECKS {
            return Err(Error::Invalid {
                field: "reference.horizon".into(),
                reason: format!(
                    "{checked} s is longer than the {} s that can be checked on a {CHECK_STEP} s \
                     grid",
                    MAX_CHECKS * CHECK_STEP
                ),
            });
        }
        let refuse = |t: f64, why: String| Error::Invalid {
            field: "reference".into(),
            reason: format!("at t = {t:.6}: {why}"),
        };
        let edge = FRAC_PI_2 - CHART_MARGIN;
        let check = |t: f64| -> Result<()> {
            let (x, y) = output.at(t);
            if x.iter().chain(y.iter()).any(|d| !d.is_finite()) {
                return Err(refuse(
                    t,
                    format!("the flat output is not finite: x = {x:?}, y = {y:?}"),
                ));
            }
            // (NaN was refused above)
            if chart == CarChart::Path {
                let v = x[1].hypot(y[1]);
                if v <= 0.0 {
                    return Err(Error::Invalid {
                        field: "reference".into(),
                        reason: format!(
                            "v_d vanishes at t = {t:.6} (the path chart needs forward motion, \
                             v_d > 0)"
                        ),
                    });
                }
            } else if x[1] <= 0.0 {
                return Err(Error::Invalid {
                    field: "reference".into(),
                    reason: format!(
                        "u1d = x_d' vanishes at t = {t:.6}: x_d' = {} is not > 0 (Assumption 3 \
                     needs u1d away from 0: forward motion along +x)",
                        x[1]
                    ),
                });
            }
            let s = sample_of(car.wheelbase, &x, &y);
            let finite_sample =
                s.q.iter()
                    .chain(s.v.iter())
                    .chain(s.v_dot.iter())
                    .all(|d| d.is_finite());
            let finite = finite_sample
                && if chart == CarChart::Path {
                    let j = jet_of(&x, &y);
                    j.v.iter().chain(j.w.iter()).all(|d| d.is_finite())
                } else {
                    let c = chained_of(&x, &y);
                    c.x.iter()
                        .chain(c.u.iter())
                        .chain(c.u_dot.iter())
                        .all(|d| d.is_finite())
                };
            if !finite {
                return Err(refuse(
                    t,
                    format!("the reference is not finite: q_d = {:?}", s.q.as_slice()),
                ));
            }
            let limited: &[(f64, &str)] = match chart {
                CarChart::World => &[(s.q[2], "theta_d"), (s.q[3], "phi_d")],
                CarChart::Path => &[(s.q[3], "phi_d")],
            };
            for &(value, name) in limited {
                if value.abs() >= edge {
                    let hint = if name == "theta_d" {
                        "; the path chart (planner.chart = \"path\") has no limit on the heading"
                    } else {
                        ""
                    };
                    return Err(refuse(
                        t,
                        format!(
                            "{name} = {value:.4} rad: |{name}| must be < pi/2 - {CHART_MARGIN} \
                         (the car's chart |theta|, |phi| < pi/2, with a margin){hint}"
                        ),
                    ));
                }
            }
            Ok(())
        };
        for i in 0..=steps as u64 {
            check((i as f64 * CHECK_STEP).min(checked))?;
        }
        // where the output changes fast, a finer grid (a manoeuvre shorter than the grid's step)
        if let Some((a, b)) = output.fast_window() {
            let (a, b) = (a.max(0.0), b.min(checked));
            if a < b {
                for i in 0..=FAST_CHECKS {
                    check(a + (b - a) * (f64::from(i) / f64::from(FAST_CHECKS)))?;
                }
            }
        }
        Ok(Self {
            car,
            output,
            horizon,
            path: (chart == CarChart::Path).then(PathChart::new),
        })
    }

    /// The chart the reference gives the car.
    pub fn chart(&self) -> CarChart {
        if self.path.is_some() {
            CarChart::Path
        } else {
            CarChart::World
        }
    }

    /// The rear-axle path at parameter `sigma`, continued as a straight line beyond [0,
    /// horizon] (as the unicycle's path chart continues it).
    fn jet(&self, sigma: f64) -> PathJet {
        if (0.0..=self.horizon).contains(&sigma) {
            let (x, y) = self.output.at(sigma);
            return jet_of(&x, &y);
        }
        let s = PathChart::sample_extended(&self.rear_axle(), sigma);
        PathJet {
            pose: [s.q[0], s.q[1], s.q[2]],
            v: [s.v[0], 0.0, 0.0],
            w: [0.0; 3],
        }
    }

    fn rear_axle(&self) -> RearAxle<'_, F> {
        RearAxle {
            output: &self.output,
            horizon: self.horizon,
        }
    }

    /// The car the reference is for.
    pub fn car(&self) -> &Car {
        &self.car
    }

    /// The flat output.
    pub fn output(&self) -> &F {
        &self.output
    }
}

/// An error of [`Car::t1`] on a measurement as a chart exit (`planner.chart`, which the
/// simulators report as a divergence), with the time and the coordinate that left it.
fn left_chart(t: f64, e: Error) -> Error {
    match e {
        Error::Invalid { field, reason } => Error::Invalid {
            field: "planner.chart".into(),
            reason: format!(
                "the robot left the car's chart at t = {}: {field}: {reason}",
                Short(t)
            ),
        },
        other => other,
    }
}

impl<F: FlatOutput> ChainedReference<4> for CarReference<F> {
    /// q_d = [x, y, theta_d, phi_d], v_d = [v_d, w_d] and v_d' (module documentation).
    #[inline]
    fn sample(&self, t: f64) -> RefSample<4> {
        let (x, y) = self.output.at(t);
        let mut s = sample_of(self.car.wheelbase, &x, &y);
        if let Some(heading) = self.output.heading(t) {
            s.q[2] = heading;
        }
        s
    }

    fn horizon(&self) -> f64 {
        self.horizon
    }

    /// X_d, X_d', u_d, u_d' in closed form from the flat output (module documentation); in the
    /// path chart X_d = [t, 0, 0, 0], u_d = [1, 0].
    #[inline]
    fn chained(&self, t: f64) -> ChainedRef<4> {
        if self.path.is_some() {
            return ChainedRef {
                x: Vector4::new(t, 0.0, 0.0, 0.0),
                x_dot: Vector4::new(1.0, 0.0, 0.0, 0.0),
                u: Vector2::new(1.0, 0.0),
                u_dot: Vector2::zeros(),
            };
        }
        let (x, y) = self.output.at(t);
        chained_of(&x, &y)
    }

    /// X = T1(q), u = T2^-1(q) v and the input map T2^-T of the measurement, in the world or
    /// the path chart.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `robot.theta` or `robot.phi` with the time when the measured
    /// configuration is outside the world chart, `planner.chart` outside the path chart;
    /// [`Error::NonFinite`] for a NaN or infinite one.
    #[inline]
    fn chart_point(&self, t: f64, m: &Measurement<4>, _trig: HeadingTrig) -> Result<ChartPoint<4>> {
        if let Some(path) = &self.path {
            crate::validate::all_finite("robot.q", m.q.as_slice())?;
            let sigma = path.project(&self.rear_axle(), t, [m.q[0], m.q[1]])?;
            return car_path_point(&self.jet(sigma), sigma, self.car.wheelbase, t, m);
        }
        let x = self.car.t1(&m.q).map_err(|e| left_chart(t, e))?;
        let t2_inv = self.car.t2_inverse(&m.q);
        Ok(ChartPoint {
            x,
            u: t2_inv * m.v,
            input: InputMatrix::General {
                t2_inv_t: t2_inv.transpose(),
            },
        })
    }

    /// The path chart's last projection; None in the world chart (it remembers nothing).
    fn projection(&self) -> Option<f64> {
        self.path.as_ref().and_then(PathChart::last_projection)
    }

    /// Start the path chart's next projection from `sigma` (nothing in the world chart).
    fn set_projection(&self, sigma: Option<f64>) {
        if let Some(path) = &self.path {
            path.set_projection(sigma);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chained::unicycle::chained_rate;

    fn car() -> Car {
        Car::new(0.8, 0.15).unwrap()
    }

    fn lane() -> CarReference<LaneChange> {
        CarReference::new(car(), LaneChange::default(), 8.0).unwrap()
    }

    fn road() -> CarReference<SineRoad> {
        CarReference::new(car(), SineRoad::new(1.5, 0.6, 8.0).unwrap(), 10.0).unwrap()
    }

    /// Times inside the lane change (where its curvature is not zero) and on the road.
    const LANE_TIMES: [f64; 5] = [2.3, 3.1, 4.0, 4.7, 5.6];
    const ROAD_TIMES: [f64; 5] = [0.0, 1.3, 2.9, 5.05, 7.7];

    /// The reference at a time: its sample and chained form.
    type Eval = Box<dyn Fn(f64) -> (RefSample<4>, ChainedRef<4>)>;

    /// (which reference, a time, the reference) for every test time.
    fn all_cases() -> Vec<(&'static str, f64, Eval)> {
        let (lane, road) = (lane(), road());
        let mut out: Vec<(&str, f64, Eval)> = Vec::new();
        for t in LANE_TIMES {
            let r = lane.clone();
            out.push(("lane", t, Box::new(move |t| (r.sample(t), r.chained(t)))));
        }
        for t in ROAD_TIMES {
            let r = road.clone();
            out.push(("road", t, Box::new(move |t| (r.sample(t), r.chained(t)))));
        }
        out
    }

    #[test]
    fn the_smooth_step_is_the_ninth_order_one_with_flat_ends() {
        let h = 1e-5;
        for tau in [0.05, 0.3, 0.5, 0.81, 0.97] {
            let (a, b) = (smooth_step(tau - h), smooth_step(tau + h));
            let s = smooth_step(tau);
            for k in 0..4 {
                let fd = (b[k] - a[k]) / (2.0 * h);
                // central differences: truncation h^2 |s^(k+3)| / 6, rounding ~1e-16 |s^(k)| / h
                // (~1e-9); the largest residual seen is 1.8e-8 (relative), the tolerance 1e-7
                assert!(
                    (fd - s[k + 1]).abs() < 1e-7 * (1.0 + s[k + 1].abs()),
                    "tau = {tau}, order {}: {fd} vs {}",
                    k + 1,
                    s[k + 1]
                );
            }
        }
        assert_eq!(smooth_step(-0.5), [0.0; 5]);
        assert_eq!(smooth_step(1.5), [1.0, 0.0, 0.0, 0.0, 0.0]);
        // continuity at the ends: s^(k) ~ tau^(5 - k) as tau -> 0 (and likewise at 1), so s
        // meets 0 and 1 and its derivatives 1..4 vanish there (|s^(k)| <= 15120 eps^(5 - k))
        for eps in [1e-3, 1e-6] {
            let (a, b) = (smooth_step(eps), smooth_step(1.0 - eps));
            for k in 0..5 {
                let target = if k == 0 { 1.0 } else { 0.0 };
                let bound = 2e4 * eps.powi(5 - k as i32);
                assert!(a[k].abs() < bound, "eps = {eps}, order {k}: {}", a[k]);
                assert!(
                    (b[k] - target).abs() < bound + 1e-15,
                    "eps = {eps}, order {k}: {}",
                    b[k]
                );
            }
        }
    }

    #[test]
    fn chained_equals_t1_of_q_d_and_t2_inverse_of_v_d() {
        let car = car();
        for (name, t, f) in all_cases() {
            let (s, c) = f(t);
            let x = car.t1(&s.q).unwrap();
            let u = car.t2_inverse(&s.q) * s.v;
            assert!(
                (x - c.x).norm() < 1e-10 * (1.0 + x.norm()),
                "{name} t = {t}: T1(q_d) = {x}, chained {}",
                c.x
            );
            assert!(
                (u - c.u).norm() < 1e-10 * (1.0 + u.norm()),
                "{name} t = {t}: T2^-1 v_d = {u}, chained {}",
                c.u
            );
            // x4d = (y'' x' - y' x'') / x'^3 is tan(phi_d) / (l cos^3(theta_d))
            let x4 = s.q[3].tan() / (car.wheelbase * s.q[2].cos().powi(3));
            assert!((x4 - c.x[3]).abs() < 1e-10 * (1.0 + x4.abs()), "{x4}");
            // the chart point of the reference itself is the reference
            let m = Measurement { q: s.q, v: s.v };
            let reference = lane();
            let p = reference
                .chart_point(t, &m, HeadingTrig::of(s.q[2]))
                .unwrap();
            assert!((p.x - c.x).norm() < 1e-10 * (1.0 + x.norm()));
            assert!((p.u - c.u).norm() < 1e-10 * (1.0 + u.norm()));
            assert!((p.input.t2() - car.t2(&s.q)).norm() < 1e-10 * car.t2(&s.q).norm());
        }
        // the lane change does bend: x4d is not trivially zero
        let c = lane().chained(3.0);
        assert!(c.x[3].abs() > 0.1 && c.u[1].abs() > 0.01, "{c:?}");
    }

    #[test]
    fn the_chained_rates_match_the_kinematics_and_finite_differences() {
        // central differences with h = 1e-4: the error is the truncation h^2 f''' / 6 (rounding,
        // 1e-16 |f| / h, is ~1e-12); the largest residual seen, relative to 1 + |f'|, is 3.5e-9
        // for X_d' and 1.9e-8 for u_d' (whose third derivative involves y^(6)), and each shrinks
        // by 4 when h halves (truncation, not a formula error): the tolerance 1e-7 leaves a
        // margin of 5
        let h = 1e-4;
        for (name, t, f) in all_cases() {
            let (_, c) = f(t);
            let (_, a) = f(t - h);
            let (_, b) = f(t + h);
            let rate = chained_rate(&c.x, &c.u);
            assert!(
                (rate - c.x_dot).norm() < 1e-12 * (1.0 + rate.norm()),
                "{name} t = {t}: (11) gives {rate}, x_dot = {}",
                c.x_dot
            );
            let x_fd = (b.x - a.x) / (2.0 * h);
            assert!(
                (x_fd - c.x_dot).norm() < 1e-7 * (1.0 + c.x_dot.norm()),
                "{name} t = {t}: X_d' = {x_fd} by differences, {} analytic",
                c.x_dot
            );
            let u_fd = (b.u - a.u) / (2.0 * h);
            assert!(
                (u_fd - c.u_dot).norm() < 1e-7 * (1.0 + c.u_dot.norm()),
                "{name} t = {t}: u_d' = {u_fd} by differences, {} analytic",
                c.u_dot
            );
        }
    }

    #[test]
    fn the_sample_satisfies_the_car_s_kinematics() {
        // the same step and tolerance as for the chained rates: the largest residuals seen are
        // 2.9e-9 for q_d' and 1.9e-8 for v_d', shrinking by 4 when h halves
        let car = car();
        let h = 1e-4;
        for (name, t, f) in all_cases() {
            let (s, _) = f(t);
            let (a, _) = f(t - h);
            let (b, _) = f(t + h);
            let q_fd = (b.q - a.q) / (2.0 * h);
            let q_dot = car.kinematics(&s.q, &s.v);
            assert!(
                (q_fd - q_dot).norm() < 1e-7 * (1.0 + q_dot.norm()),
                "{name} t = {t}: q_d' = {q_fd} by differences, S(q_d) v_d = {q_dot}"
            );
            let v_fd = (b.v - a.v) / (2.0 * h);
            assert!(
                (v_fd - s.v_dot).norm() < 1e-7 * (1.0 + s.v_dot.norm()),
                "{name} t = {t}: v_d' = {v_fd} by differences, {} analytic",
                s.v_dot
            );
        }
    }

    #[test]
    fn a_lane_change_beyond_the_chart_is_refused_with_the_time() {
        let sharp = LaneChange::new(1.0, 3.0, 2.0, 0.5).unwrap();
        let err = CarReference::new(car(), sharp, 5.0).unwrap_err();
        let Error::Invalid { field, reason } = &err else {
            panic!("expected Error::Invalid, got {err:?}");
        };
        assert_eq!(field, "reference");
        assert!(
            reason.contains("phi_d") && reason.contains("pi/2"),
            "{reason}"
        );
        let t: f64 = reason
            .strip_prefix("at t = ")
            .and_then(|r| r.split(':').next())
            .and_then(|r| r.parse().ok())
            .unwrap_or_else(|| panic!("no time in {reason}"));
        assert!((2.0..2.1).contains(&t), "{reason}");
        // the reference just before is fine
        assert!(CarReference::new(car(), sharp, t - 2.0 * CHECK_STEP).is_ok());
    }

    #[test]
    fn a_road_without_forward_motion_is_refused() {
        for speed in [0.0, -1.0] {
            let backwards = SineRoad {
                speed,
                amplitude: 0.5,
                wavelength: 10.0,
            };
            let err = CarReference::new(car(), backwards, 5.0).unwrap_err();
            let Error::Invalid { field, reason } = &err else {
                panic!("expected Error::Invalid, got {err:?}");
            };
            assert_eq!(field, "reference");
            assert!(
                reason.starts_with("u1d = x_d' vanishes at t = 0.000000"),
                "{reason}"
            );
        }
        // a car slowing to a stop is refused when its speed reaches zero
        #[derive(Debug)]
        struct Stopping;
        impl FlatOutput for Stopping {
            fn at(&self, t: f64) -> ([f64; 5], [f64; 5]) {
                ([t - 0.25 * t * t, 1.0 - 0.5 * t, -0.5, 0.0, 0.0], [0.0; 5])
            }
        }
        let err = CarReference::new(car(), Stopping, 5.0).unwrap_err();
        assert!(
            err.to_string().contains("vanishes at t = 2.000000"),
            "{err}"
        );
    }

    #[test]
    fn bad_numbers_are_refused_naming_the_field() {
        assert!(matches!(
            CarReference::new(car(), LaneChange::default(), 0.0),
            Err(Error::NonPositive { field, .. }) if field == "reference.horizon"
        ));
        // a lane change settles: checked up to its end, it runs for ever
        assert!(CarReference::new(car(), LaneChange::default(), f64::INFINITY).is_ok());
        assert!(CarReference::new(car(), LaneChange::default(), 1e9).is_ok());
        // an output that does not say where it settles needs a horizon that can be checked
        struct Straight;
        impl FlatOutput for Straight {
            fn at(&self, t: f64) -> ([f64; 5], [f64; 5]) {
                ([t, 1.0, 0.0, 0.0, 0.0], [0.0; 5])
            }
        }
        for horizon in [f64::INFINITY, 1e9] {
            assert!(matches!(
                CarReference::new(car(), Straight, horizon),
                Err(Error::Invalid { field, .. }) if field == "reference.horizon"
            ));
        }
        assert!(CarReference::new(car(), Straight, 10.0).is_ok());
        assert!(matches!(
            LaneChange::new(1.0, 1.0, 2.0, 0.0),
            Err(Error::NonPositive { field, .. }) if field == "reference.duration"
        ));
        assert!(matches!(
            SineRoad::new(1.0, f64::NAN, 2.0),
            Err(Error::NonFinite { field, .. }) if field == "reference.amplitude"
        ));
        // built literally with a zero duration or wavelength: the grid check refuses it
        let flat = LaneChange {
            duration: 0.0,
            ..LaneChange::default()
        };
        assert!(matches!(
            CarReference::new(car(), flat, 5.0),
            Err(Error::Invalid { field, .. }) if field == "reference"
        ));
        let flat = SineRoad {
            speed: 1.0,
            amplitude: 1.0,
            wavelength: 0.0,
        };
        assert!(matches!(
            CarReference::new(car(), flat, 5.0),
            Err(Error::Invalid { field, .. }) if field == "reference"
        ));
    }

    #[test]
    fn a_measurement_outside_the_chart_is_refused_with_the_time() {
        let r = lane();
        for (q, name) in [
            ([0.0, 0.0, 1.7, 0.0], "robot.theta"),
            ([0.0, 0.0, 0.1, -1.6], "robot.phi"),
        ] {
            let m = Measurement {
                q: Vector4::from(q),
                v: Vector2::new(1.0, 0.0),
            };
            let err = r.chart_point(3.25, &m, HeadingTrig::of(q[2])).unwrap_err();
            let Error::Invalid { field, reason } = &err else {
                panic!("expected Error::Invalid, got {err:?}");
            };
            assert_eq!(field, "planner.chart");
            assert!(
                reason.contains("left the car's chart at t = 3.25") && reason.contains(name),
                "{reason}"
            );
        }
        assert_eq!(r.projection(), None);
        r.set_projection(Some(1.0));
        assert_eq!(r.projection(), None);
        assert_eq!(r.horizon(), 8.0);
    }

    /// In the path chart the reference's own configuration is X_d = [t, 0, 0, 0] with u = u_d =
    /// [1, 0], on every reference and at every time (round the circle past theta_d = pi too),
    /// and the chart point is the car's path chart at the projection.
    #[test]
    fn in_the_path_chart_the_reference_is_the_chart_s_origin() {
        let circle = CarReference::with_chart(
            car(),
            Circle::new(3.0, 0.4).unwrap(),
            f64::INFINITY,
            CarChart::Path,
        )
        .unwrap();
        let lane =
            CarReference::with_chart(car(), LaneChange::default(), 8.0, CarChart::Path).unwrap();
        assert_eq!(circle.chart(), CarChart::Path);
        assert_eq!(lane.chart(), CarChart::Path);
        for t in [0.0, 1.3, 4.0, 7.9, 12.5, 30.0] {
            for (name, r) in [
                ("circle", &circle as &dyn ChainedReference<4>),
                ("lane", &lane),
            ] {
                let s = r.sample(t);
                let m = Measurement { q: s.q, v: s.v };
                r.set_projection(Some(t + 0.01));
                let p = r.chart_point(t, &m, HeadingTrig::of(s.q[2])).unwrap();
                let c = r.chained(t);
                assert!(
                    (p.x - c.x).norm() < 1e-9 * (1.0 + t) && (p.u - c.u).norm() < 1e-9,
                    "{name} t = {t}: {} {} vs {} {}",
                    p.x,
                    p.u,
                    c.x,
                    c.u
                );
                assert_eq!(c.x, Vector4::new(t, 0.0, 0.0, 0.0));
                assert!((r.projection().unwrap() - t).abs() < 1e-9);
            }
        }
        // a robot beside the circle and turned: d and theta~ as in the plane (the first
        // projection searches; of the circle's laps it takes the one nearest in time)
        circle.set_projection(None);
        let s = circle.sample(2.0);
        let (sn, cs) = s.q[2].sin_cos();
        let q = Vector4::new(s.q[0] - 0.3 * sn, s.q[1] + 0.3 * cs, s.q[2] + 0.2, 0.0);
        let p = circle
            .chart_point(2.0, &Measurement { q, v: s.v }, HeadingTrig::of(q[2]))
            .unwrap();
        // inside a circle of radius 3 at 0.3 m: a = v (1 - d / r)
        let a = 1.2 * (1.0 - 0.3 / 3.0);
        assert!((p.x[0] - 2.0).abs() < 1e-9 && (p.x[1] - 0.3).abs() < 1e-12);
        assert!((p.x[2] - a * 0.2f64.tan()).abs() < 1e-12, "{}", p.x);
    }

    /// A circle turns past 90 degrees: the world chart refuses it and says so; the path chart
    /// takes it. A path that stops is refused in the path chart too.
    #[test]
    fn the_world_chart_refuses_a_circle_and_names_the_path_chart() {
        let circle = Circle::new(3.0, 0.4).unwrap();
        let err = CarReference::new(car(), circle, f64::INFINITY).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("theta_d") && text.contains("planner.chart = \"path\""),
            "{text}"
        );
        #[derive(Debug)]
        struct Stopping;
        impl FlatOutput for Stopping {
            fn at(&self, t: f64) -> ([f64; 5], [f64; 5]) {
                ([0.0; 5], [t - 0.25 * t * t, 1.0 - 0.5 * t, -0.5, 0.0, 0.0])
            }
        }
        let err = CarReference::with_chart(car(), Stopping, 5.0, CarChart::Path).unwrap_err();
        assert!(
            err.to_string().contains("v_d vanishes at t = 2.000000"),
            "{err}"
        );
        // north (x_d' = 0) is fine in the path chart
        assert!(CarReference::with_chart(car(), Stopping, 1.9, CarChart::Path).is_ok());
    }
}
