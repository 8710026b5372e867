//! A reference generated from input profiles: the speed v_d(t) and yaw rate w_d(t) are given as
//! sums of sines, the heading is their closed-form integral and the position is integrated by
//! Gauss-Legendre quadrature, so that q_d' = S(q_d) v_d holds to near machine precision.

use std::fmt;

use nalgebra::{Vector2, Vector3};

use super::arc::sinc;
use super::{RefSample, Reference, Requirement};
use crate::error::{Error, Result};
use crate::fastmath;
use crate::validate;

/// One term a sin(f t + p) of a [`Sines`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Term {
    amplitude: f64,
    frequency: f64,
    phase: f64,
}

/// A finite sum of sines, s(t) = c + sum_i a_i sin(f_i t + p_i), with its derivative and its
/// integral from 0 in closed form.
///
/// ```
/// use nhtrack::reference::Sines;
/// let s = Sines::new(1.0, &[0.5], &[2.0], &[0.0]).unwrap();
/// assert!((s.value(0.25) - (1.0 + 0.5 * 0.5f64.sin())).abs() < 1e-15);
/// assert!((s.integral(1.0) - (1.0 + 0.25 * (1.0 - 2f64.cos()))).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Sines {
    offset: f64,
    terms: Vec<Term>,
}

impl Sines {
    /// Validated constructor: `offset` c and every amplitude a_i, frequency f_i (rad/s) and
    /// phase p_i (rad) finite, the three slices of equal length, every f_i >= 0, and the bounds
    /// |c| + sum |a_i|, sum |a_i| f_i, sum |a_i| f_i^2 on s, s', s'' finite.
    pub fn new(offset: f64, amplitude: &[f64], frequency: &[f64], phase: &[f64]) -> Result<Self> {
        validate::finite("offset", offset)?;
        validate::length("frequency", frequency.len(), amplitude.len())?;
        validate::length("phase", phase.len(), amplitude.len())?;
        validate::all_finite("amplitude", amplitude)?;
        validate::all_finite("frequency", frequency)?;
        validate::all_finite("phase", phase)?;
        for (i, &f) in frequency.iter().enumerate() {
            validate::non_negative(&format!("frequency[{i}]"), f)?;
        }
        let terms = amplitude
            .iter()
            .zip(frequency)
            .zip(phase)
            .map(|((&amplitude, &frequency), &phase)| Term {
                amplitude,
                frequency,
                phase,
            })
            .collect();
        let sines = Self { offset, terms };
        let bounds = [
            sines.bound(),
            sines.derivative_bound(),
            sines.second_derivative_bound(),
        ];
        if bounds.iter().any(|b| !b.is_finite()) {
            return Err(Error::Invalid {
                field: "amplitude".into(),
                reason: "the sum or its first two derivatives would overflow".into(),
            });
        }
        Ok(sines)
    }

    /// The constant s(t) = `value` (no sine terms).
    pub fn constant(value: f64) -> Result<Self> {
        Self::new(value, &[], &[], &[])
    }

    /// The offset c.
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// Number of sine terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether there are no sine terms (the sum is the constant offset).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// s(t) = c + sum_i a_i sin(f_i t + p_i).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.terms.iter().fold(self.offset, |acc, term| {
            acc + term.amplitude * fastmath::sin_cos(term.frequency * t + term.phase).0
        })
    }

    /// s'(t) = sum_i a_i f_i cos(f_i t + p_i).
    #[inline]
    pub fn derivative(&self, t: f64) -> f64 {
        self.terms.iter().fold(0.0, |acc, term| {
            acc + term.amplitude
                * term.frequency
                * fastmath::sin_cos(term.frequency * t + term.phase).1
        })
    }

    /// The integral of s from 0 to t: c t + sum_i (a_i / f_i) (cos p_i - cos(f_i t + p_i)),
    /// evaluated as c t + sum_i a_i t sinc(f_i t / 2) sin(p_i + f_i t / 2), which is exact in
    /// the limit f_i -> 0 (a term of frequency 0 contributes a_i sin(p_i) t) and free of
    /// cancellation for small f_i t.
    #[inline]
    pub fn integral(&self, t: f64) -> f64 {
        self.terms.iter().fold(self.offset * t, |acc, term| {
            let half = 0.5 * term.frequency * t;
            acc + term.amplitude * t * sinc(half) * fastmath::sin_cos(term.phase + half).0
        })
    }

    /// The largest frequency max_i f_i (rad/s) (0 without terms).
    pub fn max_frequency(&self) -> f64 {
        self.terms.iter().fold(0.0, |m, term| m.max(term.frequency))
    }

    /// |c| + sum_i |a_i|, a bound on |s(t)|.
    pub fn bound(&self) -> f64 {
        self.terms
            .iter()
            .fold(self.offset.abs(), |acc, term| acc + term.amplitude.abs())
    }

    /// sum_i |a_i| f_i, a bound on |s'(t)|.
    fn derivative_bound(&self) -> f64 {
        self.terms
            .iter()
            .fold(0.0, |acc, term| acc + term.amplitude.abs() * term.frequency)
    }

    /// sum_i |a_i| f_i^2, a bound on |s''(t)|.
    fn second_derivative_bound(&self) -> f64 {
        self.terms.iter().fold(0.0, |acc, term| {
            acc + term.amplitude.abs() * term.frequency * term.frequency
        })
    }
}

