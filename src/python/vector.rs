//! `PlantBatch`: many copies of a scenario's robot stepped in one call (the engine of
//! `nhtrack.gym.TrackingVectorEnv`).

use nalgebra::{SVector, Vector2};
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyIndexError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::batch::lanes_engine;
use super::convert::{fixed, integer_of, positive_int, real, real_vec, type_name};
use super::errors::to_py;
use super::keywords::{name_keyword, scenario_arg};
use super::scenario::PyScenario;
use crate::plant::{CarDynamics, Plant, PlantState, UnicycleDynamics};
use crate::reference::car::CarReference;
use crate::reference::{ChainedReference, RefSample};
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

/// The tracking observation of one robot (as `TrackingEnv` and `PlantBatch.step_task` build
/// it): q (3 numbers, the car's 4) and v (2) measured, q_d and v_d the reference's. Returns
/// ([e_long, e_lat, e_theta, (e_phi), v1, v2, v1d, v2d], the position error's norm [m]); the
/// heading error is wrapped to (-pi, pi].
#[pyfunction]
pub(crate) fn tracking_observation<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    vd: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
    use crate::sim::vector::tracking_observation as observe;
    let (q, qd) = (real_vec("q", q)?, real_vec("qd", qd)?);
    let (v, vd) = (
        fixed::<2>("v", real_vec("v", v)?)?,
        fixed::<2>("vd", real_vec("vd", vd)?)?,
    );
    if qd.len() != q.len() {
        return Err(to_py(crate::Error::Length {
            field: "qd".into(),
            expected: q.len(),
            got: qd.len(),
        }));
    }
    fn sample<const N: usize>(qd: &[f64], vd: [f64; 2]) -> RefSample<N> {
        RefSample {
            q: SVector::from_column_slice(qd),
            v: vd.into(),
            v_dot: Vector2::zeros(),
        }
    }
    let mut out = vec![0.0; q.len() + 4];
    let p = match q.len() {
        3 => observe(&q, &v, &sample::<3>(&qd, vd), &mut out),
        4 => observe(&q, &v, &sample::<4>(&qd, vd), &mut out),
        n => {
            return Err(PyValueError::new_err(format!(
                "q must have 3 numbers (the unicycle) or 4 (the car), got {n}"
            )))
        }
    };
    Ok((out.into_pyarray(py), p))
}

/// `num_envs` copies of a scenario's robot (default: the paper's), each with its own noise
/// seed, state and clock, stepped together under a batch of held torques in one call (the GIL
/// released for 64 robots or more). Copy i is stepped exactly as a `Plant` of the scenario
/// with `simulation.seed` = `seeds[i]` would be, bit for bit. One thread at a time: a call
/// from another thread while a batch is being stepped raises RuntimeError (already borrowed).
///
/// `seeds` (default: the scenario's seed plus i) seed each copy's disturbance noise and sensor
/// model. Keyword arguments override single numbers, as for `Plant`.
#[pyclass(module = "nhtrack._core")]
pub struct PlantBatch {
    scenario: Scenario,
    inner: Batch,
    seeds: Vec<u64>,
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

impl Outputs {
    /// The arrays as slices for one call to write.
    ///
    /// # Safety
    ///
    /// As [`output`]: no other borrow of the arrays may be alive while the slices are.
    unsafe fn view<'a>(&'a self, py: Python<'a>) -> PyResult<TaskOutputs<'a>> {
        // SAFETY: the caller's promise; each array is taken once
        unsafe {
            Ok(TaskOutputs {
                obs: output(self.obs.bind(py))?,
                reward: output(self.reward.bind(py))?,
                terminated: output(self.terminated.bind(py))?,
                truncated: output(self.truncated.bind(py))?,
                times: output(self.times.bind(py))?,
                position: output(self.position.bind(py))?,
                diverged: output(self.diverged.bind(py))?,
                q: output(self.q.bind(py))?,
                steps: output(self.steps.bind(py))?,
            })
        }
    }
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

/// A noise seed: an integer in [0, 2^64), else an error naming `name`.
fn seed_of(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    let Some(i) = integer_of(v) else {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an integer, got {}",
            type_name(v)
        )));
    };
    i.extract::<u64>().map_err(|_| {
        PyValueError::new_err(format!("{name} must be an integer in [0, 2**64), got {v}"))
    })
}

