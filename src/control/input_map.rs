//! Which signals feed the RBF network, (20), and how they are scaled, for a chain of any
//! length n: (20) has 2 (n + m) = 2 n + 4 signals (10 for the unicycle, 12 for the car).

use crate::control::signals::Signals;
use crate::error::{Error, Result};
use crate::validate;

/// The source of the network's input vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum InputMap {
    /// The paper's (20): [X, X', u*, u*'], 2(n + m) signals (10 for the unicycle).
    /// (Section 4 lists 12-dimensional centers; the input it defines has 10 entries.)
    #[default]
    Paper,
    /// An error-based alternative: [x_e, x_e', u*, u*'], as many signals.
    Error,
}

/// Names of the ten signals of [`InputMap::Paper`] for the unicycle (n = 3), in order
/// ([`InputMap::signal_names`] for any n).
pub const PAPER_SIGNALS: [&str; 10] = [
    "x1",
    "x2",
    "x3",
    "x1_dot",
    "x2_dot",
    "x3_dot",
    "u1_star",
    "u2_star",
    "u1_star_dot",
    "u2_star_dot",
];

/// Names of the ten signals of [`InputMap::Error`] for the unicycle (n = 3), in order.
pub const ERROR_SIGNALS: [&str; 10] = [
    "x1e",
    "x2e",
    "x3e",
    "x1e_dot",
    "x2e_dot",
    "x3e_dot",
    "u1_star",
    "u2_star",
    "u1_star_dot",
    "u2_star_dot",
];

impl InputMap {
    /// Length of the full input vector for the unicycle (n = 3): 10.
    pub fn dim(&self) -> usize {
        Self::len_for(3)
    }

    /// Length of the full input vector for a chain of length n: 2 n + 4.
    pub fn len_for(n: usize) -> usize {
        2 * n + 4
    }

    /// The unicycle's signal names, in order.
    pub fn names(&self) -> &'static [&'static str; 10] {
        match self {
            InputMap::Paper => &PAPER_SIGNALS,
            InputMap::Error => &ERROR_SIGNALS,
        }
    }

    /// The signal names for a chain of length n, in order: `x1` .. `xn` (`x1e` .. for
    /// [`InputMap::Error`]), their `_dot`s, `u1_star`, `u2_star`, `u1_star_dot`,
    /// `u2_star_dot`. For n = 3 they are [`PAPER_SIGNALS`] and [`ERROR_SIGNALS`].
    pub fn signal_names(&self, n: usize) -> Vec<String> {
        let e = match self {
            InputMap::Paper => "",
            InputMap::Error => "e",
        };
        let states = (1..=n).map(|i| format!("x{i}{e}"));
        let rates = (1..=n).map(|i| format!("x{i}{e}_dot"));
        let inputs = ["u1_star", "u2_star", "u1_star_dot", "u2_star_dot"].map(String::from);
        states.chain(rates).chain(inputs).collect()
    }

    /// Parse "paper" or "error".
    pub fn parse(field: &str, s: &str) -> Result<Self> {
        match s {
            "paper" => Ok(InputMap::Paper),
            "error" => Ok(InputMap::Error),
            other => Err(Error::Invalid {
                field: field.into(),
                reason: format!("unknown input {other:?}; expected \"paper\" or \"error\""),
            }),
        }
    }

    /// The lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            InputMap::Paper => "paper",
            InputMap::Error => "error",
        }
    }

    /// All ten signals of the unicycle ([`NetworkSignals::values`] for any chain).
    #[inline(always)]
    pub fn signals(&self, s: &Signals) -> [f64; 10] {
        let (a, b) = match self {
            InputMap::Paper => (s.x, s.x_dot),
            InputMap::Error => (s.plan.x_e, s.plan.x_e_dot),
        };
        [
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
        ]
    }
}

/// The 2 n + 4 signals of (20) of a chain of length n, on the stack: implemented for
/// [`Signals`] of the chain lengths 3 to 8 (the unicycle, the car, trailers).
pub trait NetworkSignals {
    /// The values, `[f64; 2 n + 4]`.
    type Values: AsRef<[f64]> + Copy;
    /// Every signal of `map`, in the order of [`InputMap::signal_names`].
    fn values(&self, map: InputMap) -> Self::Values;
}

impl NetworkSignals for Signals<3> {
    type Values = [f64; 10];
    #[inline(always)]
    fn values(&self, map: InputMap) -> [f64; 10] {
        map.signals(self)
    }
}

macro_rules! network_signals {
    ($($n:literal => $len:literal),*) => {$(
        impl NetworkSignals for Signals<$n> {
            type Values = [f64; $len];
            #[inline(always)]
            fn values(&self, map: InputMap) -> [f64; $len] {
                let (a, b) = match map {
                    InputMap::Paper => (self.x, self.x_dot),
                    InputMap::Error => (self.plan.x_e, self.plan.x_e_dot),
                };
                let mut z = [0.0; $len];
                z[..$n].copy_from_slice(a.as_slice());
                z[$n..2 * $n].copy_from_slice(b.as_slice());
                z[2 * $n..2 * $n + 2].copy_from_slice(self.plan.u_star.as_slice());
                z[2 * $n + 2..].copy_from_slice(self.plan.u_star_dot.as_slice());
                z
            }
        }
    )*};
}

