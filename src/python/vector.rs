//! `PlantBatch`: many copies of a scenario's robot stepped in one call (the engine of
//! `nhtrack.gym.TrackingVectorEnv`).

use nalgebra::{SVector, Vector2};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadwriteArray1, PyReadwriteArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::convert::{fixed, positive_int, real};
use super::errors::to_py;
use super::keywords::{name_keyword, scenario_arg};
use super::scenario::PyScenario;
use crate::plant::{CarDynamics, Plant, PlantState, UnicycleDynamics};
use crate::reference::car::CarReference;
use crate::reference::ChainedReference;
use crate::scenario::Scenario;
use crate::sim::dispatch::car::AnyFlatOutput;
use crate::sim::dispatch::AnyReference;
use crate::sim::sampled::PlantSimulator;
use crate::sim::vector::{PlantBatch as Engine, TaskOutputs, TrackingTask};

/// The copies and their reference, either robot.
enum Batch {
    Unicycle(Engine<UnicycleDynamics>, AnyReference),
    Car(Engine<CarDynamics, 4>, CarReference<AnyFlatOutput>),
}

/// `$body` with `$b` bound to the engine and `$r` to the reference, whichever robot.
macro_rules! each_batch {
    ($inner:expr, $b:ident, $r:ident => $body:expr) => {
        match $inner {
            Batch::Unicycle($b, $r) => $body,
            Batch::Car($b, $r) => $body,
        }
    };
}

/// `num_envs` copies of a scenario's robot (default: the paper's), each with its own noise
/// seed, state and clock, stepped together under a batch of held torques in one call (the GIL
/// released). Copy i is stepped exactly as a `Plant` of the scenario with `simulation.seed`
/// = `seeds[i]` would be, bit for bit.
///
/// `seeds` (default: the scenario's seed plus i) seed each copy's disturbance noise and sensor
/// model. Keyword arguments override single numbers, as for `Plant`.
#[pyclass(module = "nhtrack._core")]
pub struct PlantBatch {
    scenario: Scenario,
    inner: Batch,
    task: Option<(TrackingTask, Outputs)>,
}

/// The arrays `step_task` writes into, allocated once by `set_task`.
struct Outputs {
    obs: Py<PyArray2<f64>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    times: Py<PyArray1<f64>>,
    position: Py<PyArray1<f64>>,
    diverged: Py<PyArray1<bool>>,
    q: Py<PyArray2<f64>>,
    steps: Py<PyArray1<u64>>,
}

fn seeded(scenario: &Scenario, seed: u64) -> Scenario {
    let mut s = scenario.clone();
    s.simulation.seed = seed;
    s
}

fn plant_of<T>(
    scenario: &Scenario,
    seed: u64,
    build: impl Fn(&Scenario) -> crate::Result<T>,
) -> PyResult<T> {
    build(&seeded(scenario, seed)).map_err(|e| name_keyword(e.to_string()))
}

fn copies<T>(
    scenario: &Scenario,
    seeds: &[u64],
    build: impl Fn(&Scenario) -> crate::Result<T>,
) -> PyResult<Vec<T>> {
    seeds
        .iter()
        .map(|&s| plant_of(scenario, s, &build))
        .collect()
}

fn rows_of<'a, 'py>(
    name: &str,
    a: &'a PyReadonlyArray2<'py, f64>,
    rows: usize,
    cols: usize,
) -> PyResult<&'a [f64]> {
    let shape = a.shape();
    if shape != [rows, cols] {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({rows}, {cols}), got {shape:?}"
        )));
    }
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a C-contiguous float64 array")))
}

/// `p` at time 0 in (q, v), each defaulting to where `p` starts.
fn started<P: Plant<N>, const N: usize>(
    mut p: PlantSimulator<P, N>,
    q: Option<Vec<f64>>,
    v: Option<Vec<f64>>,
) -> PyResult<PlantSimulator<P, N>> {
    if q.is_none() && v.is_none() {
        return Ok(p);
    }
    let now = p.state();
    let q = match q {
        Some(q) => SVector::from(fixed::<N>("q", q)?),
        None => now.q,
    };
    let v = match v {
        Some(v) => Vector2::from(fixed::<2>("v", v)?),
        None => now.v,
    };
    p.set_state(PlantState::new(q, v), 0.0).map_err(to_py)?;
    Ok(p)
}

