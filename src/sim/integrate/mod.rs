//! Fixed-step integrators over a flat state vector. They own their scratch buffers, allocated
//! once at construction, so stepping never allocates.

mod dopri;

pub use dopri::Tolerance;

use crate::error::{Error, Result};

/// A system y' = f(t, y) that writes its derivative in place and returns a by-product of the
/// evaluation (for the closed loop: the torque and the signals behind it).
pub trait OdeSystem {
    /// What an evaluation returns besides the derivative.
    type Output;
    /// Write f(t, y) into `dy` (same length as `y`).
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<Self::Output>;

    /// The evaluation at the start of a step (and of [`Integrator::evaluate`]), whose
    /// by-product the step returns; the default is [`OdeSystem::rhs`]. A system that keeps more
    /// of that evaluation than its output overrides this, so the code that keeps it appears in
    /// the first stage only and the other stages' values can stay in registers.
    #[inline(always)]
    fn first_stage(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<Self::Output> {
        self.rhs(t, y, dy)
    }

    /// Called by [`Integrator::step`] after stage `stage` (0-based) with that stage's weight
    /// `b` in the update y+ = y + h sum_i b_i k_i, so a system can average what it applied
    /// over the step. The default does nothing.
    #[inline]
    fn on_stage(&mut self, _stage: usize, _b: f64, _out: &Self::Output) {}
}

/// Which fixed-step method to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Classical fourth-order Runge-Kutta (default).
    #[default]
    Rk4,
    /// Explicit Euler.
    Euler,
    /// Dormand-Prince 5(4) with step-size control ([`Tolerance`]): each step of the caller is
    /// an output interval, covered in as many substeps as the tolerance needs.
    Rk45,
}

impl Method {
    /// Parse "rk4", "euler" or "rk45" (exactly, as every other kind in a scenario).
    pub fn parse(field: &str, s: &str) -> Result<Self> {
        match s {
            "rk4" => Ok(Method::Rk4),
            "euler" => Ok(Method::Euler),
            "rk45" | "dopri5" => Ok(Method::Rk45),
            other => Err(Error::Invalid {
                field: field.into(),
                reason: format!(
                    "unknown integrator {other:?}; expected \"rk4\", \"euler\" or \"rk45\""
                ),
            }),
        }
    }
}

/// A fixed-step integrator with preallocated stage buffers.
#[derive(Debug, Clone, PartialEq)]
pub struct Integrator {
    method: Method,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    dopri: Option<Box<dopri::Dopri>>,
}

impl Integrator {
    /// Buffers for a state of length `dim`.
    pub fn new(method: Method, dim: usize) -> Self {
        let z = vec![0.0; dim];
        let (k2, k3, k4, tmp) = match method {
            Method::Rk4 => (z.clone(), z.clone(), z.clone(), z.clone()),
            Method::Euler | Method::Rk45 => (Vec::new(), Vec::new(), Vec::new(), Vec::new()),
        };
        let dopri = (method == Method::Rk45).then(|| Box::new(dopri::Dopri::new(dim)));
        Self {
            method,
            k1: z,
            k2,
            k3,
            k4,
            tmp,
            dopri,
        }
    }

    /// Set the adaptive method's tolerances (no effect on the fixed-step ones).
    ///
    /// # Errors
    ///
    /// [`Error::NonPositive`] or [`Error::NonFinite`] naming `rtol` or `atol`.
    pub fn set_tolerance(&mut self, tolerance: Tolerance) -> Result<()> {
        crate::validate::positive("rtol", tolerance.rtol)?;
        crate::validate::positive("atol", tolerance.atol)?;
        if let Some(d) = &mut self.dopri {
            d.tolerance = tolerance;
        }
        Ok(())
    }

    /// The adaptive method's tolerances (the defaults for a fixed-step method).
    pub fn tolerance(&self) -> Tolerance {
        self.dopri
            .as_ref()
            .map_or_else(Tolerance::default, |d| d.tolerance)
    }

