//! A branch-free exp for the RBF activations (10), written so that a loop over nodes
//! vectorises (no libm call, no data-dependent branches). Accurate to about 1 ulp on
//! [-708.39, 709.436]; below that it returns 0 (the true value is under 2.3e-308), above it
//! +inf (its power-of-two scale would overflow; the true value is above 1.27e308 there, and
//! overflows past 709.78); NaN propagates. The RBF activations only take arguments <= 0.

pub mod lanes;
mod wrap;

pub use wrap::wrap_angle;
#[cfg(target_arch = "x86_64")]
pub(crate) mod simd;

pub(crate) const LOG2E: f64 = std::f64::consts::LOG2_E;
#[allow(clippy::excessive_precision)]
/// ln 2 split so that n * LN2_HI is exact for |n| < 2^11 (Cody-Waite).
pub(crate) const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
#[allow(clippy::excessive_precision)]
pub(crate) const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
/// 1.5 * 2^52: adding it rounds a double in (-2^51, 2^51) to an integer held in the low bits.
pub(crate) const ROUNDER: f64 = 6_755_399_441_055_744.0;
pub(crate) const MIN_ARG: f64 = -708.39;
/// The largest argument whose reduction has n <= 1023 (x log2(e) < 1023.5).
pub(crate) const MAX_ARG: f64 = 709.436;

/// e^x.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    // no clamp on the way in: every x outside [MIN_ARG, MAX_ARG] (and NaN) has its result
    // replaced below, so the reduction only needs to be right inside the range, and a clamp
    // would only lengthen the dependency chain
    let k = x * LOG2E + ROUNDER;
    let n = k - ROUNDER;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    // e^r on |r| <= ln2 / 2 by its Taylor polynomial to degree 13, evaluated by Estrin's
    // scheme (a short dependency chain: the evaluation is latency-bound, not flop-bound)
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let a01 = 1.0 + r;
    let a23 = 0.5 + r * (1.0 / 6.0);
    let a45 = 1.0 / 24.0 + r * (1.0 / 120.0);
    let a67 = 1.0 / 720.0 + r * (1.0 / 5_040.0);
    let a89 = 1.0 / 40_320.0 + r * (1.0 / 362_880.0);
    let a1011 = 1.0 / 3_628_800.0 + r * (1.0 / 39_916_800.0);
    let a1213 = 1.0 / 479_001_600.0 + r * (1.0 / 6_227_020_800.0);
    let b03 = a01 + r2 * a23;
    let b47 = a45 + r2 * a67;
    let b811 = a89 + r2 * a1011;
    let c07 = b03 + r4 * b47;
    let c813 = b811 + r4 * a1213;
    let p = c07 + r8 * c813;
    let ni = (k.to_bits() as i64).wrapping_sub(ROUNDER.to_bits() as i64);
    let scale = f64::from_bits((ni.wrapping_add(1023) << 52) as u64);
    let y = p * scale;
    let y = if x < MIN_ARG { 0.0 } else { y };
    let y = if x > MAX_ARG { f64::INFINITY } else { y };
    if x.is_nan() {
        x
    } else {
        y
    }
}

/// The largest of four lane maxima (pairwise, so a NaN lane loses every comparison).
#[inline(always)]
pub(crate) fn max_of_lanes(max: [f64; 4]) -> f64 {
    let m01 = if max[1] > max[0] { max[1] } else { max[0] };
    let m23 = if max[3] > max[2] { max[3] } else { max[2] };
    if m23 > m01 {
        m23
    } else {
        m01
    }
}

#[cfg(test)]
mod tests {
    use super::exp;

