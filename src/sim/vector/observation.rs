//! The tracking observation of a vector environment's robot (and of `TrackingEnv`, which
//! calls it from Python): one computation for both.

use crate::fastmath;
use crate::reference::RefSample;

/// The tracking observation of a measured state against a reference sample, written into
/// `out` (length N + 4): the position error q_d - q rotated by -theta_d (along and across the
/// reference's heading) \[m\], the heading error theta_d - theta wrapped to (-pi, pi] (the
/// error itself inside the interval; see [`fastmath::wrap_angle`]) \[rad\], for the car the steering error phi_d - phi
/// \[rad\], then the measured v and the reference's v_d. Returns the position error's norm
/// \[m\].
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
    observe(q, v, reference, fastmath::sin_cos(reference.q[2]), out)
}

/// [`tracking_observation`] with the sine and cosine of the reference's heading given (a
/// batch whose copies share a time computes them once).
#[inline]
pub(crate) fn observe<const N: usize>(
    q: &[f64],
    v: &[f64],
    reference: &RefSample<N>,
    (s, c): (f64, f64),
    out: &mut [f64],
) -> f64 {
    assert_eq!(out.len(), N + 4, "an observation of N + 4 numbers");
    let qd = &reference.q;
    let (dx, dy) = (qd[0] - q[0], qd[1] - q[1]);
    out[0] = c * dx + s * dy;
    out[1] = -s * dx + c * dy;
    out[2] = fastmath::wrap_angle(qd[2] - q[2]);
    for i in 3..N {
        out[i] = qd[i] - q[i];
    }
    out[N] = v[0];
    out[N + 1] = v[1];
    out[N + 2] = reference.v[0];
    out[N + 3] = reference.v[1];
    (out[0] * out[0] + out[1] * out[1]).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_observation_is_written_out() {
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
        for (q, qd) in qs.iter().zip(&qds) {
            let reference = RefSample::<3> {
                q: (*qd).into(),
                v: nalgebra::Vector2::new(0.5, 0.25),
                v_dot: nalgebra::Vector2::zeros(),
            };
            let mut out = [0.0; 7];
            let p = tracking_observation(q, &[0.1, 0.2], &reference, &mut out);
            // an independent statement of the same numbers (the standard library's trig)
            let (dx, dy) = (qd[0] - q[0], qd[1] - q[1]);
            let (s, c) = qd[2].sin_cos();
            assert!((out[0] - (c * dx + s * dy)).abs() < 1e-12);
            assert!((out[1] - (-s * dx + c * dy)).abs() < 1e-12);
            let h = qd[2] - q[2];
            assert!((out[2] - h.sin().atan2(h.cos())).abs() < 1e-9);
            assert!((p - out[0].hypot(out[1])).abs() < 1e-12);
            assert_eq!(&out[3..], &[0.1, 0.2, 0.5, 0.25]);
        }
        let mut car = [0.0; 8];
        let reference = RefSample::<4> {
            q: nalgebra::Vector4::new(0.0, 0.0, 0.0, 0.3),
            v: nalgebra::Vector2::new(1.0, 0.0),
            v_dot: nalgebra::Vector2::zeros(),
        };
        tracking_observation(&[0.0, 0.0, 0.0, 0.1], &[0.0, 0.0], &reference, &mut car);
        assert_eq!(car[3], 0.3 - 0.1, "the steering error");
    }
}