    /// Forget what the adaptive method carries between steps (its substep size).
    pub fn reset(&mut self) {
        if let Some(d) = &mut self.dopri {
            d.reset();
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Evaluate f(t, y) once (into the first stage buffer) and return its by-product.
    pub fn evaluate<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &[f64]) -> Result<S::Output> {
        self.check(y.len())?;
        sys.first_stage(t, y, &mut self.k1)
    }

    /// The derivative from the last [`Integrator::evaluate`] or the first stage of the last step.
    pub fn last_derivative(&self) -> &[f64] {
        &self.k1
    }

    /// Keep `k1` as the last first stage (a step taken elsewhere, on the lanes).
    pub(crate) fn set_last_derivative(&mut self, k1: &[f64]) {
        self.k1.copy_from_slice(k1);
    }

    fn check(&self, len: usize) -> Result<()> {
        if len == self.k1.len() {
            Ok(())
        } else {
            Err(Error::Length {
                field: "state".into(),
                expected: self.k1.len(),
                got: len,
            })
        }
    }

    /// Advance `y` from `t` to `t + h` in place; returns the by-product of the first stage,
    /// i.e. of the evaluation at (t, y) before the step.
    #[inline(always)]
    pub fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<S::Output> {
        self.check(y.len())?;
        match self.method {
            Method::Rk45 => match &mut self.dopri {
                Some(d) => d.step(sys, t, y, h, &mut self.k1),
                None => Err(Error::Invalid {
                    field: "integrator".into(),
                    reason: "rk45 without its buffers".into(),
                }),
            },
            Method::Euler => {
                let out = sys.first_stage(t, y, &mut self.k1)?;
                sys.on_stage(0, 1.0, &out);
                for (yi, k) in y.iter_mut().zip(&self.k1) {
                    *yi += h * k;
                }
                Ok(out)
            }
            Method::Rk4 => {
                // the common state sizes run on stack arrays of a length known at compile time,
                // so the stages stay in registers; the same operations in the same order
                if let Ok(y) = <&mut [f64; PAPER_STATE]>::try_from(&mut *y) {
                    return self.rk4_fixed(sys, t, y, h);
                }
                if let Ok(y) = <&mut [f64; PLANT_STATE]>::try_from(&mut *y) {
                    return self.rk4_fixed(sys, t, y, h);
                }
                let k = [&mut self.k1, &mut self.k2, &mut self.k3, &mut self.k4];
                rk4(sys, t, y, h, k.map(|v| v.as_mut_slice()), &mut self.tmp)
            }
        }
    }

    /// RK4 on a state of compile-time length `N`; the first stage's derivative is kept for
    /// [`Integrator::last_derivative`] (also when a later stage fails).
    #[inline(always)]
    fn rk4_fixed<S: OdeSystem, const N: usize>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64; N],
        h: f64,
    ) -> Result<S::Output> {
        // stack arrays (fixed-length views of the heap buffers, which would save the zeroing and
        // the copy below, measured slower: the step's chain got longer)
        let (mut k1, mut k2, mut k3, mut k4) = ([0.0; N], [0.0; N], [0.0; N], [0.0; N]);
        let mut tmp = [0.0; N];
        let out = rk4(sys, t, y, h, [&mut k1, &mut k2, &mut k3, &mut k4], &mut tmp);
        self.k1.copy_from_slice(&k1);
        out
    }
}

/// One classical RK4 step of `y` in place, with the stage derivatives in `k` and `tmp` as
/// scratch (all of `y`'s length). Returns the first stage's by-product.
#[inline(always)]
fn rk4<S: OdeSystem>(
    sys: &mut S,
    t: f64,
    y: &mut [f64],
    h: f64,
    k: [&mut [f64]; 4],
    tmp: &mut [f64],
) -> Result<S::Output> {
    let [k1, k2, k3, k4] = k;
    let half = 0.5 * h;
    let out = sys.first_stage(t, y, k1)?;
    sys.on_stage(0, 1.0 / 6.0, &out);
    stage_input(tmp, y, half, k1);
    let o = sys.rhs(t + half, tmp, k2)?;
    sys.on_stage(1, 1.0 / 3.0, &o);
    stage_input(tmp, y, half, k2);
    let o = sys.rhs(t + half, tmp, k3)?;
    sys.on_stage(2, 1.0 / 3.0, &o);
    stage_input(tmp, y, h, k3);
    let o = sys.rhs(t + h, tmp, k4)?;
    sys.on_stage(3, 1.0 / 6.0, &o);
    let sixth = h / 6.0;
    let (ya, yb) = split_mut(y);
    let k = [&*k1, &*k2, &*k3, &*k4];
    for (y, k) in [(ya, k.map(head)), (yb, k.map(tail))] {
        let [a, b, c, d] = k;
        for ((((yi, a), b), c), d) in y.iter_mut().zip(a).zip(b).zip(c).zip(d) {
            *yi += sixth * (a + 2.0 * (b + c) + d);
        }
    }
    Ok(out)
}

/// Where the elementwise loops split the state. A closed loop's state is q (three numbers),
/// then v and the rows of W in pairs, and its derivative is written in those pieces; running
/// each loop over the two parts separately keeps its paired loads aligned with the stores that
/// wrote the stage derivative (a load that straddles two stores is not forwarded and stalls
/// the next stage). The arithmetic is elementwise, so no result depends on the split.
const SPLIT: usize = 3;

#[inline(always)]
fn head(v: &[f64]) -> &[f64] {
    &v[..SPLIT.min(v.len())]
}

