//! The two elementwise updates of a classical RK4 step on [`Lanes`], in the scalar
//! integrator's order ([`crate::sim::integrate`]).

use crate::fastmath::lanes::Lanes;

/// tmp = y + c k, the input of the next stage.
#[inline(always)]
pub(crate) fn stage_input<const L: usize>(
    tmp: &mut [Lanes<L>],
    y: &[Lanes<L>],
    c: f64,
    k: &[Lanes<L>],
) {
    for ((s, yi), ki) in tmp.iter_mut().zip(y).zip(k) {
        *s = *yi + c * *ki;
    }
}

/// y += h/6 (k1 + 2 (k2 + k3) + k4), the step's end.
#[inline(always)]
pub(crate) fn update<const L: usize>(y: &mut [Lanes<L>], h: f64, k: [&[Lanes<L>]; 4]) {
    let sixth = h / 6.0;
    let [k1, k2, k3, k4] = k;
    for ((((yi, a), b), c), d) in y.iter_mut().zip(k1).zip(k2).zip(k3).zip(k4) {
        *yi += sixth * (*a + 2.0 * (*b + *c) + *d);
    }
}