fn no_task() -> PyErr {
    PyValueError::new_err("no task: call set_task(...) first")
}

impl PlantBatch {
    fn len(&self) -> usize {
        each_batch!(&self.inner, b, _r => b.len())
    }

    fn dim(&self) -> usize {
        match self.inner {
            Batch::Unicycle(..) => 3,
            Batch::Car(..) => 4,
        }
    }

    fn index(&self, i: i64) -> PyResult<usize> {
        let n = self.len() as i64;
        if !(0..n).contains(&i) {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "index {i}: the batch has {n} robots"
            )));
        }
        Ok(i as usize)
    }
}

#[pymethods]
impl PlantBatch {
    #[new]
    #[pyo3(signature = (scenario = None, num_envs = None, seeds = None, **overrides))]
    fn new(
        scenario: Option<&Bound<'_, PyAny>>,
        num_envs: Option<&Bound<'_, PyAny>>,
        seeds: Option<Vec<u64>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let scenario = scenario_arg("PlantBatch", scenario, overrides)?;
        let n = match num_envs {
            None => 1,
            Some(n) => usize::try_from(positive_int("num_envs", n)?)
                .map_err(|_| PyValueError::new_err("num_envs is too large"))?,
        };
        if scenario.is_car() {
            Engine::<CarDynamics, 4>::check_memory(n)
        } else {
            Engine::<UnicycleDynamics>::check_memory(n)
        }
        .map_err(to_py)?;
        let seeds = match seeds {
            Some(s) if s.len() != n => {
                return Err(PyValueError::new_err(format!(
                    "seeds must have num_envs = {n} entries, got {}",
                    s.len()
                )))
            }
            Some(s) => s,
            None => (0..n as u64)
                .map(|i| scenario.simulation.seed.wrapping_add(i))
                .collect(),
        };
        let named = |e: crate::Error| name_keyword(e.to_string());
        let inner = if scenario.is_car() {
            let plants = copies(&scenario, &seeds, Scenario::build_car_plant)?;
            Batch::Car(
                Engine::new(plants).map_err(to_py)?,
                scenario.car_reference().map_err(named)?,
            )
        } else {
            let plants = copies(&scenario, &seeds, Scenario::build_plant)?;
            Batch::Unicycle(
                Engine::new(plants).map_err(to_py)?,
                scenario.reference().map_err(named)?,
            )
        };
        Ok(PlantBatch {
            scenario,
            inner,
            task: None,
        })
    }

    /// The number of robots.
    #[getter]
    fn num_envs(&self) -> usize {
        self.len()
    }

    /// The length of one observation: 7 for the unicycle, 8 for the car.
    #[getter]
    fn observation_size(&self) -> usize {
        self.dim() + 4
    }

