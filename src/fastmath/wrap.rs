//! An angle taken to (-pi, pi] without a call to atan2: whole turns taken off in three parts
//! (the Cody-Waite reduction of [`super::sin_cos`], by 2 pi instead of pi / 2).

use std::f64::consts::{FRAC_1_PI, PI, TAU};

use super::{PIO2_1, PIO2_2, PIO2_3, ROUNDER};

/// Beyond this |x| [`wrap_angle`] defers to atan2(sin x, cos x): below it the turns k are
/// under 2^19 and k times each part of 2 pi is exact.
const FAST_WRAP_LIMIT: f64 = 524_288.0 * TAU;

/// x - 2 pi k, 2 pi in three parts (4 times those of pi / 2; exact products for |k| < 2^20).
#[inline(always)]
fn minus_turns(x: f64, k: f64) -> f64 {
    ((x - k * (4.0 * PIO2_1)) - k * (4.0 * PIO2_2)) - k * (4.0 * PIO2_3)
}

/// `x` taken to (-pi, pi]: `x` itself inside the interval; else `x` less its nearest whole
/// number of turns (within 5e-16 of the exact reduction) for |x| < 3.3e6, and atan2(sin x,
/// cos x) (the standard library's, whose argument reduction is exact) beyond. An angle within
/// a rounding of -pi is taken to pi. NaN for a non-finite `x`.
#[inline]
pub fn wrap_angle(x: f64) -> f64 {
    if -PI < x && x <= PI {
        return x;
    }
    if x.is_nan() || x.abs() >= FAST_WRAP_LIMIT {
        let w = x.sin().atan2(x.cos());
        return if w <= -PI { w + TAU } else { w };
    }
    // the nearest whole number of turns (0.5 / pi is 1 / (2 pi) scaled exactly)
    let k = (x * (0.5 * FRAC_1_PI) + ROUNDER) - ROUNDER;
    let r = minus_turns(x, k);
    // the product's rounding can pick the turn one off near an odd multiple of pi
    let r = if r > PI {
        minus_turns(x, k + 1.0)
    } else if r <= -PI {
        minus_turns(x, k - 1.0)
    } else {
        return r;
    };
    if -PI < r && r <= PI {
        r
    } else {
        PI
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance between two angles, modulo whole turns.
    fn apart(a: f64, b: f64) -> f64 {
        let d = (a - b).rem_euclid(TAU);
        d.min(TAU - d)
    }

    #[test]
    fn the_wrap_is_exact_inside_and_lands_in_the_half_open_interval() {
        let just_above_minus_pi = f64::from_bits((-PI).to_bits() - 1);
        for a in [0.0, 1e-300, -3.0, 3.1, PI, just_above_minus_pi, 2.5] {
            assert_eq!(wrap_angle(a), a, "{a} is inside");
        }
        assert_eq!(wrap_angle(-PI), PI);
        for k in -5000..=5000 {
            let turns = TAU * f64::from(k);
            // about odd multiples of pi too, where a rounded turn could land past pi
            for a in [-3.0, -1.0, 0.3, 2.9, PI, -PI, PI - 1e-15, -PI + 1e-15] {
                let b = a + turns;
                let w = wrap_angle(b);
                assert!(w > -PI && w <= PI, "{b} -> {w}");
                if b > -PI && b <= PI {
                    assert_eq!(w, b);
                } else {
                    let (s, c) = b.sin_cos();
                    assert!(apart(w, s.atan2(c)) < 1e-15, "{b} -> {w}");
                }
            }
        }
        // every representable neighbour of odd multiples of pi lands inside
        for k in [1.0, 3.0, -5.0, 1001.0, -99_999.0, 1_000_001.0] {
            let centre = k * PI;
            let mut x = centre;
            for _ in 0..64 {
                x = f64::from_bits(x.to_bits() + 1);
                let w = wrap_angle(x);
                assert!(w > -PI && w <= PI, "{x} -> {w}");
                assert!(apart(w, PI) < 1e-9 * k.abs().max(1.0), "{x} -> {w}");
            }
        }
    }

    #[test]
    fn large_angles_keep_their_accuracy() {
        // against the standard library's exact argument reduction, up to the limit and past it
        let mut x = 4.0f64;
        while x < 1e9 {
            for b in [x, -x, x + 0.123, -(x * 1.7)] {
                let (s, c) = b.sin_cos();
                let w = wrap_angle(b);
                assert!(w > -PI && w <= PI, "{b} -> {w}");
                assert!(
                    apart(w, s.atan2(c)) < 1e-15,
                    "{b} -> {w}: {}",
                    apart(w, s.atan2(c))
                );
            }
            x *= 1.37;
        }
        for b in [FAST_WRAP_LIMIT, -FAST_WRAP_LIMIT, 1e300, -1e300, f64::MAX] {
            let w = wrap_angle(b);
            assert!(w > -PI && w <= PI, "{b} -> {w}");
        }
        assert!(wrap_angle(f64::NAN).is_nan());
        assert!(wrap_angle(f64::INFINITY).is_nan() && wrap_angle(f64::NEG_INFINITY).is_nan());
    }
}
