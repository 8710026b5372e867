//! `Controller`: the sampled-data controller of a scenario, for a robot nhtrack does not
//! simulate (MuJoCo, a ROS 2 node, hardware) or for nhtrack's own `Plant`.

use nalgebra::{Vector2, Vector3, Vector4};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{array, real, real_vec, rows, typed_result, vector};
use super::errors::to_py;
use super::keywords::{name_keyword, scenario_arg};
use super::scenario::PyScenario;
use crate::error::Error;
use crate::plant::Measurement;
use crate::reference::ChainedReference;
use crate::scenario::{Scenario, ScenarioController};
use crate::sim::dispatch::car::CarScenarioController;

/// The sampled controller of either robot.
#[allow(clippy::large_enum_variant)] // one per Python object; the unicycle's is the common case
enum Law {
    /// The unicycle's (q of 3 entries).
    Unicycle(ScenarioController),
    /// The car's (q of 4 entries).
    Car(Box<CarScenarioController>),
}

/// `$body` with `$c` bound to the controller, whichever robot it drives (the body is compiled
/// once per robot).
macro_rules! each_law {
    ($inner:expr, $c:ident => $body:expr) => {
        match $inner {
            Law::Unicycle($c) => $body,
            Law::Car($c) => $body,
        }
    };
}

/// The controller of a scenario (default: the paper's) as it runs on a robot: reference,
/// planner (17)-(18), the law (22) and its adaptive weights (23). Keyword arguments override
/// single numbers, as for `Simulator`.
///
/// `tau = ctrl.update(t, q, v)` takes a measurement at time t and returns the torque to hold
/// until the next update; the weights advance over the time since the previous update first
/// (the first update only evaluates). Wrapped headings are lifted to the branch nearest the
/// previous one. `simulation.mode = "sampled"` runs this very code, so a loop of `Plant` and
/// `Controller` reproduces it bit for bit.
#[pyclass(module = "nhtrack._core")]
pub struct Controller {
    scenario: Scenario,
    inner: Law,
}

fn build(scenario: Scenario) -> PyResult<Controller> {
    let named = |e: Error| name_keyword(e.to_string());
    let inner = if scenario.is_car() {
        Law::Car(Box::new(scenario.build_car_controller().map_err(named)?))
    } else {
        Law::Unicycle(scenario.build_controller().map_err(named)?)
    };
    Ok(Controller { scenario, inner })
}

/// The core names the measurement `measurement.q[i]`; the Python argument is `q`.
fn argument_names(e: Error) -> PyErr {
    match e {
        Error::NonFinite { field, value } => to_py(Error::NonFinite {
            field: field.trim_start_matches("measurement.").to_string(),
            value,
        }),
        other => to_py(other),
    }
}

impl Controller {
    fn weights_vec(&self) -> Vec<f64> {
        each_law!(&self.inner, c => c.weights().to_vec())
    }

    fn node_count(&self) -> usize {
        each_law!(&self.inner, c => c.weight_len()) / 2
    }
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (scenario = None, **overrides))]
    fn new(
        scenario: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        build(scenario_arg("Controller", scenario, overrides)?)
    }

    /// One control update at time `t` [s] for the measured q = [x, y, theta] (3,; the car's
    /// [x, y, theta, phi], (4,)) and v = [v1, v2] (2,) (numpy arrays, tuples or lists): advance the weights over the time
    /// since the previous update, lift the heading, evaluate the law. Returns the wheel torques
    /// (2,) [N m] to hold until the next update, within `robot.torque_limit` when the scenario
    /// has one. A non-finite or wrongly shaped measurement, or a time earlier than the previous
    /// update's, raises ValueError naming the argument and changes nothing.
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        t: &Bound<'_, PyAny>,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = real("t", t)?;
        let v = Vector2::from(vector::<2>("v", v)?);
        let tau = match &mut self.inner {
            Law::Unicycle(c) => {
                let q = Vector3::from(vector::<3>("q", q)?);
                c.update(t, &Measurement { q, v }).map(|u| u.tau)
            }
            Law::Car(c) => {
                let q = Vector4::from(vector::<4>("q", q)?);
                c.update(t, &Measurement { q, v }).map(|u| u.tau)
            }
        }
        .map_err(argument_names)?;
        Ok(array(py, tau.as_slice()))
    }

    /// Back to the initial weights; the next update is a first one (it only evaluates).
    fn reset(&mut self) {
        each_law!(&mut self.inner, c => c.reset());
    }

    /// The weights W (l, 2) the last update used (a copy).
    #[getter]
    fn weights(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        rows(py, self.weights_vec(), self.node_count(), 2)
    }

    /// Overwrite the weights W (l, 2); the next update advances them by the elapsed time.
    fn set_weights(&mut self, weights: &Bound<'_, PyAny>) -> PyResult<()> {
        let nodes = self.node_count();
        let mut flat = Vec::with_capacity(2 * nodes);
        let shape_error = || {
            pyo3::exceptions::PyValueError::new_err(format!("weights must have shape ({nodes}, 2)"))
        };
        let items = weights.try_iter().map_err(|_| shape_error())?;
        for (i, row) in items.enumerate() {
            let r = real_vec(&format!("weights[{i}]"), &row?)?;
            if r.len() != 2 {
                return Err(shape_error());
            }
            flat.extend(r);
        }
        if flat.len() != 2 * nodes {
            return Err(shape_error());
        }
        each_law!(&mut self.inner, c => c.set_weights(&flat)).map_err(to_py)
    }

    /// Time of the last update [s], or None before the first.
    #[getter]
    fn time(&self) -> Option<f64> {
        each_law!(&self.inner, c => c.last_time())
    }

    /// Number of RBF nodes l (0 for controllers without a network).
    #[getter]
    fn nodes(&self) -> usize {
        self.node_count()
    }

    /// The per-wheel torque limit of the commands [N m], or None.
    #[getter]
    fn torque_limit(&self) -> Option<f64> {
        each_law!(&self.inner, c => c.torque_limit())
    }

    /// The scenario this controller was built from.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// Every signal of the last update, or None before the first: an
    /// `nhtrack.results.ControlStep` with t, q (the measured q with the lifted heading), v, q_ref, x, x_dot, u, u_star, u_star_dot, x_e,
    /// u_e, p_xe, cross, psi, psi_max, tau_law (the law's torque (22) before the limit), tau
    /// (the command) and weight_rate (l, 2).
    #[getter]
    fn last<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let nodes = self.node_count();
        each_law!(&self.inner, c => last(py, c, nodes))?
            .map(|fields| typed_result("ControlStep", fields))
            .transpose()
    }

    /// Pickle as (scenario, weights, weight rate, time and heading of the last update): the
    /// copy continues bit for bit (its `last` is None until its next update).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, ControllerPickle)> {
        let restore = py.import("nhtrack._core")?.getattr("_restore_controller")?;
        Ok((
            restore,
            (
                PyScenario {
                    inner: self.scenario.clone(),
                },
                self.weights_vec(),
                each_law!(&self.inner, c => c.weight_rate().to_vec()),
                self.time(),
                each_law!(&self.inner, c => c.last_heading()),
                each_law!(&self.inner, c => c.tracker().reference.projection()),
            ),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller({}time={:?}, nodes={}, controller={:?}, torque_limit={:?})",
            if self.scenario.is_car() {
                "robot=\"car\", "
            } else {
                ""
            },
            self.time(),
            self.node_count(),
            self.scenario.controller.kind,
            self.torque_limit()
        )
    }
}