/// Knot spacing (s) of the precomputed positions (smaller for fast profiles, see
/// [`SpeedProfile::new`]).
const STEP: f64 = 0.01;
/// At most this many knot intervals on [0, T].
const MAX_KNOTS: f64 = 1.0e7;
/// Largest phase advance (rad) of the integrand within one knot interval; the 8-point rule's
/// relative error for e^{i omega t} over an interval of omega h = 2 is about 1e-18.
const MAX_TURN_PER_STEP: f64 = 2.0;
/// The sign check of w_d samples at least this many points per second and per period of its
/// fastest term.
const CHECKS_PER_UNIT: f64 = 20.0;
/// At most this many sign-check grid points.
const MAX_CHECKS: f64 = 1.0e8;
/// Bisection depth of the sign check between grid points.
const MAX_DEPTH: u32 = 60;

/// 8-point Gauss-Legendre nodes on [-1, 1] (the positive half; the rule is symmetric).
#[allow(clippy::excessive_precision)]
pub(super) const GL_NODES: [f64; 4] = [
    0.183_434_642_495_649_804_939_476_1,
    0.525_532_409_916_328_985_817_739_0,
    0.796_666_477_413_626_739_591_553_9,
    0.960_289_856_497_536_231_683_560_9,
];
/// The matching weights (summing to 1 over the half, 2 over the whole rule).
#[allow(clippy::excessive_precision)]
pub(super) const GL_WEIGHTS: [f64; 4] = [
    0.362_683_783_378_361_982_965_150_4,
    0.313_706_645_877_887_287_337_962_2,
    0.222_381_034_453_374_470_544_356_0,
    0.101_228_536_290_376_259_152_531_4,
];

/// A reference generated by its inputs: v_d(t) and w_d(t) are [`Sines`], and from the start
/// pose (x0, y0, theta0)
///
/// ```text
/// theta_d(t) = theta0 + int_0^t w_d            (closed form)
/// x_d(t)     = x0 + int_0^t v_d cos(theta_d)    (Gauss-Legendre)
/// y_d(t)     = y0 + int_0^t v_d sin(theta_d)
/// v_d'(t)    = [v_d'(t), w_d'(t)]               (closed form)
/// ```
///
/// on the horizon [0, T]. The position integrals are precomputed at knots t_k = k h (the last
/// interval ends at T) with the 8-point Gauss-Legendre rule per interval and compensated
/// summation; [`Reference::sample`] adds the 8-point integral from the knot below t, so every
/// sample is accurate to near machine precision and allocation-free. Times outside [0, T] are
/// clamped to it.
///
/// ```
/// use nhtrack::reference::{Reference, Sines, SpeedProfile};
/// let v = Sines::new(1.0, &[0.2], &[0.5], &[0.0]).unwrap();
/// let w = Sines::new(0.8, &[0.3], &[1.0], &[0.0]).unwrap();
/// let r = SpeedProfile::new(0.0, 0.0, 0.0, v, w, 20.0).unwrap();
/// assert_eq!(r.horizon(), 20.0);
/// let s = r.sample(3.0);
/// assert!((s.q[2] - (0.8 * 3.0 + 0.3 * (1.0 - 3f64.cos()))).abs() < 1e-14);
/// ```
#[derive(Clone, PartialEq)]
pub struct SpeedProfile {
    x0: f64,
    y0: f64,
    theta0: f64,
    v: Sines,
    w: Sines,
    horizon: f64,
    /// knot spacing h
    step: f64,
    /// number of knot intervals n: knots t_k = k h for k < n, t_n = T
    intervals: usize,
    /// [int_0^{t_k} v cos theta, int_0^{t_k} v sin theta] for k = 0..=n
    knots: Vec<[f64; 2]>,
}

