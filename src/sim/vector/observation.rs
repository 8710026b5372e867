//! The tracking observation of a vector environment's robot, written once for one robot and
//! for [`Lanes`] of them: lane i of [`pose_error`] on lanes is [`tracking_observation`]'s pose
//! error of robot i, bit for bit (the same IEEE operations in the same order).

use std::f64::consts::{PI, TAU};

use crate::fastmath::lanes::Lanes;
use crate::reference::RefSample;

/// The pose error of q = [x, y, theta] against the reference's q_d: the position error
/// q_d - q rotated by -theta_d (along and across the reference's heading) \[m\], and the
/// heading error theta_d - theta wrapped to (-pi, pi] \[rad\] ([`wrap`]).
#[inline(always)]
pub(crate) fn pose_error<const L: usize>(q: [Lanes<L>; 3], qd: [Lanes<L>; 3]) -> [Lanes<L>; 3] {
    let (dx, dy) = (qd[0] - q[0], qd[1] - q[1]);
    let (s, c) = qd[2].sin_cos();
    [c * dx + s * dy, -s * dx + c * dy, wrap(qd[2] - q[2])]
}

/// An angle taken to (-pi, pi] by a whole number of turns: exact (the angle itself) inside the
/// interval, NaN for a non-finite angle.
#[inline(always)]
pub(crate) fn wrap<const L: usize>(a: Lanes<L>) -> Lanes<L> {
    let turns = ((a - PI) / TAU).map(f64::ceil);
    a - TAU * turns
}

/// The position error's norm from an observation's first two entries.
#[inline(always)]
pub(crate) fn position_of<const L: usize>(along: Lanes<L>, across: Lanes<L>) -> Lanes<L> {
    (along * along + across * across).map(f64::sqrt)
}

/// The tracking observation of a measured state against a reference sample, written into
/// `out` (length N + 4): the pose error ([x, y, theta]'s error along and across the
/// reference's heading \[m\], and the heading error wrapped to (-pi, pi] \[rad\]), for the car
/// the steering error phi_d - phi \[rad\], then the measured v and the reference's v_d.
/// Returns the position error's norm \[m\].
///
/// # Panics
///
/// When `out` is not N + 4 long.
pub fn tracking_observation<const N: usize>(
    q: &[f64],
    v: &[f64],
    reference: &RefSample<N>,
    out: &mut [f64],
) -> f64 {
    assert_eq!(out.len(), N + 4, "an observation of N + 4 numbers");
    let qd = &reference.q;
    let one = |x: f64| Lanes([x]);
    let e = pose_error(
        [one(q[0]), one(q[1]), one(q[2])],
        [one(qd[0]), one(qd[1]), one(qd[2])],
    );
    for (o, ei) in out.iter_mut().zip(e) {
        *o = ei.0[0];
    }
    for i in 3..N {
        out[i] = qd[i] - q[i];
    }
    out[N] = v[0];
    out[N + 1] = v[1];
    out[N + 2] = reference.v[0];
    out[N + 3] = reference.v[1];
    position_of(e[0], e[1]).0[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wrap_is_exact_inside_and_lands_in_the_half_open_interval() {
        for a in [0.0, 1e-300, -3.0, 3.1, PI, -PI + 1e-15, 2.5] {
            assert_eq!(wrap(Lanes([a])).0[0], a, "{a} is inside");
        }
        assert_eq!(wrap(Lanes([-PI])).0[0], PI);
        for k in -50..=50 {
            for a in [-3.0, -1.0, 0.3, 2.9] {
                let w = wrap(Lanes([a + TAU * f64::from(k)])).0[0];
                assert!(
                    w > -PI && w <= PI && (w - a).abs() < 1e-12,
                    "{a} + {k} turns -> {w}"
                );
                // the old definition, atan2(sin, cos), agrees to rounding
                let b = a + TAU * f64::from(k);
                assert!((w - b.sin().atan2(b.cos())).abs() < 1e-12);
            }
        }
        assert!(wrap(Lanes([f64::NAN, f64::INFINITY]))
            .0
            .iter()
            .all(|x| x.is_nan()));
    }

    #[test]
    fn lanes_give_each_robot_its_own_observation() {
        let qs = [
            [1.0, 2.0, 0.3],
            [-4.0, 0.5, 7.0],
            [0.0, 0.0, -9.5],
            [3.0, -1.0, 3.1],
        ];
        let qds = [
            [1.5, 1.0, 0.1],
            [2.0, 2.0, -2.0],
            [0.1, -0.2, 1e5 + 0.5],
            [3.0, -1.0, -3.13],
        ];
        let lane = |m: &[[f64; 3]; 4], j: usize| Lanes::<4>::from_fn(|i| m[i][j]);
        let e = pose_error(
            [0, 1, 2].map(|j| lane(&qs, j)),
            [0, 1, 2].map(|j| lane(&qds, j)),
        );
        let p = position_of(e[0], e[1]);
        for i in 0..4 {
            let reference = RefSample::<3> {
                q: qds[i].into(),
                v: nalgebra::Vector2::new(0.5, 0.25),
                v_dot: nalgebra::Vector2::zeros(),
            };
            let mut out = [0.0; 7];
            let pi = tracking_observation(&qs[i], &[0.1, 0.2], &reference, &mut out);
            assert_eq!([e[0].0[i], e[1].0[i], e[2].0[i]], [out[0], out[1], out[2]]);
            assert_eq!(p.0[i].to_bits(), pi.to_bits());
            // an independent statement of the same numbers
            let (dx, dy) = (qds[i][0] - qs[i][0], qds[i][1] - qs[i][1]);
            let (s, c) = qds[i][2].sin_cos();
            assert!((out[0] - (c * dx + s * dy)).abs() < 1e-12);
            assert!((out[1] - (-s * dx + c * dy)).abs() < 1e-12);
            let h = qds[i][2] - qs[i][2];
            assert!((out[2] - h.sin().atan2(h.cos())).abs() < 1e-9);
            assert!((pi - out[0].hypot(out[1])).abs() < 1e-12);
            assert_eq!(&out[3..], &[0.1, 0.2, 0.5, 0.25]);
        }
    }
}
