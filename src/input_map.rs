//! Which signals feed the RBF network, (20).

use crate::signals::Signals;

/// The network's input vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum InputMap {
    /// The paper's (20): [X, X', u*, u*'], 2(n + m) = 10 signals for the unicycle.
    /// (Section 4 lists 12-dimensional centers; the input it defines has 10 entries.)
    #[default]
    Paper,
    /// An error-based alternative: [x_e, x_e', u*, u*'], also 10 signals.
    Error,
}

impl InputMap {
    /// Length of the input vector.
    pub fn dim(&self) -> usize {
        10
    }

    /// Write the input vector into `z` (length [`InputMap::dim`]; shorter slices are filled as
    /// far as they go).
    #[inline]
    pub fn fill(&self, s: &Signals, z: &mut [f64]) {
        let (a, b) = match self {
            InputMap::Paper => (s.x, s.x_dot),
            InputMap::Error => (s.plan.x_e, s.plan.x_e_dot),
        };
        let src = [
            a[0],
            a[1],
            a[2],
            b[0],
            b[1],
            b[2],
            s.plan.u_star[0],
            s.plan.u_star[1],
            s.plan.u_star_dot[0],
            s.plan.u_star_dot[1],
        ];
        for (d, v) in z.iter_mut().zip(src) {
            *d = v;
        }
    }
}
