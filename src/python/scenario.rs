//! `Scenario`: the one configuration, from TOML, dicts and dotted keys.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{py_to_toml, toml_to_py};
use super::errors::to_py;
use crate::scenario::{ReferenceSpec, Scenario};

/// A scenario: everything a run needs (see the TOML schema in the README).
#[pyclass(module = "nhtrack._core", name = "Scenario")]
#[derive(Clone)]
pub struct PyScenario {
    pub(crate) inner: Scenario,
}

pub(crate) fn scenario_value(s: &Scenario) -> PyResult<toml::Value> {
    toml::Value::try_from(s).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

pub(crate) fn scenario_from_value(v: toml::Value) -> PyResult<Scenario> {
    Scenario::from_toml_value(v).map_err(to_py)
}

/// A copy of `s` with the dotted keys set. Setting `reference.kind` or `planner.kind` to a
/// new kind starts that section afresh, so the other keys given for it are the new kind's;
/// `controller.kind` is one value of its section (the gains and switching stay).
pub(crate) fn set_values(
    s: &Scenario,
    mut items: Vec<(String, toml::Value)>,
) -> PyResult<Scenario> {
    let mut v = scenario_value(s)?;
    // a section whose keys depend on its kind starts afresh with a new kind (an arc has no
    // radius of its own, Kanayama's law no r1); so its kind goes first, its keys after it
    let fresh_section = |key: &str| {
        key.strip_suffix(".kind")
            .filter(|section| KIND_SECTIONS.contains(section))
            .map(str::to_owned)
    };
    items.sort_by_key(|(k, _)| fresh_section(k).is_none());
    for (key, value) in items {
        match fresh_section(&key) {
            Some(section) => {
                let old = v.get(section.as_str()).and_then(|t| t.get("kind")).cloned();
                if old.as_ref() != Some(&value) {
                    let mut fresh = toml::map::Map::new();
                    fresh.insert("kind".into(), value);
                    set_dotted(&mut v, &section, toml::Value::Table(fresh))?;
                }
            }
            None => set_dotted(&mut v, &key, value)?,
        }
    }
    scenario_from_value(v)
}

/// The sections whose keys depend on their `kind` (the other kinds, `controller.kind` say,
/// are one value among the section's).
const KIND_SECTIONS: [&str; 2] = ["reference", "planner"];

/// Set `value` at the dotted `key` of a scenario table, creating the last level if needed.
pub(crate) fn set_dotted(root: &mut toml::Value, key: &str, value: toml::Value) -> PyResult<()> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = root;
    for (i, part) in parts.iter().enumerate() {
        let table = node.as_table_mut().ok_or_else(|| {
            PyValueError::new_err(format!("{key}: {} is not a section", parts[..i].join(".")))
        })?;
        if i + 1 == parts.len() {
            let value = match (table.get(*part), value) {
                // a whole number where the scenario holds an integer (a numpy float from a
                // sweep, say) is that integer
                (Some(toml::Value::Integer(_)), toml::Value::Float(f))
                    if f.fract() == 0.0 && f.abs() < 9.0e15 =>
                {
                    toml::Value::Integer(f as i64)
                }
                // a section given without its kind keeps the kind it has (it is not the
                // default kind's, as in a document)
                (Some(toml::Value::Table(old)), toml::Value::Table(mut new))
                    if old.contains_key("kind") && !new.contains_key("kind") =>
                {
                    new.insert("kind".into(), old["kind"].clone());
                    toml::Value::Table(new)
                }
                (_, value) => value,
            };
            table.insert((*part).to_string(), value);
            return Ok(());
        }
        node = table
            .entry((*part).to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
    }
    Ok(())
}

#[pymethods]
impl PyScenario {
    /// An empty constructor is the paper (Section 4).
    #[new]
    fn new() -> Self {
        Self {
            inner: Scenario::paper(),
        }
    }

    /// Section 4 of the paper.
    #[staticmethod]
    fn paper() -> Self {
        Self::new()
    }

    /// Read a TOML scenario file.
    #[staticmethod]
    fn from_toml(path: std::path::PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::from_toml_file(&path).map_err(to_py)?,
        })
    }

    /// Parse a TOML document.
    #[staticmethod]
    fn from_toml_str(text: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::from_toml_str(text).map_err(to_py)?,
        })
    }

    /// From a nested dict with the TOML layout.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self {
            inner: scenario_from_value(py_to_toml(d, "scenario")?)?,
        })
    }

    /// The scenario as TOML text.
    fn to_toml(&self) -> PyResult<String> {
        self.inner.to_toml().map_err(to_py)
    }

    /// The scenario as a nested dict (the TOML layout).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        toml_to_py(py, &scenario_value(&self.inner)?)
    }

    /// A copy with dotted keys set, e.g. `s.with_values({"robot.mass": 2.0})`. Setting a
    /// section's `kind` (e.g. `"reference.kind": "path"`) starts that section afresh, so the
    /// other keys given for it are the new kind's. A section given as a whole table without
    /// `kind` (`{"reference": {"rate": 0.5}}`) keeps the kind it has.
    fn with_values(&self, values: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut items = Vec::new();
        for (k, x) in values.iter() {
            let key: String = k.extract()?;
            let value = py_to_toml(&x, &key)?;
            items.push((key, value));
        }
        Ok(Self {
            inner: set_values(&self.inner, items)?,
        })
    }

    /// The value at a dotted key, e.g. `s.get("robot.mass")`.
    fn get<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let mut node = scenario_value(&self.inner)?;
        for part in key.split('.') {
            node = node.get(part).cloned().ok_or_else(|| {
                PyValueError::new_err(format!(
                    "{key}: no such key, or an optional one this scenario does not set"
                ))
            })?;
        }
        toml_to_py(py, &node)
    }

    /// Check every value (builds the simulator once); raises ValueError naming the key.
    fn validate(&self) -> PyResult<()> {
        self.inner.validate().map_err(to_py)
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        let kind = match &self.inner.reference {
            ReferenceSpec::Circle { .. } => "circle",
            ReferenceSpec::Arc { .. } => "arc",
            ReferenceSpec::Profile { .. } => "profile",
            ReferenceSpec::Path { .. } => "path",
            ReferenceSpec::Road { .. } => "road",
        };
        format!(
            "Scenario(reference={kind:?}, controller={:?}, t_end={})",
            self.inner.controller.kind, self.inner.simulation.t_end
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let cls = py.get_type::<PyScenario>();
        Ok((cls.getattr("from_toml_str")?, (self.to_toml()?,)))
    }
}
