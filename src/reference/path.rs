//! A reference from a user's planar path: the position is the flat output of the unicycle, so
//! splines x(t), y(t) through the given points determine q_d, v_d and v_d' in closed form.

use std::f64::consts::{PI, TAU};
use std::fmt;

use nalgebra::{Vector2, Vector3};

use super::polynomial::Poly;
use super::spline::{derivatives, Coefficients, Spline};
use super::{RefSample, Reference, Requirement};
use crate::error::{Error, Result, Short};
use crate::validate;

/// Sign-check and unwrapping grid: this many steps per segment.
const GRID_STEPS: usize = 50;
/// Within one segment the heading may turn by at most this much (the branch of atan2 is chosen
/// nearest the mean of the heading's values at the segment's ends, and the heading is monotone,
/// so a turn below 2 pi is unambiguous).
const MAX_TURN: f64 = 1.8 * PI;
/// Relative tolerance of the non-vanishing test of x' y'' - y' x''.
const CURVATURE_TOL: f64 = 1e-12;

/// One segment on [t_i, t_{i+1}]: p(s) = c0 + c1 s + ... + c5 s^5 with s = t - t_i.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    x: Coefficients,
    y: Coefficients,
    /// mean of the unwrapped headings at the segment's ends
    heading: f64,
}

/// A reference through a planar path given at times t_0 < ... < t_{n-1} (n >= 4): x(t), y(t)
/// are splines ([`Spline`]): by default C2 cubics with not-a-knot end conditions (the third
/// derivative is continuous at t_1 and t_{n-2}; natural end conditions would force zero
/// curvature, hence w_d = 0, at both ends, against Assumption 3), or C4 natural quintics; and
/// from the flat outputs
///
/// ```text
/// theta_d = atan2(y', x')                              (unwrapped continuously)
/// v1d     = sqrt(x'^2 + y'^2)
/// v2d     = (x' y'' - y' x'') / v1d^2
/// v1d'    = (x' x'' + y' y'') / v1d
/// v2d'    = ((x' y''' - y' x''') v1d^2 - (x' y'' - y' x'') 2 (x' x'' + y' y'')) / v1d^4
/// ```
///
/// which satisfy q_d' = S(q_d) v_d exactly. theta_d starts at atan2(y', x') in (-pi, pi] at
/// t_0. A cubic's x''' is piecewise constant, so its v2d' jumps at the knots (everything else
/// is continuous); a quintic's v2d' and v2d'' are continuous.
/// Samples before t_0 or after t_{n-1} are clamped; the horizon is t_{n-1}.
///
/// ```
/// use nhtrack::reference::{PathSpline, Reference};
/// let t: Vec<f64> = (0..=40).map(|k| 0.25 * k as f64).collect();
/// let x: Vec<f64> = t.iter().map(|t| 2.0 * t.sin()).collect();
/// let y: Vec<f64> = t.iter().map(|t| -2.0 * t.cos()).collect();
/// let path = PathSpline::new(&t, &x, &y).unwrap();
/// let s = path.sample(5.0);
/// assert!((s.q[2] - 5.0).abs() < 1e-3 && (s.v[0] - 2.0).abs() < 1e-3);
/// ```
#[derive(Clone, PartialEq)]
pub struct PathSpline {
    times: Vec<f64>,
    segments: Vec<Segment>,
    spline: Spline,
}

impl PathSpline {
    /// Validated constructor from the times `t` (s) (finite, strictly increasing, at least 4)
    /// and the positions `x`, `y` (m) (finite, as many as `t`).
    ///
    /// The path must keep moving and keep turning one way (Assumption 3: u1d = v2d must not
    /// vanish or change sign): x' y'' - y' x'', a polynomial on each segment, must stay away
    /// from zero (relative to 1e-12 of its own size and of v^2 / segment length) with the sign
    /// it has at t_0; it is certified on the whole segment (Bernstein bounds), the speed on a
    /// grid of 51 points per segment.
    /// The heading may turn by at most 1.8 pi within one segment (add points otherwise).
    /// Errors name `t`, `x`, `y`, or `path` with the time at which the path stops or stops
    /// turning.
    pub fn new(t: &[f64], x: &[f64], y: &[f64]) -> Result<Self> {
        Self::with_requirement(t, x, y, Requirement::TurnRate)
    }

