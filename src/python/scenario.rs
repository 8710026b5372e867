//! `Scenario`: the one configuration, from TOML, dicts and dotted keys.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{py_to_toml, toml_to_py};
use super::errors::to_py;
use crate::scenario::Scenario;

/// A scenario: everything a run needs (see the TOML schema in the README).
#[pyclass(module = "nhtrack._core", name = "Scenario")]
#[derive(Clone)]
pub struct PyScenario {
    pub(crate) inner: Scenario,
}

pub(crate) fn scenario_value(s: &Scenario) -> PyResult<toml::Value> {
    s.to_value()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

pub(crate) fn scenario_from_value(v: toml::Value) -> PyResult<Scenario> {
    Scenario::from_toml_value(v).map_err(to_py)
}

/// A copy of `s` with the dotted keys set ([`Scenario::with_values`]).
pub(crate) fn set_values(s: &Scenario, items: Vec<(String, toml::Value)>) -> PyResult<Scenario> {
    s.with_values(items).map_err(to_py)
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

    /// Section 4 of the paper with the car-like robot's defaults: a 1 m lane change (the
    /// shipped `car_lane_change`).
    #[staticmethod]
    fn car() -> Self {
        Self {
            inner: Scenario::car(),
        }
    }

    /// Read a TOML scenario file, or the shipped scenario of that name (`"car_circle"`).
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: scenario_file(py, &path)?,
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

    /// A copy with dotted keys set, e.g. `s.with_values({"robot.mass": 2.0})`. A new
    /// `reference.kind` or `planner.kind` starts that section afresh (the planner keeps its
    /// chart and frame), so the other keys given for it are the new kind's; a new
    /// `controller.kind` keeps the gains and drops `ki` and `model`, a new
    /// `controller.switching` drops `boundary`, a new `simulation.integrator` drops `rtol` and
    /// `atol`, unless the same call sets them. A section given as a whole table
    /// (`{"reference": {"rate": 0.5}}`) is merged into it key by key. A new `robot.kind`
    /// starts from that robot's defaults (`Scenario.paper()`, `Scenario.car()`), the other keys
    /// of the same call set on them: the old scenario's other edits do not carry over.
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
        let robot = if self.inner.is_car() {
            "robot=\"car\", "
        } else {
            ""
        };
        format!(
            "Scenario({robot}reference={:?}, controller={:?}, t_end={})",
            self.inner.reference.kind(),
            self.inner.controller.kind,
            self.inner.simulation.t_end
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let cls = py.get_type::<PyScenario>();
        Ok((cls.getattr("from_toml_str")?, (self.to_toml()?,)))
    }
}

/// The scenario of a file, or of the shipped scenario that `path` names when there is no such
/// file (`nhtrack.shipped.shipped_or_given`: the CLI's rule).
pub(crate) fn scenario_file(py: Python<'_>, path: &std::path::Path) -> PyResult<Scenario> {
    let found = if path.exists() {
        path.to_path_buf()
    } else {
        py.import("nhtrack.shipped")?
            .getattr("shipped_or_given")?
            .call1((path.to_string_lossy().into_owned(),))?
            .extract::<std::path::PathBuf>()?
    };
    Scenario::from_toml_file(&found).map_err(to_py)
}
