//! A branch-free exp for the RBF activations (10), written so that a loop over nodes
//! vectorises (no libm call, no data-dependent branches). Accurate to about 1 ulp on
//! [-708.39, 709.78]; below that it returns 0 (the true value is under 2.3e-308), above it
//! returns +inf; NaN propagates.

const LOG2E: f64 = std::f64::consts::LOG2_E;
/// ln 2 split so that n * LN2_HI is exact for |n| < 2^11 (Cody-Waite).
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
/// 1.5 * 2^52: adding it rounds a double in (-2^51, 2^51) to an integer held in the low bits.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
const MIN_ARG: f64 = -708.39;
const MAX_ARG: f64 = 709.78;

/// e^x.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    let xc = x.clamp(MIN_ARG, MAX_ARG);
    let k = xc * LOG2E + ROUNDER;
    let n = k - ROUNDER;
    let r = (xc - n * LN2_HI) - n * LN2_LO;
    // e^r on |r| <= ln2 / 2 by its Taylor polynomial to degree 13 (Horner)
    let mut p = 1.0 / 6_227_020_800.0;
    p = p * r + 1.0 / 479_001_600.0;
    p = p * r + 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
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