fn last<'py, R, K, C, const N: usize>(
    py: Python<'py>,
    c: &crate::sim::sampled::SampledController<R, K, C, N>,
    nodes: usize,
) -> PyResult<Option<Bound<'py, PyDict>>>
where
    R: ChainedReference<N>,
    K: crate::planner::KinematicPlanner<N>,
    C: crate::control::AdaptiveController<N>,
{
    let (Some(u), Some(t)) = (c.last(), c.last_time()) else {
        return Ok(None);
    };
    let s = &u.evaluation.signals;
    let d = PyDict::new(py);
    d.set_item("t", t)?;
    d.set_item("q", array(py, s.q.as_slice()))?;
    d.set_item("v", array(py, s.v.as_slice()))?;
    let q_ref = ChainedReference::sample(&c.tracker().reference, t).q;
    d.set_item("q_ref", array(py, q_ref.as_slice()))?;
    d.set_item("x", array(py, s.x.as_slice()))?;
    d.set_item("x_dot", array(py, s.x_dot.as_slice()))?;
    d.set_item("u", array(py, s.u.as_slice()))?;
    d.set_item("u_star", array(py, s.plan.u_star.as_slice()))?;
    d.set_item("u_star_dot", array(py, s.plan.u_star_dot.as_slice()))?;
    d.set_item("x_e", array(py, s.plan.x_e.as_slice()))?;
    d.set_item("u_e", array(py, s.u_e().as_slice()))?;
    d.set_item("p_xe", array(py, s.plan.p_xe.as_slice()))?;
    d.set_item("cross", array(py, s.plan.cross.as_slice()))?;
    d.set_item("psi", array(py, c.activations()))?;
    d.set_item("psi_max", u.evaluation.output.psi_max)?;
    d.set_item("tau_law", array(py, u.evaluation.output.tau.as_slice()))?;
    d.set_item("tau", array(py, u.tau.as_slice()))?;
    d.set_item("weight_rate", rows(py, c.weight_rate().to_vec(), nodes, 2)?)?;
    Ok(Some(d))
}

/// What a pickled Controller carries.
type ControllerPickle = (
    PyScenario,
    Vec<f64>,
    Vec<f64>,
    Option<f64>,
    Option<f64>,
    Option<f64>,
);

/// Rebuild a pickled Controller (see `Controller.__reduce__`).
#[pyfunction]
#[pyo3(signature = (scenario, weights, weight_rate, time, heading, projection = None))]
pub(crate) fn _restore_controller(
    scenario: PyRef<'_, PyScenario>,
    weights: Vec<f64>,
    weight_rate: Vec<f64>,
    time: Option<f64>,
    heading: Option<f64>,
    projection: Option<f64>,
) -> PyResult<Controller> {
    let mut c = build(scenario.inner.clone())?;
    each_law!(&mut c.inner, law => {
        law.restore(&weights, &weight_rate, time, heading)
            .map_err(to_py)?;
        law.tracker().reference.set_projection(projection);
    });
    Ok(c)
}