#[inline(always)]
fn tail(v: &[f64]) -> &[f64] {
    &v[SPLIT.min(v.len())..]
}

#[inline(always)]
fn split_mut(v: &mut [f64]) -> (&mut [f64], &mut [f64]) {
    let at = SPLIT.min(v.len());
    v.split_at_mut(at)
}

/// tmp = y + c k, the input of the next stage.
#[inline(always)]
fn stage_input(tmp: &mut [f64], y: &[f64], c: f64, k: &[f64]) {
    let (ta, tb) = split_mut(tmp);
    for (t, y, k) in [(ta, head(y), head(k)), (tb, tail(y), tail(k))] {
        for ((s, yi), ki) in t.iter_mut().zip(y).zip(k) {
            *s = yi + c * ki;
        }
    }
}

/// Length of the paper's joint state: q, v and the 9 x 2 weights.
const PAPER_STATE: usize = 5 + 18;
/// Length of a joint state without weights.
const PLANT_STATE: usize = 5;

#[cfg(test)]
mod tests {
    use super::*;

    /// y_i' = sin(t + y_{i+1}) - 0.3 y_i, nonlinear and coupled, counting its calls.
    struct Coupled {
        calls: usize,
    }

    impl OdeSystem for Coupled {
        type Output = ();
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
            self.calls += 1;
            let n = y.len();
            for i in 0..n {
                dy[i] = (t + y[(i + 1) % n]).sin() - 0.3 * y[i];
            }
            Ok(())
        }
    }

    /// The textbook RK4 step written out independently.
    fn reference_rk4(t: f64, y: &[f64], h: f64) -> Vec<f64> {
        let mut sys = Coupled { calls: 0 };
        let n = y.len();
        let eval = |sys: &mut Coupled, t: f64, y: &[f64]| {
            let mut d = vec![0.0; n];
            sys.rhs(t, y, &mut d).unwrap();
            d
        };
        let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(x, k)| x + s * k).collect()
        };
        let k1 = eval(&mut sys, t, y);
        let k2 = eval(&mut sys, t + 0.5 * h, &add(y, &k1, 0.5 * h));
        let k3 = eval(&mut sys, t + 0.5 * h, &add(y, &k2, 0.5 * h));
        let k4 = eval(&mut sys, t + h, &add(y, &k3, h));
        (0..n)
            .map(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]))
            .collect()
    }

    /// The stack-array path (lengths 5 and 23) and the heap path (other lengths) both give the
    /// textbook step bit for bit, and keep the first stage's derivative.
    #[test]
    fn every_rk4_path_is_the_textbook_step() {
        for n in [4, PLANT_STATE, 6, 22, PAPER_STATE, 24] {
            let mut y: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.7).collect();
            let mut integ = Integrator::new(Method::Rk4, n);
            let mut sys = Coupled { calls: 0 };
            let mut t = 0.3;
            for _ in 0..50 {
                let expected = reference_rk4(t, &y, 0.01);
                let mut k1 = vec![0.0; n];
                Coupled { calls: 0 }.rhs(t, &y, &mut k1).unwrap();
                integ.step(&mut sys, t, &mut y, 0.01).unwrap();
                assert_eq!(y, expected, "state length {n}");
                assert_eq!(integ.last_derivative(), &k1[..], "state length {n}");
                t += 0.01;
            }
            assert_eq!(sys.calls, 200, "four evaluations per step");
        }
    }

    /// Fails on its second evaluation of each step.
    struct FailsInStageTwo {
        calls: usize,
    }

    impl OdeSystem for FailsInStageTwo {
        type Output = ();
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
            self.calls += 1;
            if self.calls % 4 == 2 {
                return Err(Error::Invalid {
                    field: "test".into(),
                    reason: "stage two".into(),
                });
            }
            for (d, v) in dy.iter_mut().zip(y) {
                *d = t - v;
            }
            Ok(())
        }
    }

    /// A step that fails after its first stage leaves y untouched and the first stage's
    /// derivative readable, on the stack-array and heap paths alike.
    #[test]
    fn a_failed_step_keeps_y_and_its_first_derivative() {
        for n in [PAPER_STATE, 24] {
            let mut y: Vec<f64> = (0..n).map(|i| i as f64).collect();
            let before = y.clone();
            let mut integ = Integrator::new(Method::Rk4, n);
            let mut sys = FailsInStageTwo { calls: 0 };
            assert!(integ.step(&mut sys, 2.0, &mut y, 0.1).is_err());
            assert_eq!(y, before, "state length {n}");
            let expected: Vec<f64> = before.iter().map(|v| 2.0 - v).collect();
            assert_eq!(integ.last_derivative(), &expected[..], "state length {n}");
        }
    }
}