/// An argument as `rows` x `cols` float64 numbers (any array-like numpy converts), copied, or
/// an error naming `name` and the shape it needs.
fn float_rows(name: &str, v: &Bound<'_, PyAny>, rows: usize, cols: usize) -> PyResult<Vec<f64>> {
    // an array of the right kind already (a step's usual argument): read as it is (a
    // subclass, such as a masked array, goes through the check below)
    let exact = v.is_exact_instance_of::<numpy::PyUntypedArray>();
    if let (true, Ok(a)) = (exact, v.cast::<PyArray2<f64>>()) {
        if a.shape() == [rows, cols] {
            if let Some(values) = copied(a) {
                return Ok(values);
            }
        }
    }
    // real numbers only, checked by the package's own check (one rule and one message for
    // the environments and the batch): numpy's cast to float64 would drop an imaginary part
    // (with a warning), read the text "1.5" as a number, None as NaN and a masked array's
    // hidden values as numbers
    let expected = format!("an array of {{kind}} of shape ({rows}, {cols})");
    let raw = v
        .py()
        .import("nhtrack._checks")?
        .call_method1("real_array", (v, name, expected))?;
    // a new C-ordered, aligned array (numpy's ascontiguousarray would keep a misaligned one,
    // and make a scalar 1-d)
    let kwargs = PyDict::new(v.py());
    kwargs.set_item("dtype", "float64")?;
    kwargs.set_item("order", "C")?;
    let a = v
        .py()
        .import("numpy")?
        .call_method("array", (raw,), Some(&kwargs))?;
    let a = a.cast_into::<numpy::PyUntypedArray>()?;
    if a.shape() != [rows, cols] {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({rows}, {cols}), got {}",
            shape_text(a.shape())
        )));
    }
    let a = a.cast_into::<PyArray2<f64>>()?;
    let values = a.readonly().as_slice()?.to_vec();
    Ok(values)
}

/// The numbers of a C-contiguous array, copied; None for another layout.
///
/// The array is read and copied at once with the GIL held, without rust-numpy's borrow
/// tracking (about 0.3 us per array, much of a step of a few robots): no Python code runs
/// meanwhile, and this crate holds no mutable borrow of an argument.
fn copied<T: numpy::Element + Copy, D: numpy::ndarray::Dimension>(
    a: &Bound<'_, numpy::PyArray<T, D>>,
) -> Option<Vec<T>> {
    if !a.is_c_contiguous() {
        return None;
    }
    // SAFETY: see above: under the GIL, no mutable borrow of `a` is alive while it is copied.
    unsafe { a.as_slice() }.ok().map(<[T]>::to_vec)
}

/// `f`, with the GIL released when the batch is large enough for other threads to gain from
/// it (releasing and taking it back costs about as much as stepping a robot).
fn detached<T: Send>(py: Python<'_>, n: usize, f: impl FnOnce() -> T + Send) -> T {
    if n >= 64 {
        py.detach(f)
    } else {
        f()
    }
}