impl SpeedProfile {
    /// Validated constructor, from the start pose, the speed profile `v` (m/s), the yaw-rate
    /// profile `w` (rad/s) and the horizon T = `horizon` (s).
    ///
    /// * the start pose must be finite and T > 0 finite;
    /// * u1d = w_d must not vanish or change sign on [0, T] (Assumption 3): w_d is checked at
    ///   every knot and on a grid of at least 20 points per second and per period of its
    ///   fastest term, and between grid points wherever the bound |w_d''| <= sum |a_i| f_i^2
    ///   cannot exclude a zero the interval is bisected (w_d within its rounding error,
    ///   16 eps (|c| + sum |a_i|), of zero counts as vanishing); the error (field `w`) names the
    ///   first suspect time;
    /// * the knot spacing is h = 0.01 s, reduced for fast profiles so that the integrand turns
    ///   by at most 2 rad per interval (h <= 2 / (max f_v + |w_d|max + max f_w)); T / h must not
    ///   exceed 10 million.
    pub fn new(x0: f64, y0: f64, theta0: f64, v: Sines, w: Sines, horizon: f64) -> Result<Self> {
        Self::with_requirement(x0, y0, theta0, v, w, horizon, Requirement::TurnRate)
    }

    /// As [`SpeedProfile::new`] for a chart's [`Requirement`]: with `ForwardSpeed` (the path
    /// chart) it is the speed v_d that must stay > 0 on [0, T] (checked the same way), and w_d
    /// may vanish or change sign.
    ///
    /// # Errors
    ///
    /// As [`SpeedProfile::new`], naming `v` for a speed that does not stay > 0.
    pub fn with_requirement(
        x0: f64,
        y0: f64,
        theta0: f64,
        v: Sines,
        w: Sines,
        horizon: f64,
        requirement: Requirement,
    ) -> Result<Self> {
        validate::finite("x0", x0)?;
        validate::finite("y0", y0)?;
        validate::finite("theta0", theta0)?;
        validate::positive("horizon", horizon)?;

        // knot spacing: the integrand v cos(theta) oscillates at most at about
        // max f_v + max |w| + max f_w rad/s
        let fastest = v.max_frequency() + w.bound() + w.max_frequency();
        let step = if fastest * STEP > MAX_TURN_PER_STEP {
            MAX_TURN_PER_STEP / fastest
        } else {
            STEP
        };
        let ratio = horizon / step;
        if ratio.is_nan() || ratio > MAX_KNOTS {
            return Err(Error::Invalid {
                field: "horizon".into(),
                reason: format!(
                    "T / h = {horizon} s / {step:e} s = {ratio:e} knot intervals exceeds the \
                     limit of {MAX_KNOTS:e}"
                ),
            });
        }
        let nearest = ratio.round();
        let intervals = if nearest >= 1.0 && (ratio - nearest).abs() <= 1e-9 * nearest {
            nearest
        } else {
            ratio.ceil().max(1.0)
        } as usize;

        let profile = Self {
            x0,
            y0,
            theta0,
            v,
            w,
            horizon,
            step,
            intervals,
            knots: Vec::new(),
        };
        match requirement {
            Requirement::TurnRate => profile.check_sign(&profile.w, "w", "u1d = w_d", 0.0)?,
            Requirement::ForwardSpeed => {
                profile.check_sign(&profile.v, "v", "the speed v_d", 1.0)?
            }
        }
        profile.with_knots()
    }

    /// Start pose [x0, y0, theta0].
    pub fn start(&self) -> Vector3<f64> {
        Vector3::new(self.x0, self.y0, self.theta0)
    }

    /// The speed profile v_d (m/s).
    pub fn speed(&self) -> &Sines {
        &self.v
    }

    /// The yaw-rate profile w_d (rad/s) (= u1d).
    pub fn rate(&self) -> &Sines {
        &self.w
    }

