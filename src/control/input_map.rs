//! Which signals feed the RBF network, (20), and how they are scaled.

use crate::control::signals::Signals;
use crate::error::{Error, Result};
use crate::validate;

/// The source of the network's input vector.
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

/// Names of the ten signals of [`InputMap::Paper`], in order.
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

/// Names of the ten signals of [`InputMap::Error`], in order.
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
    /// Length of the full input vector.
    pub fn dim(&self) -> usize {
        10
    }

    /// The signal names, in order.
    pub fn names(&self) -> &'static [&'static str; 10] {
        match self {
            InputMap::Paper => &PAPER_SIGNALS,
            InputMap::Error => &ERROR_SIGNALS,
        }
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

    /// All ten signals.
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

/// The network input z: a chosen subset of an [`InputMap`]'s signals, each shifted and scaled,
/// z_k = scale_k (signal\[select_k\] - offset_k). The paper uses all ten, unscaled.
#[derive(Debug, Clone, PartialEq)]
pub struct NetworkInput {
    map: InputMap,
    select: Vec<usize>,
    scale: Vec<f64>,
    offset: Vec<f64>,
    identity: bool,
}

impl NetworkInput {
    /// Every signal of `map`, unscaled.
    pub fn full(map: InputMap) -> Self {
        Self {
            map,
            select: (0..map.dim()).collect(),
            scale: vec![1.0; map.dim()],
            offset: vec![0.0; map.dim()],
            identity: true,
        }
    }

    /// A subset by name (see [`PAPER_SIGNALS`], [`ERROR_SIGNALS`]) with per-input `scale` and
    /// `offset` (each empty for 1 and 0, or one number per selected signal).
    pub fn new(map: InputMap, names: &[String], scale: &[f64], offset: &[f64]) -> Result<Self> {
        let known = map.names();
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
            select = (0..map.dim()).collect();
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
            && k == map.dim()
            && scale.iter().all(|&s| s == 1.0)
            && offset.iter().all(|&o| o == 0.0);
        Ok(Self {
            map,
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

    /// z itself when it is every signal of the map, unscaled (the paper's input), else None.
    /// A caller that keeps it as a local value saves a round trip through memory.
    #[inline(always)]
    pub(crate) fn identity_values(&self, s: &Signals) -> Option<[f64; 10]> {
        self.identity.then(|| self.map.signals(s))
    }

    /// Write z into `z` (length [`NetworkInput::dim`]; shorter slices are filled as far as
    /// they go).
    #[inline(always)]
    pub fn fill(&self, s: &Signals, z: &mut [f64]) {
        let all = self.map.signals(s);
        if self.identity {
            for (d, v) in z.iter_mut().zip(all) {
                *d = v;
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
