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
use crate::reference::car::CarReference;
use crate::reference::{ChainedReference, RefSample};
use crate::scenario::Scenario;
use crate::sim::dispatch::car::AnyFlatOutput;
use crate::sim::dispatch::AnyReference;

/// The reference of either robot.
enum Either {
    Unicycle(AnyReference),
    Car(CarReference<AnyFlatOutput>),
}

/// The reference of a scenario (default: the paper's circle): q_d(t) = [x_d, y_d, theta_d]
/// (the car's [x_d, y_d, theta_d, phi_d]), its velocities v_d(t) = [v1d, v2d] (q_d' = S(q_d)
/// v_d; the car's [speed, steering rate]) and v_d'(t), for t in [0, horizon]. Keyword
/// arguments override single numbers, as for `Simulator`.
#[pyclass(module = "nhtrack._core", frozen)]
pub struct Reference {
    scenario: Scenario,
    inner: Either,
}

fn build(scenario: Scenario) -> PyResult<Reference> {
    let named = |e: crate::error::Error| name_keyword(e.to_string());
    let inner = if scenario.is_car() {
        Either::Car(scenario.car_reference().map_err(named)?)
    } else {
        Either::Unicycle(scenario.reference().map_err(named)?)
    };
    Ok(Reference { scenario, inner })
}

/// q_d, v_d, v_d' as slices.
fn parts<const N: usize>(r: &RefSample<N>) -> [Vec<f64>; 3] {
    [
        r.q.as_slice().to_vec(),
        r.v.as_slice().to_vec(),
        r.v_dot.as_slice().to_vec(),
    ]
}

impl Reference {
    fn horizon_of(&self) -> f64 {
        match &self.inner {
            Either::Unicycle(r) => crate::reference::Reference::horizon(r),
            Either::Car(r) => r.horizon(),
        }
    }

    fn at(&self, t: f64) -> [Vec<f64>; 3] {
        match &self.inner {
            Either::Unicycle(r) => parts(&crate::reference::Reference::sample(r, t)),
            Either::Car(r) => parts(&r.sample(t)),
        }
    }

    /// `t` within [0, horizon] (a time within rounding past the horizon is the horizon),
    /// else a ValueError naming `name`.
    fn check_time(&self, name: &str, t: f64) -> PyResult<f64> {
        crate::sim::continuous::in_time_range(name, t, self.horizon_of(), "").map_err(to_py)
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

    /// (q_d (3,) or the car's (4,), v_d (2,), v_d' (2,)) at time `t` [s] in [0, horizon].
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'_, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let t = self.check_time("t", real("t", t)?)?;
        let [q, v, v_dot] = self.at(t);
        PyTuple::new(py, [array(py, &q), array(py, &v), array(py, &v_dot)])
    }

    /// q_d at every time of the 1-d sequence `t` (each in [0, horizon]): (N, 3), the car's
    /// (N, 4).
    fn poses<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let t = real_vec("t", t)?;
        let dim = self.scenario.dim();
        let mut out = Vec::with_capacity(dim * t.len());
        for (i, &ti) in t.iter().enumerate() {
            let ti = self.check_time(&format!("t[{i}]"), ti)?;
            out.extend_from_slice(&self.at(ti)[0]);
        }
        let a = Array2::from_shape_vec((t.len(), dim), out)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    }

    /// The last time the reference is defined [s] (inf for the analytic ones).
    #[getter]
    fn horizon(&self) -> f64 {
        self.horizon_of()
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
        format!("Reference(horizon={})", self.horizon_of())
    }
}
