//! `L` independent doubles in one value: the number type of the lane-parallel engine
//! ([`crate::sim::lanes`]), one robot per lane.
//!
//! Every operation is the scalar IEEE operation applied lane by lane, in the same order (no
//! fused multiply-add, no reassociation), so lane i of a computation over [`Lanes`] equals the
//! same computation on scalars bit for bit. The operations are loops over fixed-size arrays; in
//! a function compiled for AVX2 or AVX-512 they become vector instructions. [`Lanes::exp`] and
//! [`Lanes::sin_cos`] are [`super::exp`] and [`super::sin_cos`] lane by lane: branch-free, so
//! they vectorise too (the few arguments `sin_cos` hands to the standard library, NaN and
//! |x| > 1e5, are redone lane by lane after the vector pass).

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// `L` doubles, operated on lane by lane.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const L: usize>(pub [f64; L]);

/// One boolean per lane: the outcome of a comparison, for [`Lanes::select`].
pub type Mask<const L: usize> = [bool; L];

impl<const L: usize> Lanes<L> {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Self([x; L])
    }

    /// Lane i is `f(i)`.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        // a plain loop: it inlines where `std::array::from_fn` may not, and then vectorises
        let mut out = [0.0; L];
        for (i, o) in out.iter_mut().enumerate() {
            *o = f(i);
        }
        Self(out)
    }

    /// `f` of each lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self::from_fn(|i| f(self.0[i]))
    }

    /// `f` of each pair of lanes.
    #[inline(always)]
    pub fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self::from_fn(|i| f(self.0[i], other.0[i]))
    }

    /// Lane i of `a` where `mask[i]`, else of `b`.
    #[inline(always)]
    pub fn select(mask: Mask<L>, a: Self, b: Self) -> Self {
        Self::from_fn(|i| if mask[i] { a.0[i] } else { b.0[i] })
    }

    /// self < other, lane by lane.
    #[inline(always)]
    pub fn lt(self, other: Self) -> Mask<L> {
        let mut m = [false; L];
        for (i, b) in m.iter_mut().enumerate() {
            *b = self.0[i] < other.0[i];
        }
        m
    }

    /// self > other, lane by lane.
    #[inline(always)]
    pub fn gt(self, other: Self) -> Mask<L> {
        other.lt(self)
    }

    /// |x|.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }

    /// The sign as the paper's sgn: 1, -1, or 0 at 0 (and for NaN).
    #[inline(always)]
    pub fn sgn(self) -> Self {
        let zero = Self::splat(0.0);
        Self::select(
            self.gt(zero),
            Self::splat(1.0),
            Self::select(self.lt(zero), Self::splat(-1.0), zero),
        )
    }

    /// e^x lane by lane ([`super::exp`]).
    #[inline(always)]
    pub fn exp(self) -> Self {
        self.map(super::exp)
    }

    /// (sin x, cos x) lane by lane ([`super::sin_cos`]).
    #[inline(always)]
    pub fn sin_cos(self) -> (Self, Self) {
        let (mut s, mut c) = ([0.0; L], [0.0; L]);
        for i in 0..L {
            (s[i], c[i]) = super::sin_cos_reduced(self.0[i]);
        }
        let mut odd = false;
        for x in self.0 {
            odd |= super::needs_std_trig(x);
        }
        if odd {
            for i in 0..L {
                if super::needs_std_trig(self.0[i]) {
                    (s[i], c[i]) = self.0[i].sin_cos();
                }
            }
        }
        (Self(s), Self(c))
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const L: usize> $tr for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Self::from_fn(|i| self.0[i] $op o.0[i])
            }
        }
        impl<const L: usize> $tr<f64> for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                Self::from_fn(|i| self.0[i] $op o)
            }
        }
        impl<const L: usize> $tr<Lanes<L>> for f64 {
            type Output = Lanes<L>;
            #[inline(always)]
            fn $f(self, o: Lanes<L>) -> Lanes<L> {
                Lanes::from_fn(|i| self $op o.0[i])
            }
        }
    };
}

lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const L: usize> AddAssign for Lanes<L> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fastmath::{exp, sin_cos};

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn exp_and_sin_cos_are_the_scalar_functions_lane_by_lane() {
        let special = [
            0.0,
            -0.0,
            1e-300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e5,
            1e5 + 1.0,
            -2e7,
            std::f64::consts::FRAC_PI_4,
            -std::f64::consts::PI,
            709.5,
            -708.5,
        ];
        let mut xs: Vec<f64> = (0..40_000)
            .map(|i| -60.0 + 120.0 * i as f64 / 40_000.0)
            .collect();
        xs.extend(special);
        while !xs.len().is_multiple_of(8) {
            xs.push(0.25);
        }
        // every special value also sits beside ordinary ones in one pack
        for chunk in xs.chunks_exact(8) {
            let x = Lanes::<8>(chunk.try_into().unwrap());
            let (s, c) = x.sin_cos();
            let e = x.exp();
            for (i, &xi) in chunk.iter().enumerate() {
                let (ss, cc) = sin_cos(xi);
                assert!(same(s.0[i], ss) && same(c.0[i], cc), "sin_cos({xi:e})");
                assert!(same(e.0[i], exp(xi)), "exp({xi:e})");
            }
        }
    }

    #[test]
    fn the_arithmetic_is_the_scalar_arithmetic_lane_by_lane() {
        let a = Lanes([1.5, -0.0, f64::NAN, 3.0]);
        let b = Lanes([0.1, 0.0, 2.0, -7.0]);
        for (i, (x, y)) in a.0.iter().zip(b.0).enumerate() {
            assert!(same((a + b).0[i], x + y));
            assert!(same((a - b).0[i], x - y));
            assert!(same((a * b).0[i], x * y));
            assert!(same((a / b).0[i], x / y));
            assert!(same((2.0 * a).0[i], 2.0 * x));
            assert!(same((a - 0.5).0[i], x - 0.5));
            assert!(same((-a).0[i], -x));
        }
        assert_eq!(Lanes([2.0, -3.0, 0.0, -0.0]).sgn().0, [1.0, -1.0, 0.0, 0.0]);
        let m = a.lt(b);
        assert_eq!(m, [false, false, false, false]);
        assert_eq!(Lanes::select(b.gt(a), b, a).0[3], 3.0);
    }
}
