//! Headings as sensors report them: wrapped to (-pi, pi] (odometry, a yaw from a quaternion).
//! The chained form holds the heading itself (x1 = theta for the unicycle), so a wrap from pi to
//! -pi would read as a jump of 2 pi; lifting each reading to the branch nearest the previous one
//! keeps the heading continuous.

use std::f64::consts::TAU;

/// The lifted heading of the previous reading, if any.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeadingLift {
    previous: Option<f64>,
}

impl HeadingLift {
    /// `theta + 2 pi k` for the integer k that brings it nearest `near`. When `theta` is already
    /// within pi of `near` this is `theta` itself, bit for bit.
    #[inline]
    pub fn nearest(theta: f64, near: f64) -> f64 {
        let k = ((near - theta) / TAU).round();
        if k == 0.0 {
            theta
        } else {
            theta + TAU * k
        }
    }

    /// Lift `theta` to the branch nearest the previous reading (`theta` itself before any).
    #[inline]
    pub fn lift(&self, theta: f64) -> f64 {
        match self.previous {
            Some(p) => Self::nearest(theta, p),
            None => theta,
        }
    }

    /// Remember `theta` (already lifted) as the previous reading.
    #[inline]
    pub fn set(&mut self, theta: f64) {
        self.previous = Some(theta);
    }

    /// The previous lifted reading.
    #[inline]
    pub fn previous(&self) -> Option<f64> {
        self.previous
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn a_wrapped_heading_is_lifted_to_the_nearest_branch() {
        // a heading turning steadily through several wraps, reported wrapped
        let mut lift = HeadingLift::default();
        for k in 0..2000 {
            let truth = -3.0 + 0.01 * k as f64; // -3 .. 17 rad
            let wrapped = (truth + PI).rem_euclid(TAU) - PI;
            let lifted = if k == 0 {
                HeadingLift::nearest(wrapped, 0.0)
            } else {
                lift.lift(wrapped)
            };
            assert!(
                (lifted - truth).abs() < 1e-9,
                "k = {k}: {lifted} vs {truth}"
            );
            lift.set(lifted);
        }
        // within pi of the previous value nothing changes, bit for bit
        assert_eq!(HeadingLift::nearest(0.3, 0.1), 0.3);
        assert_eq!(HeadingLift::nearest(-3.1, 3.1), -3.1 + TAU);
    }
}