    /// As [`PathSpline::new`] for a chart's [`Requirement`]: with `ForwardSpeed` (the path
    /// chart) the path must keep moving (|(x', y')| > 0) but may run straight and turn either
    /// way.
    ///
    /// # Errors
    ///
    /// As [`PathSpline::new`].
    pub fn with_requirement(
        t: &[f64],
        x: &[f64],
        y: &[f64],
        requirement: Requirement,
    ) -> Result<Self> {
        Self::with_spline(t, x, y, Spline::Cubic, requirement)
    }

    /// As [`PathSpline::with_requirement`], fitted with `spline`.
    ///
    /// # Errors
    ///
    /// As [`PathSpline::new`].
    pub fn with_spline(
        t: &[f64],
        x: &[f64],
        y: &[f64],
        spline: Spline,
        requirement: Requirement,
    ) -> Result<Self> {
        if t.len() < 4 {
            return Err(Error::Invalid {
                field: "t".into(),
                reason: format!("needs at least 4 points, got {}", t.len()),
            });
        }
        validate::length("x", x.len(), t.len())?;
        validate::length("y", y.len(), t.len())?;
        validate::all_finite("t", t)?;
        if t[0] > 0.0 {
            return Err(Error::Invalid {
                field: "t".into(),
                reason: format!(
                    "the path must start at t <= 0 (runs start at t = 0), got t[0] = {:?}: \
                     it covers [{:?}, {:?}] s",
                    t[0],
                    t[0],
                    t[t.len() - 1]
                ),
            });
        }
        validate::all_finite("x", x)?;
        validate::all_finite("y", y)?;
        for (i, pair) in t.windows(2).enumerate() {
            if !positive(pair[1] - pair[0]) {
                return Err(Error::Invalid {
                    field: "t".into(),
                    reason: format!(
                        "must be strictly increasing: t[{}] = {} <= t[{i}] = {}",
                        i + 1,
                        pair[1],
                        pair[0]
                    ),
                });
            }
        }
        let cx = spline.fit(t, x);
        let cy = spline.fit(t, y);
        if cx.iter().chain(&cy).flatten().any(|c| !c.is_finite()) {
            return Err(Error::Invalid {
                field: "t".into(),
                reason: "the spline fit is not finite (points too close together in time)".into(),
            });
        }

        let mut segments = Vec::with_capacity(cx.len());
        let start = derivatives(&cx[0], 0.0);
        let start_y = derivatives(&cy[0], 0.0);
        let sign = (2.0 * (start[1] * start_y[2] - start_y[1] * start[2])).signum();
        // the world chart needs that turning sign kept; the path chart only needs motion
        let turning = requirement == Requirement::TurnRate;
        let mut heading = start_y[1].atan2(start[1]);
        for (i, (sx, sy)) in cx.iter().zip(&cy).enumerate() {
            let (t0, h) = (t[i], t[i + 1] - t[i]);
            check_segment(sx, sy, t0, h, turning.then_some(sign))?;
            let end = unwrap_segment(sx, sy, h, if turning { sign } else { 0.0 }, heading);
            if (end - heading).abs() > MAX_TURN {
                return Err(Error::Invalid {
                    field: "path".into(),
                    reason: format!(
                        "the heading turns by {:.3} rad between t = {} s and t = {} s, more \
                         than {MAX_TURN:.3} rad within one segment: add points",
                        (end - heading).abs(),
                        Short(t0),
                        Short(t[i + 1]),
                    ),
                });
            }
            segments.push(Segment {
                x: *sx,
                y: *sy,
                heading: 0.5 * (heading + end),
            });
            heading = end;
        }
        if !turning {
            check_steady(&segments, t)?;
        }
        Ok(Self {
            times: t.to_vec(),
            segments,
            spline,
        })
    }

