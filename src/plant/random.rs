//! Seeded, stateless pseudo-random numbers: each value is a pure function of (seed, stream,
//! index), so noise is reproducible, independent of threads and of the order of evaluation,
//! and identical in every RK4 stage that falls in the same sample interval.

/// SplitMix64's finaliser: a well-mixed 64-bit hash.
#[inline]
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform in [0, 1) for (seed, stream, index).
#[inline]
pub fn uniform(seed: u64, stream: u64, index: u64) -> f64 {
    let h = mix(mix(mix(seed) ^ stream.wrapping_mul(0xD6E8_FEB8_6659_FD93)) ^ index);
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Standard normal for (seed, stream, index) (Box-Muller on two uniforms).
#[inline]
pub fn normal(seed: u64, stream: u64, index: u64) -> f64 {
    let u1 = uniform(seed, stream, 2 * index);
    let u2 = uniform(seed, stream, 2 * index + 1);
    let r = (-2.0 * (1.0 - u1).ln()).sqrt();
    r * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_and_normal_moments() {
        let n = 200_000u64;
        let (mut s, mut s2, mut m) = (0.0, 0.0, 0.0);
        for k in 0..n {
            let u = uniform(7, 1, k);
            assert!((0.0..1.0).contains(&u));
            m += u;
            let z = normal(7, 2, k);
            s += z;
            s2 += z * z;
        }
        let n = n as f64;
        assert!((m / n - 0.5).abs() < 0.005);
        assert!((s / n).abs() < 0.01);
        assert!((s2 / n - 1.0).abs() < 0.01);
        assert_ne!(uniform(1, 0, 0), uniform(2, 0, 0));
        assert_ne!(uniform(1, 0, 0), uniform(1, 1, 0));
        assert_eq!(normal(3, 4, 5), normal(3, 4, 5));
    }
}