    /// The knot spacing h (s).
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Time of knot k (t_n = T exactly).
    #[inline]
    fn knot_time(&self, k: usize) -> f64 {
        if k >= self.intervals {
            self.horizon
        } else {
            k as f64 * self.step
        }
    }

    /// theta_d(t) = theta0 + int_0^t w_d.
    #[inline]
    fn theta(&self, t: f64) -> f64 {
        self.theta0 + self.w.integral(t)
    }

    /// int_a^b v_d [cos theta_d, sin theta_d] by the 8-point Gauss-Legendre rule.
    #[inline]
    fn quadrature(&self, a: f64, b: f64) -> [f64; 2] {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (a + b);
        let mut sum = [0.0; 2];
        for (&node, &weight) in GL_NODES.iter().zip(&GL_WEIGHTS) {
            for s in [mid - half * node, mid + half * node] {
                let speed = self.v.value(s);
                let (sin, cos) = fastmath::sin_cos(self.theta(s));
                sum[0] += weight * speed * cos;
                sum[1] += weight * speed * sin;
            }
        }
        [half * sum[0], half * sum[1]]
    }

    /// Assumption 3 for the signal `w` (w_d for the world chart, v_d for the path chart):
    /// sign(w(0)) w(t) > 0 on [0, T], and, if `required` is non-zero, sign(w(0)) = `required`.
    fn check_sign(&self, w: &Sines, field: &str, what: &str, required: f64) -> Result<()> {
        let w0 = w.value(0.0);
        let horizon = self.horizon;
        let fail = |t: f64| Error::Invalid {
            field: field.into(),
            reason: if required > 0.0 {
                format!(
                    "{what} must stay > 0 (forward motion, for the path chart), but falls to 0 \
                     near t = {t:.3} s on [0, {horizon}] s"
                )
            } else {
                format!(
                    "{what} vanishes or changes sign near t = {t:.3} s (Assumption 3); it must \
                     keep the sign of its value {w0} at t = 0, without approaching 0, on \
                     [0, {horizon}] s (planner.chart = \"path\" allows that)"
                )
            },
        };
        if !(w0 != 0.0 && w0.is_finite()) || (required != 0.0 && w0.signum() != required) {
            return Err(fail(0.0));
        }
        let sign = w0.signum();

        // every knot
        let mut first: Option<f64> = None;
        for k in 1..=self.intervals {
            let t = self.knot_time(k);
            if !positive(sign * w.value(t)) {
                first = Some(t);
                break;
            }
        }

        // the grid, refined where the curvature bound cannot exclude a zero
        let fastest = w.max_frequency();
        let mut spacing = 1.0 / CHECKS_PER_UNIT;
        if fastest > 0.0 {
            spacing = spacing.min(std::f64::consts::TAU / fastest / CHECKS_PER_UNIT);
        }
        let count = (horizon / spacing).ceil().max(1.0);
        if count.is_nan() || count > MAX_CHECKS {
            return Err(Error::Invalid {
                field: field.into(),
                reason: format!(
                    "fastest frequency {fastest:e} rad/s needs {count:e} sign checks over the \
                     horizon, more than {MAX_CHECKS:e}"
                ),
            });
        }
        let count = count as usize;
        let spacing = horizon / count as f64;
        let mut check = SignCheck {
            w,
            sign,
            curvature: w.second_derivative_bound(),
            noise: 16.0 * f64::EPSILON * w.bound(),
            budget: 2 * count + 1_000_000,
        };
        let mut a = 0.0;
        let mut sa = sign * w0;
        for i in 1..=count {
            let b = if i == count {
                horizon
            } else {
                i as f64 * spacing
            };
            if first.is_some_and(|t| t <= a) {
                break;
            }
            let sb = sign * w.value(b);
            if let Some(t) = check.first_bad(a, sa, b, sb, MAX_DEPTH) {
                first = Some(first.map_or(t, |f| f.min(t)));
                break;
            }
            a = b;
            sa = sb;
        }
        match first {
            Some(t) => Err(fail(t)),
            None => Ok(()),
        }
    }