    /// The knot times t_0..t_{n-1} (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }
}

/// The time span and the number of points (not every coefficient).
impl fmt::Debug for PathSpline {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PathSpline")
            .field("start", &self.times[0])
            .field("horizon", &self.horizon())
            .field("points", &self.times.len())
            .field("spline", &self.spline)
            .finish()
    }
}

/// x > 0 (false for NaN).
#[inline]
fn positive(x: f64) -> bool {
    x > 0.0
}

/// The path stops (speed 0) near `t`.
fn stops(t: f64) -> Error {
    Error::Invalid {
        field: "path".into(),
        reason: format!(
            "the path stops near t = {t:.3} s: heading undefined (the speed |(x', y')| must stay \
             > 0)"
        ),
    }
}

/// The path stops turning, or turns the other way, near `t`.
fn straightens(t: f64) -> Error {
    Error::Invalid {
        field: "path".into(),
        reason: format!(
            "u1d = w_d vanishes or changes sign near t = {t:.3} s (Assumption 3): the path must \
             turn the same way throughout, with no straight stretch or inflection"
        ),
    }
}

/// The path chart needs steady forward motion: a spline that nearly stops (its speed below
/// 1e-3 of its fastest, on the grid) turns its heading around over no distance, where the
/// chart's radius of curvature vanishes; refused with the time.
fn check_steady(segments: &[Segment], t: &[f64]) -> Result<()> {
    let mut slowest = (f64::INFINITY, t[0]);
    let mut fastest = 0.0f64;
    let mut previous: Option<(f64, f64)> = None;
    for (seg, pair) in segments.iter().zip(t.windows(2)) {
        let h = pair[1] - pair[0];
        for j in 0..=GRID_STEPS {
            let s = h * j as f64 / GRID_STEPS as f64;
            let (vx, vy) = (derivatives(&seg.x, s)[1], derivatives(&seg.y, s)[1]);
            let speed = vx.hypot(vy);
            fastest = fastest.max(speed);
            if speed < slowest.0 {
                slowest = (speed, pair[0] + s);
            }
            // a heading that turns by more than 90 degrees between neighbouring grid points:
            // the path runs back on itself (a cusp)
            if let Some((px, py)) = previous {
                if px * vx + py * vy < 0.0 {
                    return Err(Error::Invalid {
                        field: "path".into(),
                        reason: format!(
                            "the path reverses near t = {:.3} s (its direction turns around \
                             within {:.3e} s): the path chart needs steady forward motion \
                             (v_d > 0); space the points by time as the robot should move",
                            pair[0] + s,
                            h / GRID_STEPS as f64
                        ),
                    });
                }
            }
            previous = Some((vx, vy));
        }
    }
    if slowest.0 < 1e-3 * fastest {
        return Err(Error::Invalid {
            field: "path".into(),
            reason: format!(
                "the path nearly stops near t = {:.3} s (speed {:.3e} m/s, up to {:.3e} m/s \
                 elsewhere): the path chart needs steady forward motion (v_d > 0); space the \
                 points by time as the robot should move",
                slowest.1, slowest.0, fastest
            ),
        });
    }
    Ok(())
}