network_signals!(4 => 12, 5 => 14, 6 => 16, 7 => 18, 8 => 20);

/// The network input z: a chosen subset of an [`InputMap`]'s signals, each shifted and scaled,
/// z_k = scale_k (signal\[select_k\] - offset_k). The paper uses all ten, unscaled.
#[derive(Debug, Clone, PartialEq)]
pub struct NetworkInput {
    map: InputMap,
    /// the chain length n
    chain: usize,
    select: Vec<usize>,
    scale: Vec<f64>,
    offset: Vec<f64>,
    identity: bool,
}

impl NetworkInput {
    /// Every signal of `map` for the unicycle, unscaled.
    pub fn full(map: InputMap) -> Self {
        Self::full_for(map, 3)
    }

    /// Every signal of `map` for a chain of length `n`, unscaled.
    pub fn full_for(map: InputMap, n: usize) -> Self {
        let len = InputMap::len_for(n);
        Self {
            map,
            chain: n,
            select: (0..len).collect(),
            scale: vec![1.0; len],
            offset: vec![0.0; len],
            identity: true,
        }
    }

    /// A subset of the unicycle's signals by name (see [`PAPER_SIGNALS`], [`ERROR_SIGNALS`])
    /// with per-input `scale` and `offset` (each empty for 1 and 0, or one number per selected
    /// signal; no names: every signal).
    ///
    /// # Errors
    ///
    /// An unknown name (`network.signals[i]`), or `scale`/`offset` of the wrong length or not
    /// finite.
    pub fn new(map: InputMap, names: &[String], scale: &[f64], offset: &[f64]) -> Result<Self> {
        Self::new_for(map, 3, names, scale, offset)
    }

    /// [`NetworkInput::new`] for a chain of length `n` (names from
    /// [`InputMap::signal_names`]).
    ///
    /// # Errors
    ///
    /// As [`NetworkInput::new`].
    pub fn new_for(
        map: InputMap,
        n: usize,
        names: &[String],
        scale: &[f64],
        offset: &[f64],
    ) -> Result<Self> {
        let len = InputMap::len_for(n);
        // the names are made only when signals are chosen by name (a run's build needs none)
        let known = if names.is_empty() {
            Vec::new()
        } else {
            map.signal_names(n)
        };
        let mut select = Vec::with_capacity(names.len());
        for (i, n) in names.iter().enumerate() {
            match known.iter().position(|k| k == n) {
                Some(j) => select.push(j),
                None => {
                    return Err(Error::Invalid {
                        field: format!("network.signals[{i}]"),
                        reason: format!(
                            "unknown signal {n:?} for input {:?}; known: {}",
                            map.name(),
                            known.join(", ")
                        ),
                    })
                }
            }
        }
        if select.is_empty() {
            select = (0..len).collect();
        }
        let k = select.len();
        let scale = if scale.is_empty() {
            vec![1.0; k]
        } else {
            scale.to_vec()
        };
        let offset = if offset.is_empty() {
            vec![0.0; k]
        } else {
            offset.to_vec()
        };
        validate::length("network.scale", scale.len(), k)?;
        validate::length("network.offset", offset.len(), k)?;
        validate::all_finite("network.scale", &scale)?;
        validate::all_finite("network.offset", &offset)?;
        let identity = select.iter().enumerate().all(|(i, &j)| i == j)
            && k == len
            && scale.iter().all(|&s| s == 1.0)
            && offset.iter().all(|&o| o == 0.0);
        Ok(Self {
            map,
            chain: n,
            select,
            scale,
            offset,
            identity,
        })
    }

    /// The source map.
    pub fn map(&self) -> InputMap {
        self.map
    }

    /// Length of z.
    pub fn dim(&self) -> usize {
        self.select.len()
    }

    /// Whether z is every signal of the map, unscaled (the paper's input).
    #[cfg(feature = "scenario")]
    pub(crate) fn is_identity(&self) -> bool {
        self.identity
    }

    /// The chain length n whose signals it reads.
    pub fn chain(&self) -> usize {
        self.chain
    }

    /// z itself when it is every signal of the map, unscaled (the paper's input), else None.
    /// A caller that keeps it as a local value saves a round trip through memory.
    #[inline(always)]
    pub(crate) fn identity_values<S: NetworkSignals>(&self, s: &S) -> Option<S::Values> {
        self.identity.then(|| s.values(self.map))
    }

    /// Write z into `z` (length [`NetworkInput::dim`]; shorter slices are filled as far as
    /// they go). `s` must be of the chain length [`NetworkInput::chain`] (a controller checks
    /// that at construction).
    #[inline(always)]
    pub fn fill<S: NetworkSignals>(&self, s: &S, z: &mut [f64]) {
        let values = s.values(self.map);
        let all = values.as_ref();
        if self.identity {
            for (d, v) in z.iter_mut().zip(all) {
                *d = *v;
            }
            return;
        }
        for (((d, &j), sc), off) in z
            .iter_mut()
            .zip(&self.select)
            .zip(&self.scale)
            .zip(&self.offset)
        {
            *d = sc * (all[j] - off);
        }
    }
}

impl From<InputMap> for NetworkInput {
    fn from(map: InputMap) -> Self {
        Self::full(map)
    }
}