    /// The scenario the robots were built from.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// Hold row i of `tau` (num_envs, 2) [N m] (after the torque limit) on robot i for `dt`
    /// [s] in `substeps` equal steps of the scenario's integrator. A robot that diverges is
    /// flagged in `diverged` and left at its last finite state; the others go on. With
    /// `active` (num_envs,) bool, only the robots where it is true are stepped.
    #[pyo3(signature = (tau, dt, substeps = None, active = None))]
    fn step(
        &mut self,
        py: Python<'_>,
        tau: PyReadonlyArray2<'_, f64>,
        dt: &Bound<'_, PyAny>,
        substeps: Option<&Bound<'_, PyAny>>,
        active: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<()> {
        let dt = real("dt", dt)?;
        let substeps = match substeps {
            None => 1,
            Some(n) => usize::try_from(positive_int("substeps", n)?).unwrap_or(usize::MAX),
        };
        let n = self.len();
        let tau = rows_of("tau", &tau, n, 2)?;
        let active = match &active {
            None => None,
            Some(a) => Some(
                a.as_slice()
                    .map_err(|_| PyValueError::new_err("active must be a contiguous bool array"))?,
            ),
        };
        py.detach(|| each_batch!(&mut self.inner, b, _r => b.step(tau, dt, substeps, active)))
            .map_err(to_py)
    }

    /// Write each robot's tracking observation (its measurement against the reference at its
    /// time) into the rows of `out` (num_envs, observation_size) and its time into `times`
    /// (num_envs,): [e_long, e_lat, e_theta, (e_phi), v1, v2, v1d, v2d], as `TrackingEnv`.
    fn observe(
        &self,
        py: Python<'_>,
        mut out: PyReadwriteArray2<'_, f64>,
        mut times: PyReadwriteArray1<'_, f64>,
    ) -> PyResult<()> {
        let (n, width) = (self.len(), self.dim() + 4);
        if out.shape() != [n, width] {
            return Err(PyValueError::new_err(format!(
                "out must have shape ({n}, {width}), got {:?}",
                out.shape()
            )));
        }
        if times.len() != n {
            return Err(PyValueError::new_err(format!(
                "times must have shape ({n},), got ({},)",
                times.len()
            )));
        }
        let out = out
            .as_slice_mut()
            .map_err(|_| PyValueError::new_err("out must be a C-contiguous float64 array"))?;
        let times = times
            .as_slice_mut()
            .map_err(|_| PyValueError::new_err("times must be a C-contiguous float64 array"))?;
        py.detach(|| each_batch!(&self.inner, b, r => b.observe(|t| r.sample(t), out, times)));
        Ok(())
    }

    /// Start robot `i` over: a new robot of the scenario with noise seed `seed`, in state (q,
    /// v) at time 0 (default: the scenario's initial state).
    #[pyo3(signature = (i, seed, q = None, v = None))]
    fn reset_env(
        &mut self,
        i: i64,
        seed: u64,
        q: Option<Vec<f64>>,
        v: Option<Vec<f64>>,
    ) -> PyResult<()> {
        let i = self.index(i)?;
        match &mut self.inner {
            Batch::Unicycle(b, _) => {
                let p = plant_of(&self.scenario, seed, Scenario::build_plant)?;
                b.replace(i, started(p, q, v)?);
            }
            Batch::Car(b, _) => {
                let p = plant_of(&self.scenario, seed, Scenario::build_car_plant)?;
                b.replace(i, started(p, q, v)?);
            }
        }
        Ok(())
    }

    /// Set the tracking task `step_task` runs (the action box, the period and its substeps,
    /// the reward weights, the termination bound and the episode length) and allocate the
    /// arrays it writes into (`outputs`).
    #[pyo3(signature = (torque_limit, period, substeps, weights, max_error, steps_per_episode))]
    #[allow(clippy::too_many_arguments)]
    fn set_task(
        &mut self,
        py: Python<'_>,
        torque_limit: f64,
        period: f64,
        substeps: usize,
        weights: [f64; 3],
        max_error: f64,
        steps_per_episode: u64,
    ) -> PyResult<()> {
        for (name, x) in [
            ("torque_limit", torque_limit),
            ("period", period),
            ("max_error", max_error),
        ] {
            crate::validate::positive(name, x).map_err(to_py)?;
        }
        for (i, w) in weights.iter().enumerate() {
            crate::validate::non_negative(&format!("weights[{i}]"), *w).map_err(to_py)?;
        }
        if substeps == 0 || steps_per_episode == 0 {
            return Err(PyValueError::new_err(
                "substeps and steps_per_episode must be >= 1",
            ));
        }
        let (n, dim) = (self.len(), self.dim());
        let task = TrackingTask {
            torque_limit,
            period,
            substeps,
            weights,
            max_error,
            steps_per_episode,
        };
        let out = Outputs {
            obs: PyArray2::zeros(py, [n, dim + 4], false).unbind(),
            reward: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::from_vec(py, vec![false; n]).unbind(),
            truncated: PyArray1::from_vec(py, vec![false; n]).unbind(),
            times: PyArray1::zeros(py, n, false).unbind(),
            position: PyArray1::zeros(py, n, false).unbind(),
            diverged: PyArray1::from_vec(py, vec![false; n]).unbind(),
            q: PyArray2::zeros(py, [n, dim], false).unbind(),
            steps: PyArray1::zeros(py, n, false).unbind(),
        };
        self.task = Some((task, out));
        Ok(())
    }

    /// The arrays `step_task` writes into (the same objects every step): a dict of obs
    /// (num_envs, observation_size), reward, terminated, truncated, time, position_error,
    /// diverged, q (num_envs, n) and steps.
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (_, o) = self.task.as_ref().ok_or_else(no_task)?;
        let d = PyDict::new(py);
        d.set_item("obs", o.obs.bind(py))?;
        d.set_item("reward", o.reward.bind(py))?;
        d.set_item("terminated", o.terminated.bind(py))?;
        d.set_item("truncated", o.truncated.bind(py))?;
        d.set_item("time", o.times.bind(py))?;
        d.set_item("position_error", o.position.bind(py))?;
        d.set_item("diverged", o.diverged.bind(py))?;
        d.set_item("q", o.q.bind(py))?;
        d.set_item("steps", o.steps.bind(py))?;
        Ok(d)
    }

