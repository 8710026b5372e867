//! `Plant`: the true robot of a scenario on its own, driven by the user's torques.

use nalgebra::{Vector2, Vector3, Vector4};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::convert::{array, positive_int, real, vector};
use super::errors::to_py;
use super::keywords::{name_keyword, scenario_arg};
use super::scenario::PyScenario;
use crate::error::Error;
use crate::plant::{CarDynamics, PlantState, UnicycleDynamics};
use crate::scenario::Scenario;
use crate::sim::sampled::PlantSimulator;

/// The robot on its own, either kind.
pub(crate) enum Robot {
    /// The unicycle (q = [x, y, theta]).
    Unicycle(PlantSimulator<UnicycleDynamics>),
    /// The car (q = [x, y, theta, phi]).
    Car(PlantSimulator<CarDynamics, 4>),
}

/// `$body` with `$p` bound to the robot's plant simulator, whichever kind (compiled once per
/// kind).
macro_rules! each_robot {
    ($inner:expr, $p:ident => $body:expr) => {
        match $inner {
            Robot::Unicycle($p) => $body,
            Robot::Car($p) => $body,
        }
    };
}

/// The true robot of a scenario (default: the paper's): mass, inertia, geometry, friction,
/// disturbance, torque limit and sensor model, at the scenario's initial state at t = 0.
/// Keyword arguments override single numbers, as for `Simulator`.
///
/// `step(tau, dt)` holds the torque `tau` (after the torque limit) for `dt` seconds, one step
/// of the scenario's integrator; `measure()` is what its sensors report. The clock keeps to
/// the grid of the step: from a time j dt, a step of dt ends at exactly (j + 1) dt. A car
/// scenario (robot.kind = "car") gives the car: q = [x, y, theta, phi], v = [speed, steering
/// rate], tau = [drive, steering].
#[pyclass(module = "nhtrack._core")]
pub struct Plant {
    scenario: Scenario,
    inner: Robot,
}

fn pair<'py>(py: Python<'py>, a: &[f64], b: &[f64]) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, [array(py, a), array(py, b)])
}

fn build(scenario: Scenario) -> PyResult<Plant> {
    let named = |e: Error| name_keyword(e.to_string());
    let inner = if scenario.is_car() {
        Robot::Car(scenario.build_car_plant().map_err(named)?)
    } else {
        Robot::Unicycle(scenario.build_plant().map_err(named)?)
    };
    Ok(Plant { scenario, inner })
}

/// A state (q, v) of the robot's size from Python.
trait StateArg<const N: usize> {
    fn state_arg(q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<PlantState<N>>;
}

impl<P> StateArg<3> for PlantSimulator<P, 3> {
    fn state_arg(q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<PlantState<3>> {
        let q = Vector3::from(vector::<3>("q", q)?);
        Ok(PlantState::new(q, Vector2::from(vector::<2>("v", v)?)))
    }
}

impl<P> StateArg<4> for PlantSimulator<P, 4> {
    fn state_arg(q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<PlantState<4>> {
        let q = Vector4::from(vector::<4>("q", q)?);
        Ok(PlantState::new(q, Vector2::from(vector::<2>("v", v)?)))
    }
}

/// `StateArg::state_arg` of the simulator `$p`'s own type.
fn state_of<const N: usize, S: StateArg<N>>(
    _p: &S,
    q: &Bound<'_, PyAny>,
    v: &Bound<'_, PyAny>,
) -> PyResult<PlantState<N>> {
    S::state_arg(q, v)
}

#[pymethods]
impl Plant {
    #[new]
    #[pyo3(signature = (scenario = None, **overrides))]
    fn new(
        scenario: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        build(scenario_arg("Plant", scenario, overrides)?)
    }

    /// Hold the wheel torques `tau` (2,) [N m] for `dt` [s]: the torque limit is applied, then
    /// one step of the scenario's integrator (or `substeps` equal ones). Returns None. A state
    /// that blows up raises DivergenceError and leaves the plant where it was.
    #[pyo3(signature = (tau, dt, substeps = None))]
    fn step(
        &mut self,
        tau: &Bound<'_, PyAny>,
        dt: &Bound<'_, PyAny>,
        substeps: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let tau = Vector2::from(vector::<2>("tau", tau)?);
        let dt = real("dt", dt)?;
        let substeps = match substeps {
            None => 1,
            Some(n) => usize::try_from(positive_int("substeps", n)?).unwrap_or(usize::MAX),
        };
        each_robot!(&mut self.inner, p => p.step(&tau, dt, substeps)).map_err(to_py)
    }

    /// The true state as a tuple (q (3,) or the car's (4,), v (2,)) of numpy arrays (copies).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        each_robot!(&self.inner, p => {
            let s = p.state();
            pair(py, s.q.as_slice(), s.v.as_slice())
        })
    }

