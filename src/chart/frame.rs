//! A fixed frame for the world chart: its origin and heading, taken from the reference.

use nalgebra::Vector3;

use super::{world_point, ChartPoint};
use crate::chained::unicycle::HeadingTrig;
use crate::error::Result;
use crate::fastmath;
use crate::plant::Measurement;
use crate::reference::{ChainedRef, RefSample};
use crate::validate;

/// A planar frame: origin (x, y) and heading, in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    origin: [f64; 2],
    heading: f64,
    sin: f64,
    cos: f64,
}

impl Frame {
    /// The frame at `origin` turned by `heading` \[rad\].
    ///
    /// # Errors
    ///
    /// [`crate::Error::NonFinite`] naming `frame`.
    pub fn new(origin: [f64; 2], heading: f64) -> Result<Self> {
        validate::all_finite("frame", &[origin[0], origin[1], heading])?;
        let (sin, cos) = fastmath::sin_cos(heading);
        Ok(Self {
            origin,
            heading,
            sin,
            cos,
        })
    }

    /// [x, y, heading] of the frame.
    pub fn pose(&self) -> [f64; 3] {
        [self.origin[0], self.origin[1], self.heading]
    }

    /// Whether this is the world frame itself.
    pub fn is_identity(&self) -> bool {
        self.origin == [0.0, 0.0] && self.heading == 0.0
    }

    /// The reference sample `s` in chained form in this frame.
    #[inline]
    pub fn chained(&self, mut s: RefSample) -> ChainedRef {
        s.q = self.to_local(&s.q);
        ChainedRef::from_sample(&s, HeadingTrig::of(s.q[2]))
    }

    /// The measurement `m` in the world chart of this frame.
    #[inline]
    pub fn point(&self, m: &Measurement) -> ChartPoint {
        let local = Measurement {
            q: self.to_local(&m.q),
            v: m.v,
        };
        world_point(&local, HeadingTrig::of(local.q[2]))
    }

    /// A world configuration [x, y, theta] in this frame.
    #[inline(always)]
    pub fn to_local(&self, q: &Vector3<f64>) -> Vector3<f64> {
        let (dx, dy) = (q[0] - self.origin[0], q[1] - self.origin[1]);
        Vector3::new(
            self.cos * dx + self.sin * dy,
            -self.sin * dx + self.cos * dy,
            q[2] - self.heading,
        )
    }
}