/// An argument as `n` booleans (a numpy bool array or a sequence of bools), copied.
fn flags(name: &str, v: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<bool>> {
    let values: Vec<bool> = if let Ok(a) = v.cast::<PyArray1<bool>>() {
        match copied(a) {
            Some(values) => values,
            None => a.readonly().as_array().to_vec(),
        }
    } else {
        v.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{name} must be a bool array of shape ({n},), got {}",
                type_name(v)
            ))
        })?
    };
    if values.len() != n {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({n},), got ({},)",
            values.len()
        )));
    }
    Ok(values)
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `p` at time `t` in (q, v), each defaulting to where `p` is.
fn started<P: Plant<N>, const N: usize>(
    mut p: PlantSimulator<P, N>,
    q: Option<Vec<f64>>,
    v: Option<Vec<f64>>,
    t: f64,
) -> PyResult<PlantSimulator<P, N>> {
    if q.is_none() && v.is_none() && t == p.time() {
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
    p.set_state(PlantState::new(q, v), t).map_err(to_py)?;
    Ok(p)
}

fn no_task() -> PyErr {
    PyValueError::new_err("no task: call set_task(...) first")
}

/// One of the task's output arrays as a slice for this step to write, after checking that it
/// is still writeable and C-contiguous.
///
/// The arrays are the batch's own (made by `set_task`, handed out by `outputs()`) and are
/// taken once per step after the inputs are copied, so rust-numpy's borrow tracking (about
/// 0.3 us per array, the larger part of a step of a few robots) is not asked. Python threads
/// that read an array while a step writes it see a step half done, as with any array another
/// thread writes.
///
/// # Safety
///
/// No other borrow of the array may be alive while the slice is.
#[allow(clippy::mut_from_ref)]
unsafe fn output<'a, T: numpy::Element, D: numpy::ndarray::Dimension>(
    a: &'a Bound<'_, numpy::PyArray<T, D>>,
) -> PyResult<&'a mut [T]> {
    // SAFETY: `as_array_ptr` points to the live array `a` holds, whose fields numpy gives.
    let flags =
        unsafe { (*numpy::npyffi::objects::_PyArray_GET_ITEM_DATA(a.as_array_ptr())).flags };
    if flags & numpy::npyffi::NPY_ARRAY_WRITEABLE == 0 {
        return Err(PyValueError::new_err(
            "the arrays of outputs() must stay writeable",
        ));
    }
    let contiguous = || PyValueError::new_err("the arrays of outputs() must stay contiguous");
    if !a.is_c_contiguous() {
        return Err(contiguous());
    }
    // SAFETY: the caller's promise: no other borrow of the array is alive.
    unsafe { a.as_slice_mut() }.map_err(|_| contiguous())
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

    fn index(&self, i: &Bound<'_, PyAny>) -> PyResult<usize> {
        let n = self.len();
        let Some(k) = integer_of(i) else {
            return Err(PyTypeError::new_err(format!(
                "i must be an integer, got {}",
                type_name(i)
            )));
        };
        match k.extract::<i64>() {
            Ok(k) if (0..n as i64).contains(&k) => Ok(k as usize),
            _ => Err(PyIndexError::new_err(format!(
                "index {i}: the batch has {n} robots"
            ))),
        }
    }

    /// Robot `i` started over with noise seed `seed`, in (q, v) at time `t`.
    fn restart(
        &mut self,
        i: usize,
        seed: u64,
        q: Option<Vec<f64>>,
        v: Option<Vec<f64>>,
        t: f64,
    ) -> PyResult<()> {
        match &mut self.inner {
            Batch::Unicycle(b, _) => {
                let p = plant_of(&self.scenario, seed, Scenario::build_plant)?;
                b.replace(i, started(p, q, v, t)?);
            }
            Batch::Car(b, _) => {
                let p = plant_of(&self.scenario, seed, Scenario::build_car_plant)?;
                b.replace(i, started(p, q, v, t)?);
            }
        }
        self.seeds[i] = seed;
        Ok(())
    }

    fn build(scenario: Scenario, n: usize, seeds: Vec<u64>) -> PyResult<Self> {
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
        debug_assert_eq!(seeds.len(), n);
        Ok(PlantBatch {
            scenario,
            inner,
            seeds,
            task: None,
        })
    }
}

/// What a pickled PlantBatch carries: its scenario and seeds, each robot's [q, v], time, held
/// torque and divergence flag, and its task with the step counts.
type BatchPickle = (
    Vec<u64>,
    Vec<f64>,
    Vec<f64>,
    Vec<f64>,
    Vec<bool>,
    Option<(f64, f64, usize, [f64; 3], f64, u64, Vec<u64>)>,
);

