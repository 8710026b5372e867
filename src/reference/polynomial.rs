//! Polynomials built from a path segment's derivatives (x' y'' - y' x'', x'^2 + y'^2) and a
//! certified test of where one first stops being positive: its Bernstein coefficients on an
//! interval bound it (the convex hull property), so an interval whose coefficients are all
//! positive holds no root, and one that is unsure is halved.

use super::spline::Coefficients;

/// Coefficients kept: degree <= 8 (a product of two quintics' first derivatives).
const LEN: usize = 9;
/// Halvings before a root is located to within 2^-48 of the segment.
const DEPTH: u32 = 48;

/// c0 + c1 s + ... + c8 s^8.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Poly([f64; LEN]);

impl Poly {
    /// The k-th derivative (k = 1, 2) of a segment's polynomial.
    pub(crate) fn derivative(c: &Coefficients, k: usize) -> Self {
        let mut out = [0.0; LEN];
        for j in 0..c.len() - k {
            let factor: f64 = (j + 1..=j + k).map(|f| f as f64).product();
            out[j] = factor * c[j + k];
        }
        Self(out)
    }

    /// The product (degrees must sum to at most 8).
    pub(crate) fn mul(&self, other: &Self) -> Self {
        let mut out = [0.0; LEN];
        for (i, &a) in self.0.iter().enumerate() {
            for (j, &b) in other.0.iter().enumerate() {
                if a != 0.0 && b != 0.0 {
                    debug_assert!(i + j < LEN, "degree above 8");
                    out[i + j] += a * b;
                }
            }
        }
        Self(out)
    }

    /// self * a + other * b.
    pub(crate) fn combine(&self, a: f64, other: &Self, b: f64) -> Self {
        Self(std::array::from_fn(|j| a * self.0[j] + b * other.0[j]))
    }

    /// self * a.
    pub(crate) fn scaled(&self, a: f64) -> Self {
        Self(self.0.map(|c| a * c))
    }

    /// self + c.
    pub(crate) fn shifted(mut self, c: f64) -> Self {
        self.0[0] += c;
        self
    }

    /// The value at s.
    #[cfg(test)]
    fn at(&self, s: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, &c| acc * s + c)
    }

    /// sum_j |c_j| h^j: the scale of the polynomial's values on [0, h].
    pub(crate) fn scale(&self, h: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, &c| acc * h + c.abs())
    }

    /// The smallest s in [0, h] at which the polynomial is <= 0 (located to within
    /// h 2^-48), or None when it is positive on the whole of [0, h].
    pub(crate) fn first_nonpositive(&self, h: f64) -> Option<f64> {
        self.first_in(0.0, h, DEPTH)
    }

    fn first_in(&self, a: f64, b: f64, depth: u32) -> Option<f64> {
        let bern = self.bernstein(a, b);
        if bern[0] <= 0.0 || !bern[0].is_finite() {
            return Some(a);
        }
        if bern.iter().all(|&x| x > 0.0) {
            return None;
        }
        if depth == 0 {
            return Some(0.5 * (a + b));
        }
        let m = 0.5 * (a + b);
        self.first_in(a, m, depth - 1)
            .or_else(|| self.first_in(m, b, depth - 1))
    }

    /// The Bernstein coefficients of degree 8 on [a, b]: the polynomial is
    /// sum_i b_i C(8, i) u^i (1 - u)^(8 - i) with s = a + (b - a) u.
    fn bernstein(&self, a: f64, b: f64) -> [f64; LEN] {
        // Taylor shift to a (repeated synthetic division), then scale by (b - a)^j
        let mut c = self.0;
        for i in 0..LEN {
            for j in (i..LEN - 1).rev() {
                c[j] += a * c[j + 1];
            }
        }
        let w = b - a;
        let mut power = 1.0;
        for x in &mut c {
            *x *= power;
            power *= w;
        }
        // b_i = sum_{j <= i} C(i, j) / C(8, j) c_j
        let n = LEN - 1;
        std::array::from_fn(|i| {
            (0..=i)
                .map(|j| binomial(i, j) / binomial(n, j) * c[j])
                .sum()
        })
    }
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(c: &[f64]) -> Poly {
        let mut out = [0.0; LEN];
        out[..c.len()].copy_from_slice(c);
        Poly(out)
    }

    #[test]
    fn bernstein_coefficients_reproduce_the_values() {
        let p = poly(&[0.3, -1.0, 2.0, 0.5, -0.25, 0.1, 0.0, 0.01, -0.002]);
        let (a, b) = (0.4, 1.7);
        let bern = p.bernstein(a, b);
        for k in 0..=10 {
            let u = k as f64 / 10.0;
            let value: f64 = (0..LEN)
                .map(|i| bern[i] * binomial(8, i) * u.powi(i as i32) * (1.0 - u).powi(8 - i as i32))
                .sum();
            assert!((value - p.at(a + (b - a) * u)).abs() < 1e-12);
        }
    }

    #[test]
    fn the_first_nonpositive_point_is_found_or_positivity_certified() {
        // (s - 0.5)^2 + 0.001: positive, with a minimum of 0.001 at 0.5
        let near = poly(&[0.25 + 0.001, -1.0, 1.0]);
        assert_eq!(near.first_nonpositive(1.0), None);
        // (s - 0.5)^2 - 0.001 dips below zero between 0.5 -+ sqrt(0.001)
        let dips = poly(&[0.25 - 0.001, -1.0, 1.0]);
        let s = dips.first_nonpositive(1.0).unwrap();
        let root = 0.5 - 0.001f64.sqrt();
        assert!((s - root).abs() < 1e-12, "{s} vs {root}");
        // a tangent (double) root is found too
        let touches = poly(&[0.25, -1.0, 1.0]);
        assert!((touches.first_nonpositive(1.0).unwrap() - 0.5).abs() < 1e-6);
        // a root a grid of 50 points would miss: (s - 0.5)^2 - 1e-6 on [0, 1]
        let narrow = poly(&[0.25 - 1e-6, -1.0, 1.0]);
        assert!((narrow.first_nonpositive(1.0).unwrap() - 0.499).abs() < 1e-9);
        // negative at the start
        assert_eq!(poly(&[-1.0, 3.0]).first_nonpositive(2.0), Some(0.0));
    }

    #[test]
    fn derivatives_and_products() {
        let c: Coefficients = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let d1 = Poly::derivative(&c, 1);
        let d2 = Poly::derivative(&c, 2);
        let s: f64 = 0.37;
        let exact1 = 2.0 + 6.0 * s + 12.0 * s * s + 20.0 * s.powi(3) + 30.0 * s.powi(4);
        let exact2 = 6.0 + 24.0 * s + 60.0 * s * s + 120.0 * s.powi(3);
        assert!((d1.at(s) - exact1).abs() < 1e-12);
        assert!((d2.at(s) - exact2).abs() < 1e-12);
        assert!((d1.mul(&d2).at(s) - exact1 * exact2).abs() < 1e-10);
        assert!((d1.combine(2.0, &d2, -1.0).at(s) - (2.0 * exact1 - exact2)).abs() < 1e-12);
    }
}
