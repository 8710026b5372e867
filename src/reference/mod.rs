//! Desired trajectories q_d(t) satisfying the nonholonomic constraint (Assumption 1), and their
//! image in chained form: X_d = T1(q_d), u_d = T2^-1(q_d) v_d, (8) and (12).

mod arc;
pub mod car;
mod circle;
mod path;
mod polynomial;
mod profile;
mod road;
mod spline;
pub use arc::Arc;
pub use path::PathSpline;
pub use profile::{Sines, SpeedProfile};
pub use road::{Road, Segment};
pub use spline::Spline;

pub use circle::Circle;

use nalgebra::{SVector, Vector2};

use crate::chained::unicycle::{chained_rate, t1_with, velocity_to_chained, HeadingTrig};
use crate::chart::{world_point, ChartPoint};
use crate::error::Result;
use crate::plant::Measurement;

/// What a chart needs of a reference so that its u1d keeps away from zero (Assumption 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Requirement {
    /// The world chart: u1d = w_d, so the turn rate must keep its sign and never vanish (no
    /// straight stretch, no inflection).
    #[default]
    TurnRate,
    /// The path chart: u1d = 1, and the chart needs forward motion, v_d > 0; straight
    /// stretches and inflections are fine.
    ForwardSpeed,
}

/// The reference in the robot's own coordinates at one instant, for a robot with `N`
/// configuration coordinates (3 for the unicycle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefSample<const N: usize = 3> {
    /// q_d (the unicycle's [x_d, y_d, theta_d])
    pub q: SVector<f64, N>,
    /// v_d = [v1d, v2d] with q_d' = S(q_d) v_d, (8)
    pub v: Vector2<f64>,
    /// v_d'
    pub v_dot: Vector2<f64>,
}

/// The reference in chained form (12): X_d, X_d', u_d, u_d', for a chain of length `N`
/// (3 for the unicycle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainedRef<const N: usize = 3> {
    /// X_d = T1(q_d)
    pub x: SVector<f64, N>,
    /// X_d' from the chained kinematics (12)
    pub x_dot: SVector<f64, N>,
    /// u_d = T2^-1(q_d) v_d
    pub u: Vector2<f64>,
    /// u_d', analytic
    pub u_dot: Vector2<f64>,
}

impl ChainedRef<3> {
    /// Transform a sample into chained form. `trig` holds sin/cos of `s.q[2]`.
    ///
    /// u1d = v2d, u2d = v1d - v2d x2d; u1d' = v2d', u2d' = v1d' - v2d' x2d - v2d x2d' with
    /// x2d' = x3d u1d.
    #[inline]
    pub fn from_sample(s: &RefSample, trig: HeadingTrig) -> Self {
        let x = t1_with(&s.q, trig);
        let u = velocity_to_chained(x[1], &s.v);
        let x_dot = chained_rate(&x, &u);
        let u_dot = Vector2::new(
            s.v_dot[1],
            s.v_dot[0] - s.v_dot[1] * x[1] - s.v[1] * x_dot[1],
        );
        Self { x, x_dot, u, u_dot }
    }
}

/// A desired trajectory for the unicycle.
pub trait Reference {
    /// q_d(t), v_d(t), v_d'(t).
    fn sample(&self, t: f64) -> RefSample;

    /// The last time at which the reference is defined (a tabulated or precomputed reference
    /// ends somewhere); the simulator refuses to run past it. Default: forever.
    fn horizon(&self) -> f64 {
        f64::INFINITY
    }

    /// The chained form X_d, X_d', u_d, u_d' at `t`. The default transforms
    /// [`Reference::sample`]; implementations with a closed-form chained image override it
    /// (the control law needs only this, the log needs `sample`).
    #[inline]
    fn chained(&self, t: f64) -> ChainedRef {
        let s = self.sample(t);
        ChainedRef::from_sample(&s, HeadingTrig::of(s.q[2]))
    }

