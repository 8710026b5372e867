//! The circle reference ([`Circle`]) of `L` robots, one per lane: its samples at one time for
//! every lane, with [`Circle`]'s own operations in the same order on [`Lanes`], so lane i is
//! that robot's circle bit for bit.

use crate::fastmath::lanes::Lanes;
use crate::reference::Circle;

type V<const L: usize> = Lanes<L>;

/// The circles of `L` robots.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LaneCircle<const L: usize> {
    radius: V<L>,
    rate: V<L>,
}

/// The circle in the chained form at one time (as [`crate::reference::ChainedRef`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct LaneChained<const L: usize> {
    pub x: [V<L>; 3],
    pub x_dot: [V<L>; 3],
    pub u: [V<L>; 2],
    pub u_dot: [V<L>; 2],
}

impl<const L: usize> LaneCircle<L> {
    /// Lane i the i-th circle.
    pub(crate) fn new(circles: [&Circle; L]) -> Self {
        Self {
            radius: Lanes::from_fn(|i| circles[i].radius()),
            rate: Lanes::from_fn(|i| circles[i].rate()),
        }
    }

    /// The reference configuration q_d(t) ([`crate::reference::Reference::sample`]'s `q`).
    #[inline(always)]
    pub(crate) fn position(&self, t: f64) -> [V<L>; 3] {
        let angle = self.rate * t;
        let (s, c) = angle.sin_cos();
        [self.radius * s, -self.radius * c, angle]
    }

    /// The chained reference at `t` ([`crate::reference::ChainedReference::chained`]'s closed
    /// form: X_d = [w t, r, 0], X_d' = [w, 0, 0], u_d = [w, 0], u_d' = 0).
    #[inline(always)]
    pub(crate) fn chained(&self, t: f64) -> LaneChained<L> {
        let zero = Lanes::splat(0.0);
        LaneChained {
            x: [self.rate * t, self.radius, zero],
            x_dot: [self.rate, zero, zero],
            u: [self.rate, zero],
            u_dot: [zero, zero],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::Reference;

    #[test]
    #[allow(clippy::needless_range_loop)] // one index over five arrays
    fn each_lane_is_its_circle_bit_for_bit() {
        let circles = [
            Circle::new(2.0, 1.0).unwrap(),
            Circle::new(0.7, -0.3).unwrap(),
            Circle::new(5.5, 2.25).unwrap(),
            Circle::new(1e3, 1e-3).unwrap(),
        ];
        let lanes = LaneCircle::<4>::new(std::array::from_fn(|i| &circles[i]));
        for k in 0..2000 {
            let t = k as f64 * 0.0137 + if k > 1000 { 1e5 } else { 0.0 };
            let (q, r) = (lanes.position(t), lanes.chained(t));
            for (i, c) in circles.iter().enumerate() {
                let (s, ch) = (Reference::sample(c, t), Reference::chained(c, t));
                for j in 0..3 {
                    assert_eq!(
                        q[j].0[i].to_bits(),
                        s.q[j].to_bits(),
                        "q[{j}] lane {i} t {t}"
                    );
                    assert_eq!(r.x[j].0[i].to_bits(), ch.x[j].to_bits());
                    assert_eq!(r.x_dot[j].0[i].to_bits(), ch.x_dot[j].to_bits());
                }
                for j in 0..2 {
                    assert_eq!(r.u[j].0[i].to_bits(), ch.u[j].to_bits());
                    assert_eq!(r.u_dot[j].0[i].to_bits(), ch.u_dot[j].to_bits());
                }
            }
        }
    }
}