#[pymethods]
impl PlantBatch {
    #[new]
    #[pyo3(signature = (scenario = None, num_envs = None, seeds = None, **overrides))]
    fn new(
        scenario: Option<&Bound<'_, PyAny>>,
        num_envs: Option<&Bound<'_, PyAny>>,
        seeds: Option<&Bound<'_, PyAny>>,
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
            None => (0..n as u64)
                .map(|i| scenario.simulation.seed.wrapping_add(i))
                .collect(),
            Some(s) => {
                let items: Vec<Bound<'_, PyAny>> =
                    s.try_iter().and_then(|it| it.collect()).map_err(|_| {
                        PyTypeError::new_err(format!(
                            "seeds must be a sequence of num_envs = {n} integers, got {}",
                            type_name(s)
                        ))
                    })?;
                if items.len() != n {
                    return Err(PyValueError::new_err(format!(
                        "seeds must have num_envs = {n} entries, got {}",
                        items.len()
                    )));
                }
                items
                    .iter()
                    .enumerate()
                    .map(|(i, x)| seed_of(&format!("seeds[{i}]"), x))
                    .collect::<PyResult<_>>()?
            }
        };
        Self::build(scenario, n, seeds)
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

    /// (num_envs,) each robot's noise seed.
    #[getter]
    fn seeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_slice(py, &self.seeds)
    }

    /// Hold row i of `tau` (num_envs, 2) [N m] (after the torque limit) on robot i for `dt`
    /// [s] in `substeps` equal steps of the scenario's integrator. A robot that diverges is
    /// flagged in `diverged` and left at its last finite state; the others go on. With
    /// `active` (num_envs,) bool, only the robots where it is true are stepped (the other rows
    /// of `tau` are not read). `lanes` ("auto" or None, "off", 1, 4 or 8) sets how many
    /// unicycles that integrate with RK4 one instruction steps, as for `run_batch`: the
    /// numbers are the same for every value.
    #[pyo3(signature = (tau, dt, substeps = None, active = None, lanes = None))]
    fn step(
        &mut self,
        py: Python<'_>,
        tau: &Bound<'_, PyAny>,
        dt: &Bound<'_, PyAny>,
        substeps: Option<&Bound<'_, PyAny>>,
        active: Option<&Bound<'_, PyAny>>,
        lanes: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let engine = lanes_engine(lanes)?;
        let dt = real("dt", dt)?;
        let substeps = match substeps {
            None => 1,
            Some(n) => usize::try_from(positive_int("substeps", n)?).unwrap_or(usize::MAX),
        };
        let n = self.len();
        let tau = float_rows("tau", tau, n, 2)?;
        let active = active.map(|a| flags("active", a, n)).transpose()?;
        let active = active.as_deref();
        detached(py, n, || match &mut self.inner {
            Batch::Unicycle(b, _) => b.step_with(engine, &tau, dt, substeps, active),
            Batch::Car(b, _) => b.step(&tau, dt, substeps, active),
        })
        .map_err(to_py)
    }

    /// Write each robot's tracking observation (its measurement against the reference at its
    /// time) into the rows of `out` (num_envs, observation_size) and its time into `times`
    /// (num_envs,), both C-contiguous float64: [e_long, e_lat, e_theta, (e_phi), v1, v2, v1d,
    /// v2d], as `TrackingEnv`.
    fn observe(
        &self,
        py: Python<'_>,
        out: &Bound<'_, PyAny>,
        times: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let (n, width) = (self.len(), self.dim() + 4);
        let target = |name: &str, v: &Bound<'_, PyAny>, shape: &[usize]| -> PyResult<()> {
            let a = v.cast::<numpy::PyUntypedArray>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{name} must be a float64 numpy array of shape {}, got {}",
                    shape_text(shape),
                    type_name(v)
                ))
            })?;
            let float64 = a.dtype().is_equiv_to(&numpy::dtype::<f64>(v.py()));
            if a.shape() != shape || !a.is_c_contiguous() || !float64 {
                return Err(PyValueError::new_err(format!(
                    "{name} must be a C-contiguous float64 array of shape {}, got {} of shape {}",
                    shape_text(shape),
                    a.dtype(),
                    shape_text(a.shape())
                )));
            }
            Ok(())
        };
        target("out", out, &[n, width])?;
        target("times", times, &[n])?;
        let not_writeable = |name: &str| PyValueError::new_err(format!("{name} must be writeable"));
        let out = out.cast::<PyArray2<f64>>()?;
        let times = times.cast::<PyArray1<f64>>()?;
        let mut out = out.try_readwrite().map_err(|_| not_writeable("out"))?;
        let mut times = times.try_readwrite().map_err(|_| not_writeable("times"))?;
        let out = out.as_slice_mut().map_err(|_| not_writeable("out"))?;
        let times = times.as_slice_mut().map_err(|_| not_writeable("times"))?;
        py.detach(|| each_batch!(&self.inner, b, r => b.observe(|t| r.sample(t), out, times)));
        Ok(())
    }

    /// Start robot `i` over: a new robot of the scenario with noise seed `seed`, in state (q,
    /// v) at time 0 (default: the scenario's initial state).
    #[pyo3(signature = (i, seed, q = None, v = None))]
    fn reset_env(
        &mut self,
        i: &Bound<'_, PyAny>,
        seed: &Bound<'_, PyAny>,
        q: Option<&Bound<'_, PyAny>>,
        v: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let i = self.index(i)?;
        let seed = seed_of("seed", seed)?;
        let q = q.map(|q| real_vec("q", q)).transpose()?;
        let v = v.map(|v| real_vec("v", v)).transpose()?;
        self.restart(i, seed, q, v, 0.0)
    }

    /// Set the tracking task `step_task` runs (the action box [N m], the period [s] and its
    /// substeps, the reward weights (position, heading, torque), the termination bound [m]
    /// and the episode length in steps) and allocate the arrays it writes into (`outputs`).
    #[pyo3(signature = (torque_limit, period, substeps, weights, max_error, steps_per_episode))]
    #[allow(clippy::too_many_arguments)]
    fn set_task(
        &mut self,
        py: Python<'_>,
        torque_limit: &Bound<'_, PyAny>,
        period: &Bound<'_, PyAny>,
        substeps: &Bound<'_, PyAny>,
        weights: &Bound<'_, PyAny>,
        max_error: &Bound<'_, PyAny>,
        steps_per_episode: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let positive = |name: &str, v: &Bound<'_, PyAny>| -> PyResult<f64> {
            crate::validate::positive(name, real(name, v)?).map_err(to_py)
        };
        let (torque_limit, period, max_error) = (
            positive("torque_limit", torque_limit)?,
            positive("period", period)?,
            positive("max_error", max_error)?,
        );
        let weights = real_vec("weights", weights)?;
        let weights: [f64; 3] = weights.try_into().map_err(|w: Vec<f64>| {
            PyValueError::new_err(format!("weights must be 3 numbers, got {}", w.len()))
        })?;
        for (i, w) in weights.iter().enumerate() {
            crate::validate::non_negative(&format!("weights[{i}]"), *w).map_err(to_py)?;
        }
        let substeps = positive_int("substeps", substeps)?;
        if substeps > 1_000_000 {
            return Err(PyValueError::new_err(format!(
                "substeps must be at most 1000000 per step, got {substeps}"
            )));
        }
        let task = TrackingTask {
            torque_limit,
            period,
            substeps: substeps as usize,
            weights,
            max_error,
            steps_per_episode: positive_int("steps_per_episode", steps_per_episode)?,
        };
        self.install_task(py, task, None)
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

    /// Copies of the task's outputs as a vector env returns them: (obs, reward, terminated,
    /// truncated, info), info a dict of time, q, position_error and diverged with a mask each
    /// (`_time`, ...: all true), every array new (obs the batch's own unless `copy_obs`).
    fn results<'py>(&self, py: Python<'py>, copy_obs: bool) -> PyResult<Bound<'py, PyTuple>> {
        fn copied_out<'py, T: numpy::Element + Copy, D: numpy::ndarray::Dimension>(
            py: Python<'py>,
            a: &Py<numpy::PyArray<T, D>>,
        ) -> PyResult<Bound<'py, PyAny>> {
            let a = a.bind(py);
            Ok(match copied(a) {
                // SAFETY (in `copied`): read under the GIL, no mutable borrow alive
                Some(values) => {
                    let flat = PyArray1::from_vec(py, values);
                    if a.ndim() == 1 {
                        flat.into_any()
                    } else {
                        flat.reshape(a.shape())?.into_any()
                    }
                }
                None => a.call_method0("copy")?,
            })
        }
        let (_, o) = self.task.as_ref().ok_or_else(no_task)?;
        let info = PyDict::new(py);
        info.set_item("time", copied_out(py, &o.times)?)?;
        info.set_item("q", copied_out(py, &o.q)?)?;
        info.set_item("position_error", copied_out(py, &o.position)?)?;
        info.set_item("diverged", copied_out(py, &o.diverged)?)?;
        let n = self.len();
        for key in ["_time", "_q", "_position_error", "_diverged"] {
            info.set_item(key, PyArray1::from_vec(py, vec![true; n]))?;
        }
        let obs = if copy_obs {
            copied_out(py, &o.obs)?
        } else {
            o.obs.bind(py).clone().into_any()
        };
        PyTuple::new(
            py,
            [
                obs,
                copied_out(py, &o.reward)?,
                copied_out(py, &o.terminated)?,
                copied_out(py, &o.truncated)?,
                info.into_any(),
            ],
        )
    }

    /// One step of the task on every robot (see `set_task`): row i of `actions` (num_envs,
    /// 2) clipped to the action box and held for one period, unless `fresh[i]` (just reset:
    /// not stepped, its action ignored, reward 0, not done); then observations, rewards,
    /// terminations and truncations into `outputs()`. A robot that diverged stays terminated
    /// until it is reset. `lanes` as for `step`. Returns whether some robot is now terminated
    /// or truncated (the next step's autoreset has work to do).
    #[pyo3(signature = (actions, fresh, lanes = None))]
    fn step_task(
        &mut self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        fresh: &Bound<'_, PyAny>,
        lanes: Option<Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let engine = lanes_engine(lanes)?;
        let n = self.len();
        // copies first: an input may be one of the output arrays
        let actions = float_rows("actions", actions, n, 2)?;
        let fresh = flags("fresh", fresh, n)?;
        let (task, o) = self.task.as_ref().ok_or_else(no_task)?;
        let task = *task;
        // SAFETY: the inputs were copied, and no Rust borrow of the arrays is alive
        let out = unsafe { o.view(py) }?;
        let inner = &mut self.inner;
        detached(py, n, || match inner {
            Batch::Unicycle(b, r) => {
                b.step_task_with(engine, &task, &actions, &fresh, |t| r.sample(t), out)
            }
            Batch::Car(b, r) => b.step_task(&task, &actions, &fresh, |t| r.sample(t), out),
        })
        .map_err(to_py)?;
        // SAFETY: the step's slices are gone; each flag array is read alone
        let done =
            |a: &Py<PyArray1<bool>>| unsafe { output(a.bind(py)) }.map(|s| s.contains(&true));
        Ok(done(&o.terminated)? || done(&o.truncated)?)
    }

    /// Write the rows of `outputs()` of the robots where `which` (num_envs,) is true as
    /// `step_task` writes a fresh robot's (one just reset with `reset_env`): its first
    /// observation, time, position error and configuration, not diverged, step count 0.
    /// Their rewards, terminations and truncations, and the rows of the other robots, are left
    /// as they are; nothing is stepped.
    fn observe_restarted(&self, py: Python<'_>, which: &Bound<'_, PyAny>) -> PyResult<()> {
        let which = flags("which", which, self.len())?;
        let (_, o) = self.task.as_ref().ok_or_else(no_task)?;
        // SAFETY: the input was copied, and no Rust borrow of the arrays is alive
        let out = unsafe { o.view(py) }?;
        match &self.inner {
            Batch::Unicycle(b, r) => b.observe_restarted(&which, |t| r.sample(t), out),
            Batch::Car(b, r) => b.observe_restarted(&which, |t| r.sample(t), out),
        }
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

    /// Pickle (and deep-copy) as the scenario, the seeds, each robot's state, time, held
    /// torque and divergence flag, and the task with its step counts: the copy continues bit
    /// for bit (the noise is a function of the seed and the time).
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (PyScenario, BatchPickle))> {
        let restore = py
            .import("nhtrack._core")?
            .getattr("_restore_plant_batch")?;
        let (mut states, mut times, mut held) = (Vec::new(), Vec::new(), Vec::new());
        let diverged = each_batch!(&self.inner, b, _r => {
            for i in 0..b.len() {
                let p = b.plant(i);
                let s = p.state();
                states.extend_from_slice(s.q.as_slice());
                states.extend_from_slice(s.v.as_slice());
                times.push(p.time());
                held.extend_from_slice(p.held_torque().as_slice());
            }
            b.diverged().to_vec()
        });
        let task = match &self.task {
            None => None,
            Some((t, o)) => Some((
                t.torque_limit,
                t.period,
                t.substeps,
                t.weights,
                t.max_error,
                t.steps_per_episode,
                o.steps.bind(py).to_vec()?,
            )),
        };
        let scenario = PyScenario {
            inner: self.scenario.clone(),
        };
        let state = (self.seeds.clone(), states, times, held, diverged, task);
        Ok((restore, (scenario, state)))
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

impl PlantBatch {
    /// Set `task` and allocate its outputs (with these step counts, else zeros).
    fn install_task(
        &mut self,
        py: Python<'_>,
        task: TrackingTask,
        steps: Option<Vec<u64>>,
    ) -> PyResult<()> {
        let (n, dim) = (self.len(), self.dim());
        let steps = match steps {
            Some(s) if s.len() == n => PyArray1::from_vec(py, s),
            _ => PyArray1::zeros(py, n, false),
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
            steps: steps.unbind(),
        };
        self.task = Some((task, out));
        Ok(())
    }
}

/// Rebuild a pickled PlantBatch (see `PlantBatch.__reduce__`).
#[pyfunction]
pub(crate) fn _restore_plant_batch(
    py: Python<'_>,
    scenario: PyRef<'_, PyScenario>,
    state: BatchPickle,
) -> PyResult<PlantBatch> {
    let (seeds, states, times, held, diverged, task) = state;
    let n = seeds.len();
    let mut b = PlantBatch::build(scenario.inner.clone(), n, seeds.clone())?;
    let width = b.dim() + 2;
    if states.len() != n * width || times.len() != n || held.len() != 2 * n || diverged.len() != n {
        return Err(PyValueError::new_err(
            "state: a pickled PlantBatch needs each robot's state, time, torque and flag",
        ));
    }
    for i in 0..n {
        let x = &states[i * width..(i + 1) * width];
        let (q, v) = (x[..width - 2].to_vec(), x[width - 2..].to_vec());
        b.restart(i, seeds[i], Some(q), Some(v), times[i])?;
        let tau = Vector2::new(held[2 * i], held[2 * i + 1]);
        each_batch!(&mut b.inner, e, _r => {
            e.plant_mut(i).set_held_torque(&tau).map_err(to_py)?;
            e.set_diverged(i, diverged[i]);
        });
    }
    if let Some((torque_limit, period, substeps, weights, max_error, steps_per_episode, steps)) =
        task
    {
        let task = TrackingTask {
            torque_limit,
            period,
            substeps,
            weights,
            max_error,
            steps_per_episode,
        };
        b.install_task(py, task, Some(steps))?;
    }
    Ok(b)
}