/// Check one segment: speed > 0 on the grid, and sign * (x' y'' - y' x'') bounded away from 0
/// on [0, h] (certified by [`Poly::first_nonpositive`]).
/// `sign` None: only the speed is checked (any turning allowed).
fn check_segment(
    cx: &Coefficients,
    cy: &Coefficients,
    t0: f64,
    h: f64,
    sign: Option<f64>,
) -> Result<()> {
    let speed2 = |s: f64| {
        let (dx, dy) = (derivatives(cx, s)[1], derivatives(cy, s)[1]);
        dx * dx + dy * dy
    };
    let grid = |j: usize| h * j as f64 / GRID_STEPS as f64;
    let mut max_speed2 = 0.0f64;
    for j in 0..=GRID_STEPS {
        let v2 = speed2(grid(j));
        if !positive(v2) {
            return Err(stops(t0 + grid(j)));
        }
        max_speed2 = max_speed2.max(v2);
    }
    let Some(sign) = sign else {
        return Ok(()); // any turning (the path chart): moving is all that is needed
    };
    // x' y'' - y' x''
    let (dx, dy) = (Poly::derivative(cx, 1), Poly::derivative(cy, 1));
    let (ddx, ddy) = (Poly::derivative(cx, 2), Poly::derivative(cy, 2));
    let cross = dx.mul(&ddy).combine(1.0, &dy.mul(&ddx), -1.0);
    let tol = CURVATURE_TOL * (max_speed2 / h + cross.scale(h));
    // g(s) = sign (x' y'' - y' x'') - tol must stay > 0 on [0, h]
    let g = cross.scaled(sign).shifted(-tol);
    match g.first_nonpositive(h) {
        None => Ok(()),
        Some(s) if speed2(s) <= 1e-12 * max_speed2 => Err(stops(t0 + s)),
        Some(s) => Err(straightens(t0 + s)),
    }
}

/// Follow the heading along one segment from its unwrapped start value `heading`: returns the
/// unwrapped heading at the end. The heading is monotone on the segment
/// (checked by [`check_segment`]), so a grid step whose signed angle has the wrong sign
/// wrapped around by 2 pi.
fn unwrap_segment(cx: &Coefficients, cy: &Coefficients, h: f64, sign: f64, heading: f64) -> f64 {
    let tangent = |j: usize| {
        let s = h * j as f64 / GRID_STEPS as f64;
        (derivatives(cx, s)[1], derivatives(cy, s)[1])
    };
    let mut theta = heading;
    let mut prev = tangent(0);
    for j in 1..=GRID_STEPS {
        let next = tangent(j);
        let cross = prev.0 * next.1 - prev.1 * next.0;
        let dot = prev.0 * next.0 + prev.1 * next.1;
        let mut step = cross.atan2(dot);
        if sign * step < -1e-6 {
            step += sign * TAU;
        }
        theta += step;
        prev = next;
    }
    theta
}

impl Reference for PathSpline {
    /// t is clamped to [t_0, t_{n-1}].
    #[inline]
    fn sample(&self, t: f64) -> RefSample {
        let (first, last) = (self.times[0], self.times[self.times.len() - 1]);
        let t = t.clamp(first, last);
        let i = self
            .times
            .partition_point(|&tk| tk <= t)
            .saturating_sub(1)
            .min(self.segments.len() - 1);
        let seg = &self.segments[i];
        let s = t - self.times[i];
        let [x, x1, x2, x3] = derivatives(&seg.x, s);
        let [y, y1, y2, y3] = derivatives(&seg.y, s);
        let raw = y1.atan2(x1);
        let theta = raw + TAU * ((seg.heading - raw) / TAU).round();
        let speed2 = x1 * x1 + y1 * y1;
        let speed = speed2.sqrt();
        let turn = x1 * y2 - y1 * x2;
        let turn_dot = x1 * y3 - y1 * x3;
        let along = x1 * x2 + y1 * y2;
        RefSample {
            q: Vector3::new(x, y, theta),
            v: Vector2::new(speed, turn / speed2),
            v_dot: Vector2::new(
                along / speed,
                (turn_dot * speed2 - 2.0 * turn * along) / (speed2 * speed2),
            ),
        }
    }

    /// t_{n-1}.
    fn horizon(&self) -> f64 {
        self.times[self.times.len() - 1]
    }
}