    /// Current time [s].
    #[getter]
    fn time(&self) -> f64 {
        each_robot!(&self.inner, p => p.time())
    }

    /// The torque the wheels held over the last step, after the limit (zeros before the first).
    #[getter]
    fn held_torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(
            py,
            each_robot!(&self.inner, p => p.held_torque()).as_slice(),
        )
    }

    /// The limit on each torque [N m], or None.
    #[getter]
    fn torque_limit(&self) -> Option<f64> {
        each_robot!(&self.inner, p => p.plant().torque_limit())
    }

    /// The scenario this plant was built from.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// Overwrite the state (q (3,) or the car's (4,), v (2,)) and optionally the time [s].
    #[pyo3(signature = (q, v, time = None))]
    fn set_state(
        &mut self,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        time: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        each_robot!(&mut self.inner, p => {
            let x = state_of(p, q, v)?;
            let t = match time {
                None => p.time(),
                Some(t) => real("time", t)?,
            };
            p.set_state(x, t).map_err(to_py)
        })
    }

    /// Back to the scenario's initial state at t = 0.
    fn reset(&mut self) {
        each_robot!(&mut self.inner, p => p.reset());
    }

    /// What the sensors report now: (q, v), the scenario's sensor model (noise held over each
    /// sample period, a pure function of the seed and the time) or the exact state.
    fn measure<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        each_robot!(&self.inner, p => {
            let m = p.measure();
            pair(py, m.q.as_slice(), m.v.as_slice())
        })
    }

    /// (q', v') at state (q, v) and time `t` (default: the current time) under the command
    /// `tau` (the torque limit applied, as in `step`).
    #[pyo3(signature = (q, v, tau, t = None))]
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'_, PyAny>,
        v: &Bound<'_, PyAny>,
        tau: &Bound<'_, PyAny>,
        t: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let tau = Vector2::from(vector::<2>("tau", tau)?);
        each_robot!(&self.inner, p => {
            let x = state_of(p, q, v)?;
            let t = match t {
                None => p.time(),
                Some(t) => real("t", t)?,
            };
            let dx = p.derivative(t, &x, &tau).map_err(to_py)?;
            pair(py, dx.q.as_slice(), dx.v.as_slice())
        })
    }

    /// The torque the wheels apply for the command `tau` (2,): clipped to the torque limit.
    fn applied_torque<'py>(
        &self,
        py: Python<'py>,
        tau: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let tau = vector::<2>("tau", tau)?;
        crate::validate::all_finite("tau", &tau).map_err(to_py)?;
        let applied = each_robot!(&self.inner, p => p.applied_torque(&Vector2::from(tau)));
        Ok(array(py, applied.as_slice()))
    }

    /// Pickle as (scenario, state, time, held torque): the copy continues bit for bit.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, PlantPickle)> {
        let restore = py.import("nhtrack._core")?.getattr("_restore_plant")?;
        let (x, time, held) = each_robot!(&self.inner, p => {
            let s = p.state();
            let x: Vec<f64> = s.q.iter().chain(s.v.iter()).copied().collect();
            (x, p.time(), p.held_torque())
        });
        Ok((
            restore,
            (
                PyScenario {
                    inner: self.scenario.clone(),
                },
                x,
                time,
                [held[0], held[1]],
            ),
        ))
    }

    fn __repr__(&self) -> String {
        each_robot!(&self.inner, p => {
            let s = p.state();
            let list = |x: &[f64]| {
                x.iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            format!(
                "Plant(time={}, q=[{}], v=[{}])",
                p.time(),
                list(s.q.as_slice()),
                list(s.v.as_slice())
            )
        })
    }
}

/// What a pickled Plant carries.
type PlantPickle = (PyScenario, Vec<f64>, f64, [f64; 2]);

/// Rebuild a pickled Plant (see `Plant.__reduce__`).
#[pyfunction]
pub(crate) fn _restore_plant(
    scenario: PyRef<'_, PyScenario>,
    state: Vec<f64>,
    time: f64,
    held_torque: [f64; 2],
) -> PyResult<Plant> {
    let mut p = build(scenario.inner.clone())?;
    each_robot!(&mut p.inner, inner => {
        let x = restored(inner, &state)?;
        inner.set_state(x, time).map_err(to_py)?;
        inner
            .set_held_torque(&Vector2::from(held_torque))
            .map_err(to_py)?;
    });
    Ok(p)
}

/// The pickled state [q, v] of the simulator `_p`'s size.
fn restored<P, const N: usize>(
    _p: &PlantSimulator<P, N>,
    state: &[f64],
) -> PyResult<PlantState<N>> {
    PlantState::<N>::from_slice(state).ok_or_else(|| {
        to_py(Error::Length {
            field: "state".into(),
            expected: PlantState::<N>::DIM,
            got: state.len(),
        })
    })
}