    /// Fill the knot table (compensated running sums of the per-interval quadratures).
    fn with_knots(mut self) -> Result<Self> {
        let mut knots = Vec::with_capacity(self.intervals + 1);
        knots.push([0.0; 2]);
        let mut sum = [Neumaier::default(); 2];
        for k in 0..self.intervals {
            let piece = self.quadrature(self.knot_time(k), self.knot_time(k + 1));
            sum[0].add(piece[0]);
            sum[1].add(piece[1]);
            knots.push([sum[0].value(), sum[1].value()]);
        }
        if knots.iter().flatten().any(|x| !x.is_finite()) {
            return Err(Error::Invalid {
                field: "v".into(),
                reason: "the integrated position x_d, y_d is not finite".into(),
            });
        }
        self.knots = knots;
        Ok(self)
    }
}

/// Everything but the knot table (which has up to 10 million entries).
impl fmt::Debug for SpeedProfile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SpeedProfile")
            .field("x0", &self.x0)
            .field("y0", &self.y0)
            .field("theta0", &self.theta0)
            .field("v", &self.v)
            .field("w", &self.w)
            .field("horizon", &self.horizon)
            .field("step", &self.step)
            .field("knots", &self.knots.len())
            .finish()
    }
}

/// x > 0 (false for NaN).
#[inline]
fn positive(x: f64) -> bool {
    x > 0.0
}

/// Neumaier's compensated sum.
#[derive(Debug, Clone, Copy, Default)]
struct Neumaier {
    sum: f64,
    compensation: f64,
}

impl Neumaier {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.compensation += (self.sum - t) + x;
        } else {
            self.compensation += (x - t) + self.sum;
        }
        self.sum = t;
    }

    fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

/// Search for a zero of w between two grid points.
struct SignCheck<'a> {
    w: &'a Sines,
    /// sign of w(0)
    sign: f64,
    /// bound on |w''|
    curvature: f64,
    /// bound on the rounding error of one evaluation of w
    noise: f64,
    /// evaluations left for bisection; when exhausted only the grid points are checked
    budget: usize,
}

impl SignCheck<'_> {
    /// The first time in (a, b] at which sign * w may be <= 0, given sa = sign w(a) > 0 and
    /// sb = sign w(b). On [a, b], sign w >= min(sa, sb) - |w''|max (b - a)^2 / 8; where this
    /// bound (less the rounding error of w) is not positive the interval is bisected, left half
    /// first. Once the curvature term is below the rounding error, an endpoint is within twice
    /// the rounding error of zero: w vanishes there as far as f64 can tell.
    fn first_bad(&mut self, a: f64, sa: f64, b: f64, sb: f64, depth: u32) -> Option<f64> {
        let len = b - a;
        let bend = self.curvature * len * len / 8.0;
        let b_ok = sb > 0.0;
        if b_ok && sa.min(sb) - bend - self.noise > 0.0 {
            return None;
        }
        let m = a + 0.5 * len;
        let unresolved = depth == 0 || !(m > a && m < b);
        if !b_ok {
            if unresolved || self.budget == 0 {
                return Some(b);
            }
        } else if unresolved || bend <= self.noise {
            return Some(if sa <= sb { a } else { b });
        } else if self.budget == 0 {
            return None;
        }
        self.budget -= 1;
        let sm = self.sign * self.w.value(m);
        if !positive(sm) {
            return self.first_bad(a, sa, m, sm, depth - 1);
        }
        match self.first_bad(a, sa, m, sm, depth - 1) {
            Some(t) => Some(t),
            None => self.first_bad(m, sm, b, sb, depth - 1),
        }
    }
}

impl Reference for SpeedProfile {
    /// t is clamped to [0, T].
    #[inline]
    fn sample(&self, t: f64) -> RefSample {
        let t = t.clamp(0.0, self.horizon);
        // `as` saturates (NaN -> 0); the knot table has intervals + 1 >= 2 entries
        let k = ((t / self.step) as usize).min(self.intervals - 1);
        let base = self.knots.get(k).copied().unwrap_or([f64::NAN; 2]);
        let piece = self.quadrature(self.knot_time(k), t);
        RefSample {
            q: Vector3::new(
                self.x0 + (base[0] + piece[0]),
                self.y0 + (base[1] + piece[1]),
                self.theta(t),
            ),
            v: Vector2::new(self.v.value(t), self.w.value(t)),
            v_dot: Vector2::new(self.v.derivative(t), self.w.derivative(t)),
        }
    }

    /// T.
    fn horizon(&self) -> f64 {
        self.horizon
    }
}
