//! A constant-speed arc from an arbitrary start pose: the general constant-input reference
//! v_d = [v, w], of which the paper's circle is one case.

use nalgebra::{Vector2, Vector3};

use super::{RefSample, Reference, Requirement};
use crate::error::{Error, Result};
use crate::fastmath;
use crate::validate;

/// An arc travelled at constant speed `speed` = v (m/s) and constant yaw rate `rate` = w
/// (rad/s) from the start pose (x0, y0, theta0):
///
/// ```text
/// theta_d = theta0 + w t
/// x_d     = x0 + (v / w) (sin theta_d - sin theta0)
/// y_d     = y0 - (v / w) (cos theta_d - cos theta0)
/// v_d     = [v, w],  v_d' = 0
/// ```
///
/// The position is evaluated in the equivalent form
/// x_d = x0 + v t sinc(w t / 2) cos(theta0 + w t / 2) (and sin for y_d), which has no
/// cancellation when the radius v / w is large.
///
/// In chained form u1d = w, which Assumption 3 requires to be non-zero; the constructor
/// rejects w = 0 (a straight line).
///
/// ```
/// use nhtrack::reference::{Arc, Reference};
/// let arc = Arc::new(0.0, -2.0, 0.0, 2.0, 1.0).unwrap();
/// let s = arc.sample(std::f64::consts::FRAC_PI_2);
/// assert!((s.q[0] - 2.0).abs() < 1e-12 && s.q[1].abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    x0: f64,
    y0: f64,
    theta0: f64,
    speed: f64,
    rate: f64,
}

impl Arc {
    /// Validated constructor: every argument finite, `rate` non-zero (u1d = rate must not
    /// vanish, Assumption 3). `speed` may be any finite number (negative drives backwards,
    /// 0 turns on the spot).
    pub fn new(x0: f64, y0: f64, theta0: f64, speed: f64, rate: f64) -> Result<Self> {
        Self::with_requirement(x0, y0, theta0, speed, rate, Requirement::TurnRate)
    }

    /// As [`Arc::new`] for a chart's [`Requirement`]: with `ForwardSpeed` (the path chart) the
    /// rate may be 0 (a straight line) and the speed must be > 0.
    ///
    /// # Errors
    ///
    /// Errors naming `x0`, `y0`, `theta0`, `speed` or `rate`.
    pub fn with_requirement(
        x0: f64,
        y0: f64,
        theta0: f64,
        speed: f64,
        rate: f64,
        requirement: Requirement,
    ) -> Result<Self> {
        validate::finite("x0", x0)?;
        validate::finite("y0", y0)?;
        validate::finite("theta0", theta0)?;
        validate::finite("speed", speed)?;
        validate::finite("rate", rate)?;
        if requirement == Requirement::ForwardSpeed {
            validate::positive("speed", speed)?;
        } else if rate == 0.0 {
            return Err(Error::Invalid {
                field: "rate".into(),
                reason: "must be non-zero: u1d = rate would vanish (Assumption 3)".into(),
            });
        }
        Ok(Self {
            x0,
            y0,
            theta0,
            speed,
            rate,
        })
    }

    /// The start pose [x0, y0, theta0].
    pub fn start(&self) -> Vector3<f64> {
        Vector3::new(self.x0, self.y0, self.theta0)
    }

    /// Speed along the heading v (m/s).
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Yaw rate w (rad/s).
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// Signed radius v / w (m) (positive when turning left while driving forwards).
    pub fn radius(&self) -> f64 {
        self.speed / self.rate
    }
}

/// sin(z) / z, 1 at z = 0 (sin(z) / z is accurate to a few ulp for every other z).
#[inline]
pub(crate) fn sinc(z: f64) -> f64 {
    if z == 0.0 {
        1.0
    } else {
        fastmath::sin_cos(z).0 / z
    }
}

impl Reference for Arc {
    #[inline]
    fn sample(&self, t: f64) -> RefSample {
        let half = 0.5 * self.rate * t;
        // chord length v t sinc(w t / 2) along the mean heading theta0 + w t / 2:
        // sin(theta) - sin(theta0) = 2 cos(theta0 + w t/2) sin(w t/2), likewise for cos
        let chord = self.speed * t * sinc(half);
        let (sm, cm) = fastmath::sin_cos(self.theta0 + half);
        RefSample {
            q: Vector3::new(
                self.x0 + chord * cm,
                self.y0 + chord * sm,
                self.theta0 + self.rate * t,
            ),
            v: Vector2::new(self.speed, self.rate),
            v_dot: Vector2::zeros(),
        }
    }
}
