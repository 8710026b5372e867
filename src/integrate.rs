//! Fixed-step integrators over a flat state vector. They own their scratch buffers, allocated
//! once at construction, so stepping never allocates.

use crate::error::{Error, Result};

/// A system y' = f(t, y) that writes its derivative in place and returns a by-product of the
/// evaluation (for the closed loop: the torque and the signals behind it).
pub trait OdeSystem {
    /// What an evaluation returns besides the derivative.
    type Output;
    /// Write f(t, y) into `dy` (same length as `y`).
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<Self::Output>;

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
}

impl Method {
    /// Parse "rk4" or "euler" (case-insensitive).
    pub fn parse(field: &str, s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "rk4" => Ok(Method::Rk4),
            "euler" => Ok(Method::Euler),
            other => Err(Error::Invalid {
                field: field.into(),
                reason: format!("unknown integrator {other:?}; expected \"rk4\" or \"euler\""),
            }),
        }
    }

    /// The lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Euler => "euler",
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
}

impl Integrator {
    /// Buffers for a state of length `dim`.
    pub fn new(method: Method, dim: usize) -> Self {
        let z = vec![0.0; dim];
        let (k2, k3, k4, tmp) = match method {
            Method::Rk4 => (z.clone(), z.clone(), z.clone(), z.clone()),
            Method::Euler => (Vec::new(), Vec::new(), Vec::new(), Vec::new()),
        };
        Self {
            method,
            k1: z,
            k2,
            k3,
            k4,
            tmp,
        }
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Evaluate f(t, y) once (into the first stage buffer) and return its by-product.
    pub fn evaluate<S: OdeSystem>(&mut self, sys: &mut S, t: f64, y: &[f64]) -> Result<S::Output> {
        self.check(y.len())?;
        sys.rhs(t, y, &mut self.k1)
    }

    /// The derivative from the last [`Integrator::evaluate`] or the first stage of the last step.
    pub fn last_derivative(&self) -> &[f64] {
        &self.k1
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
    #[inline]
    pub fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<S::Output> {
        self.check(y.len())?;
        match self.method {
            Method::Euler => {
                let out = sys.rhs(t, y, &mut self.k1)?;
                sys.on_stage(0, 1.0, &out);
                for (yi, k) in y.iter_mut().zip(&self.k1) {
                    *yi += h * k;
                }
                Ok(out)
            }
            Method::Rk4 => {
                let half = 0.5 * h;
                let out = sys.rhs(t, y, &mut self.k1)?;
                sys.on_stage(0, 1.0 / 6.0, &out);
                for ((s, yi), k) in self.tmp.iter_mut().zip(y.iter()).zip(&self.k1) {
                    *s = yi + half * k;
                }
                let o = sys.rhs(t + half, &self.tmp, &mut self.k2)?;
                sys.on_stage(1, 1.0 / 3.0, &o);
                for ((s, yi), k) in self.tmp.iter_mut().zip(y.iter()).zip(&self.k2) {
                    *s = yi + half * k;
                }
                let o = sys.rhs(t + half, &self.tmp, &mut self.k3)?;
                sys.on_stage(2, 1.0 / 3.0, &o);
                for ((s, yi), k) in self.tmp.iter_mut().zip(y.iter()).zip(&self.k3) {
                    *s = yi + h * k;
                }
                let o = sys.rhs(t + h, &self.tmp, &mut self.k4)?;
                sys.on_stage(3, 1.0 / 6.0, &o);
                let sixth = h / 6.0;
                for ((((yi, a), b), c), d) in y
                    .iter_mut()
                    .zip(&self.k1)
                    .zip(&self.k2)
                    .zip(&self.k3)
                    .zip(&self.k4)
                {
                    *yi += sixth * (a + 2.0 * (b + c) + d);
                }
                Ok(out)
            }
        }
    }
}