    /// One step of the task on every robot (see `set_task`): row i of `actions` (num_envs,
    /// 2) clipped to the action box and held for one period, unless `fresh[i]` (just reset:
    /// not stepped, reward 0, not done); then observations, rewards, terminations and
    /// truncations into `outputs()`.
    fn step_task(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f64>,
        fresh: PyReadonlyArray1<'_, bool>,
    ) -> PyResult<()> {
        let n = self.len();
        let actions = rows_of("actions", &actions, n, 2)?;
        let fresh = fresh
            .as_slice()
            .map_err(|_| PyValueError::new_err("fresh must be a contiguous bool array"))?;
        let (task, o) = self.task.as_ref().ok_or_else(no_task)?;
        let task = *task;
        let (mut obs, mut reward) = (o.obs.bind(py).readwrite(), o.reward.bind(py).readwrite());
        let (mut terminated, mut truncated) = (
            o.terminated.bind(py).readwrite(),
            o.truncated.bind(py).readwrite(),
        );
        let (mut times, mut position) = (
            o.times.bind(py).readwrite(),
            o.position.bind(py).readwrite(),
        );
        let (mut diverged, mut q) = (o.diverged.bind(py).readwrite(), o.q.bind(py).readwrite());
        let mut steps = o.steps.bind(py).readwrite();
        let bad = |_| PyValueError::new_err("the task's output arrays must stay contiguous");
        let out = TaskOutputs {
            obs: obs.as_slice_mut().map_err(bad)?,
            reward: reward.as_slice_mut().map_err(bad)?,
            terminated: terminated.as_slice_mut().map_err(bad)?,
            truncated: truncated.as_slice_mut().map_err(bad)?,
            times: times.as_slice_mut().map_err(bad)?,
            position: position.as_slice_mut().map_err(bad)?,
            diverged: diverged.as_slice_mut().map_err(bad)?,
            q: q.as_slice_mut().map_err(bad)?,
            steps: steps.as_slice_mut().map_err(bad)?,
        };
        let inner = &mut self.inner;
        py.detach(
            || each_batch!(inner, b, r => b.step_task(&task, actions, fresh, |t| r.sample(t), out)),
        )
        .map_err(to_py)
    }

    /// (num_envs,) which robots have diverged since their last reset.
    #[getter]
    fn diverged<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, each_batch!(&self.inner, b, _r => b.diverged()))
    }

    /// The true states: (q (num_envs, n), v (num_envs, 2)), copies.
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let (n, dim) = (self.len(), self.dim());
        let mut q = Vec::with_capacity(n * dim);
        let mut v = Vec::with_capacity(n * 2);
        each_batch!(&self.inner, b, _r => {
            for i in 0..n {
                let s = b.plant(i).state();
                q.extend_from_slice(s.q.as_slice());
                v.extend_from_slice(s.v.as_slice());
            }
        });
        let q = Array2::from_shape_vec((n, dim), q)
            .expect("n x dim")
            .into_pyarray(py);
        let v = Array2::from_shape_vec((n, 2), v)
            .expect("n x 2")
            .into_pyarray(py);
        PyTuple::new(py, [q.into_any(), v.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "PlantBatch({}num_envs={})",
            if self.scenario.is_car() {
                "robot=\"car\", "
            } else {
                ""
            },
            self.len()
        )
    }
}
