//! `Reference`: the desired trajectory q_d(t) of a scenario, sampled from Python.

use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::convert::{array, real, real_vec};
use super::errors::to_py;
use super::keywords::{name_keyword, scenario_arg};
use super::scenario::PyScenario;
use crate::reference::Reference as _;
use crate::scenario::Scenario;
use crate::sim::dispatch::AnyReference;

/// The reference of a scenario (default: the paper's circle): q_d(t) = [x_d, y_d, theta_d],
/// its velocities v_d(t) = [v1d, v2d] (q_d' = S(q_d) v_d) and v_d'(t), for t in [0, horizon].
/// Keyword arguments override single numbers, as for `Simulator`.
#[pyclass(module = "nhtrack._core", frozen)]
pub struct Reference {
    scenario: Scenario,
    inner: AnyReference,
}

fn build(scenario: Scenario) -> PyResult<Reference> {
    let inner = scenario
        .reference()
        .map_err(|e| name_keyword(e.to_string()))?;
    Ok(Reference { scenario, inner })
}

impl Reference {
    /// `t` within [0, horizon] (a time within rounding past the horizon is the horizon),
    /// else a ValueError naming `name`.
    fn check_time(&self, name: &str, t: f64) -> PyResult<f64> {
        crate::sim::continuous::in_time_range(name, t, self.inner.horizon(), "").map_err(to_py)
    }
}

#[pymethods]
impl Reference {
    #[new]
    #[pyo3(signature = (scenario = None, **overrides))]
    fn new(
        scenario: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        build(scenario_arg("Reference", scenario, overrides)?)
    }

    /// (q_d (3,), v_d (2,), v_d' (2,)) at time `t` [s] in [0, horizon].
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'_, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let t = self.check_time("t", real("t", t)?)?;
        let r = self.inner.sample(t);
        PyTuple::new(
            py,
            [
                array(py, r.q.as_slice()),
                array(py, r.v.as_slice()),
                array(py, r.v_dot.as_slice()),
            ],
        )
    }

    /// q_d at every time of the 1-d sequence `t` (each in [0, horizon]): (N, 3).
    fn poses<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let t = real_vec("t", t)?;
        let mut out = Vec::with_capacity(3 * t.len());
        for (i, &ti) in t.iter().enumerate() {
            let ti = self.check_time(&format!("t[{i}]"), ti)?;
            out.extend_from_slice(self.inner.sample(ti).q.as_slice());
        }
        let a = Array2::from_shape_vec((t.len(), 3), out)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    }

    /// The last time the reference is defined [s] (inf for the analytic ones).
    #[getter]
    fn horizon(&self) -> f64 {
        self.inner.horizon()
    }

    /// The scenario this reference was built from.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// Pickle as its scenario.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (PyScenario,))> {
        let cls = py.get_type::<Reference>();
        Ok((
            cls.into_any(),
            (PyScenario {
                inner: self.scenario.clone(),
            },),
        ))
    }

    fn __repr__(&self) -> String {
        format!("Reference(horizon={})", self.inner.horizon())
    }
}