    /// The measurement `m` at time `t` in this reference's chart (`trig`: sin/cos of the
    /// measured heading): X, u and the input map T2, in the same chart as
    /// [`Reference::chained`]. The default is the paper's world chart in the world frame
    /// ([`crate::chart`] has the others).
    ///
    /// # Errors
    ///
    /// A chart that does not cover the configuration says so (the world chart covers all).
    #[inline(always)]
    fn chart_point(&self, _t: f64, m: &Measurement, trig: HeadingTrig) -> Result<ChartPoint> {
        Ok(world_point(m, trig))
    }

    /// What the chart remembers between evaluations: the path chart's last projection (the
    /// reference time the next one starts from), `None` for a chart that remembers nothing.
    /// Saved with a pickled run, and around an evaluation that must not change the next one.
    fn projection(&self) -> Option<f64> {
        None
    }

    /// Start the chart's next projection from `sigma` (None: search the path, as after a
    /// reset). Default: nothing (a chart that remembers nothing).
    fn set_projection(&self, _sigma: Option<f64>) {}
}

/// A borrowed reference is a reference (so a simulator can run over borrowed parts).
impl<T: Reference + ?Sized> Reference for &T {
    #[inline(always)]
    fn sample(&self, t: f64) -> RefSample {
        (**self).sample(t)
    }

    #[inline(always)]
    fn horizon(&self) -> f64 {
        (**self).horizon()
    }

    #[inline(always)]
    fn chained(&self, t: f64) -> ChainedRef {
        (**self).chained(t)
    }

    #[inline(always)]
    fn chart_point(&self, t: f64, m: &Measurement, trig: HeadingTrig) -> Result<ChartPoint> {
        (**self).chart_point(t, m, trig)
    }

    fn projection(&self) -> Option<f64> {
        (**self).projection()
    }

    fn set_projection(&self, sigma: Option<f64>) {
        (**self).set_projection(sigma)
    }
}

/// A reference as the control pipeline reads it, for a chain of length `N`: q_d(t) and its
/// chained form, the chart the measurement is read in, the horizon and the chart's memory
/// ([`Reference`] has each method's meaning). Every unicycle [`Reference`] is one with N = 3;
/// a robot with another chain length implements it directly.
pub trait ChainedReference<const N: usize> {
    /// q_d(t), v_d(t), v_d'(t).
    fn sample(&self, t: f64) -> RefSample<N>;

    /// The last time at which the reference is defined.
    fn horizon(&self) -> f64;

    /// The chained form X_d, X_d', u_d, u_d' at `t`.
    fn chained(&self, t: f64) -> ChainedRef<N>;

    /// The measurement `m` at time `t` in this reference's chart (`trig`: sin/cos of the
    /// measured heading q\[2\]).
    ///
    /// # Errors
    ///
    /// A chart that does not cover the configuration says so.
    fn chart_point(&self, t: f64, m: &Measurement<N>, trig: HeadingTrig) -> Result<ChartPoint<N>>;

    /// The chart's memory between evaluations (the path chart's last projection).
    fn projection(&self) -> Option<f64>;

    /// Start the chart's next projection from `sigma`.
    fn set_projection(&self, sigma: Option<f64>);
}

impl<R: Reference + ?Sized> ChainedReference<3> for R {
    #[inline(always)]
    fn sample(&self, t: f64) -> RefSample {
        Reference::sample(self, t)
    }

    #[inline(always)]
    fn horizon(&self) -> f64 {
        Reference::horizon(self)
    }

    #[inline(always)]
    fn chained(&self, t: f64) -> ChainedRef {
        Reference::chained(self, t)
    }

    #[inline(always)]
    fn chart_point(&self, t: f64, m: &Measurement, trig: HeadingTrig) -> Result<ChartPoint> {
        Reference::chart_point(self, t, m, trig)
    }

    fn projection(&self) -> Option<f64> {
        Reference::projection(self)
    }

    fn set_projection(&self, sigma: Option<f64>) {
        Reference::set_projection(self, sigma)
    }
}