    #[test]
    fn matches_std_exp_to_two_ulp() {
        let mut worst = 0.0f64;
        let n = 2_000_000;
        for i in 0..=n {
            let x = -708.0 + (709.0 + 708.0) * i as f64 / n as f64;
            let (a, b) = (exp(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        for i in 0..=n {
            let x = -1.0 + 2.0 * i as f64 / n as f64;
            let (a, b) = (exp(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 4.5e-16, "max relative error {worst:e}");
    }

    /// Accurate up to the top of the range; above it +inf, as documented.
    #[test]
    fn top_of_the_range() {
        for i in 0..=10_000 {
            let x = 709.0 + (super::MAX_ARG - 709.0) * i as f64 / 10_000.0;
            let (a, b) = (exp(x), x.exp());
            assert!(((a - b) / b).abs() < 4.5e-16, "exp({x}) = {a:e}, std {b:e}");
        }
        assert_eq!(exp(709.437), f64::INFINITY);
    }

    #[test]
    fn edges() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(800.0), f64::INFINITY);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        assert!((exp(1.0) - std::f64::consts::E).abs() < 1e-15);
    }
}

// fdlibm's split of pi/2 (__ieee754_rem_pio2): n * PIO2_1 and n * PIO2_2 are exact for
// |n| < 2^20, so the reduction below is accurate for |x| up to about 1e6.
#[allow(clippy::excessive_precision)]
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
#[allow(clippy::excessive_precision)]
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
#[allow(clippy::excessive_precision)]
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
/// Beyond this |x| the fast reduction loses accuracy and `sin_cos` defers to the standard one.
const FAST_TRIG_LIMIT: f64 = 1.0e5;

/// sin and cos of x in one call, about 1 ulp for |x| <= 1e5 (Cody-Waite reduction by pi/2 and
/// fdlibm's kernel polynomials); larger arguments use `f64::sin_cos`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if needs_std_trig(x) {
        return x.sin_cos();
    }
    sin_cos_reduced(x)
}

/// Whether [`sin_cos`] defers to `f64::sin_cos` for `x` (NaN, or |x| beyond the fast range).
#[inline(always)]
pub(crate) fn needs_std_trig(x: f64) -> bool {
    x.is_nan() || x.abs() > FAST_TRIG_LIMIT
}

/// [`sin_cos`] of an `x` that does not need the standard one: the reduction by pi/2, the
/// kernels, and the quadrant's swap and signs as selects (no branch, so a loop over many `x`
/// vectorises; see [`crate::fastmath::lanes`]).
#[inline(always)]
pub(crate) fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let k = x * INV_PIO2 + ROUNDER;
    let n = k - ROUNDER;
    // three-part Cody-Waite reduction: exact products for |n| < 2^20
    let r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
    let quadrant = (k.to_bits() as i64).wrapping_sub(ROUNDER.to_bits() as i64) & 3;
    let (s, c) = (kernel_sin(r), kernel_cos(r));
    // quadrant 0: (s, c), 1: (c, -s), 2: (-s, -c), 3: (-c, s)
    let (a, b) = if quadrant & 1 != 0 { (c, s) } else { (s, c) };
    let sin = if quadrant & 2 != 0 { -a } else { a };
    let cos = if (quadrant + 1) & 2 != 0 { -b } else { b };
    (sin, cos)
}

/// sin on [-pi/4, pi/4] (fdlibm __kernel_sin coefficients).
#[inline(always)]
#[allow(clippy::excessive_precision)]
fn kernel_sin(x: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    // S1 + z S2 + ... + z^5 S6 by Estrin's scheme (shorter dependency chain than Horner)
    let z = x * x;
    let z2 = z * z;
    let v = z * x;
    let a = S1 + z * S2;
    let b = S3 + z * S4;
    let c = S5 + z * S6;
    let p = (a + z2 * b) + (z2 * z2) * c;
    x + v * p
}

/// cos on [-pi/4, pi/4] (fdlibm __kernel_cos coefficients, with its split of 1 - z/2).
#[inline(always)]
#[allow(clippy::excessive_precision)]
fn kernel_cos(x: f64) -> f64 {
    const C1: f64 = 4.166_666_666_666_660_190_37e-02;
    const C2: f64 = -1.388_888_888_887_410_957_49e-03;
    const C3: f64 = 2.480_158_728_947_672_941_78e-05;
    const C4: f64 = -2.755_731_435_139_066_330_35e-07;
    const C5: f64 = 2.087_572_321_298_174_827_90e-09;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = x * x;
    let z2 = z * z;
    let a = C1 + z * C2;
    let b = C3 + z * C4;
    let c = C5 + z * C6;
    let r = z * ((a + z2 * b) + (z2 * z2) * c);
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + z * r)
}

#[cfg(test)]
mod trig_tests {
    use super::sin_cos;

    #[test]
    fn matches_std_sin_cos() {
        let mut worst = 0.0f64;
        let n = 2_000_000;
        for i in 0..=n {
            let x = -1.0e4 + 2.0e4 * i as f64 / n as f64;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        for i in 0..=n {
            let x = -7.0 + 14.0 * i as f64 / n as f64;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 3.0e-16, "max abs error {worst:e}");
        let (s, c) = sin_cos(1e7);
        assert_eq!((s, c), 1e7f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert!(sin_cos(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }
}
