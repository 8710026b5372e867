//! `Reference`: the desired trajectory q_d(t) of a scenario, sampled from Python.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::convert::{array, real};
use super::errors::to_py;
use super::keywords::{name_keyword, with_keywords};
use super::scenario::PyScenario;
use crate::dynamic::AnyReference;
use crate::reference::Reference as _;
use crate::validate;

/// The reference of a scenario (default: the paper's circle): q_d(t) = [x_d, y_d, theta_d],
/// its velocities v_d(t) = [v1d, v2d] (q_d' = S(q_d) v_d) and v_d'(t). Keyword arguments
/// override single numbers, as for `Simulator`.
#[pyclass(module = "nhtrack._core", frozen)]
pub struct Reference {
    inner: AnyReference,
}

#[pymethods]
impl Reference {
    #[new]
    #[pyo3(signature = (scenario = None, **overrides))]
    fn new(
        scenario: Option<PyRef<'_, PyScenario>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let base = scenario.map(|p| p.inner.clone()).unwrap_or_default();
        let s = with_keywords("Reference", &base, overrides)?;
        let inner = s.reference().map_err(|e| name_keyword(e.to_string()))?;
        Ok(Self { inner })
    }

    /// (q_d (3,), v_d (2,), v_d' (2,)) at time `t` [s].
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'_, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let t = real("t", t)?;
        validate::finite("t", t).map_err(to_py)?;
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

    /// q_d at every time of the 1-d float64 array `t`: (N, 3).
    fn poses<'py>(
        &self,
        py: Python<'py>,
        t: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let t = t
            .as_slice()
            .map_err(|_| PyValueError::new_err("t must be a contiguous float64 array"))?;
        validate::all_finite("t", t).map_err(to_py)?;
        let mut out = Vec::with_capacity(3 * t.len());
        for &ti in t {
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

    fn __repr__(&self) -> String {
        format!("Reference(horizon={})", self.inner.horizon())
    }
}
