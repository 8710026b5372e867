//! Python bindings (feature "python"): the only file that knows pyo3. No control logic here:
//! arguments are converted, validated by the core, and results moved into numpy.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::config::{PaperSimulator, SimConfig};
use crate::error::Error;
use crate::input_map::InputMap;
use crate::integrate::Method;
use crate::log::Log;
use crate::plant::{PlantState, SinusoidalDisturbance};
use crate::rbf::PAPER_CENTERS;
use crate::reference::Reference;

create_exception!(
    _core,
    DivergenceError,
    PyRuntimeError,
    "The closed loop produced a non-finite state or one beyond the divergence bound."
);

/// Steps between two checks for Ctrl-C during a long run.
const SIGNAL_CHECK_EVERY: u64 = 20_000;

fn to_py(e: Error) -> PyErr {
    match e {
        Error::Divergence { .. } => DivergenceError::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}

fn fixed<const N: usize>(field: &str, v: Vec<f64>) -> PyResult<[f64; N]> {
    let got = v.len();
    v.try_into().map_err(|_| {
        to_py(Error::Length {
            field: field.into(),
            expected: N,
            got,
        })
    })
}

fn log_every_u64(log_every: i64) -> PyResult<u64> {
    if log_every < 1 {
        return Err(PyValueError::new_err(format!(
            "log_every must be >= 1, got {log_every}"
        )));
    }
    Ok(log_every as u64)
}

/// A recorded run; every field is a numpy array with one row per record.
#[pyclass(module = "nhtrack._core", frozen)]
pub struct Trajectory {
    #[pyo3(get)]
    t: Py<PyAny>,
    #[pyo3(get)]
    q: Py<PyAny>,
    #[pyo3(get)]
    q_ref: Py<PyAny>,
    #[pyo3(get)]
    v: Py<PyAny>,
    #[pyo3(get)]
    u: Py<PyAny>,
    #[pyo3(get)]
    u_star: Py<PyAny>,
    #[pyo3(get)]
    tau: Py<PyAny>,
    #[pyo3(get)]
    tau_applied: Py<PyAny>,
    #[pyo3(get)]
    weights: Py<PyAny>,
    #[pyo3(get)]
    psi_max: Py<PyAny>,
    len: usize,
}

fn rows(py: Python<'_>, data: Vec<f64>, n: usize, w: usize) -> PyResult<Py<PyAny>> {
    let a =
        Array2::from_shape_vec((n, w), data).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}

impl Trajectory {
    /// Move a log into numpy arrays (no element-wise copy).
    fn from_log(py: Python<'_>, log: Log, nodes: usize) -> PyResult<Self> {
        let n = log.len();
        let nw = log.n_weights();
        let outputs = nw.checked_div(nodes).unwrap_or(0);
        let weights = Array3::from_shape_vec((n, nodes, outputs), log.weights)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(Self {
            t: Array1::from_vec(log.t).into_pyarray(py).into_any().unbind(),
            q: rows(py, log.q, n, 3)?,
            q_ref: rows(py, log.q_ref, n, 3)?,
            v: rows(py, log.v, n, 2)?,
            u: rows(py, log.u, n, 2)?,
            u_star: rows(py, log.u_star, n, 2)?,
            tau: rows(py, log.tau, n, 2)?,
            tau_applied: rows(py, log.tau_applied, n, 2)?,
            weights: weights.into_pyarray(py).into_any().unbind(),
            psi_max: Array1::from_vec(log.psi_max)
                .into_pyarray(py)
                .into_any()
                .unbind(),
            len: n,
        })
    }
}

#[pymethods]
impl Trajectory {
    fn __len__(&self) -> usize {
        self.len
    }

    fn __repr__(&self) -> String {
        format!("Trajectory({} records)", self.len)
    }
}

/// The state of a simulator: q, v and the weights W (l x 2).
#[pyclass(module = "nhtrack._core", frozen)]
pub struct State {
    #[pyo3(get)]
    q: Py<PyAny>,
    #[pyo3(get)]
    v: Py<PyAny>,
    #[pyo3(get)]
    weights: Py<PyAny>,
}

#[pymethods]
impl State {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "State(q={}, v={})",
            self.q.bind(py).repr()?,
            self.v.bind(py).repr()?
        ))
    }
}

/// The paper's closed loop (Section 4), every number overridable by keyword.
#[pyclass(module = "nhtrack._core")]
pub struct Simulator {
    config: SimConfig,
    inner: PaperSimulator,
}

#[pymethods]
impl Simulator {
    #[new]
    #[pyo3(signature = (
        *,
        mass = 0.5,
        inertia = 0.5,
        wheel_radius = 0.1,
        half_axle = 1.0,
        radius = 2.0,
        rate = 1.0,
        q1 = 10.0,
        q2 = vec![10.0, 10.0],
        r1 = 0.01,
        r2 = 0.01,
        k1 = 10.0,
        k2 = 10.0,
        gamma = 10.0,
        leakage = 0.0,
        boundary_layer = None,
        centers = PAPER_CENTERS.to_vec(),
        width = 1.0,
        input_map = "paper",
        q0 = vec![3.0, 0.0, 0.5],
        v0 = vec![0.0, 0.0],
        integrator = "rk4",
        disturbance_amplitude = vec![0.0, 0.0],
        disturbance_frequency = vec![0.0, 0.0],
        disturbance_phase = vec![0.0, 0.0],
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        mass: f64,
        inertia: f64,
        wheel_radius: f64,
        half_axle: f64,
        radius: f64,
        rate: f64,
        q1: f64,
        q2: Vec<f64>,
        r1: f64,
        r2: f64,
        k1: f64,
        k2: f64,
        gamma: f64,
        leakage: f64,
        boundary_layer: Option<f64>,
        centers: Vec<f64>,
        width: f64,
        input_map: &str,
        q0: Vec<f64>,
        v0: Vec<f64>,
        integrator: &str,
        disturbance_amplitude: Vec<f64>,
        disturbance_frequency: Vec<f64>,
        disturbance_phase: Vec<f64>,
    ) -> PyResult<Self> {
        let input_map = match input_map.to_ascii_lowercase().as_str() {
            "paper" => InputMap::Paper,
            "error" => InputMap::Error,
            other => {
                return Err(PyValueError::new_err(format!(
                    "input_map: unknown value {other:?}; expected \"paper\" or \"error\""
                )))
            }
        };
        let disturbance = SinusoidalDisturbance::new(
            fixed("disturbance_amplitude", disturbance_amplitude)?,
            fixed("disturbance_frequency", disturbance_frequency)?,
            fixed("disturbance_phase", disturbance_phase)?,
        )
        .map_err(to_py)?;
        let config = SimConfig {
            mass,
            inertia,
            wheel_radius,
            half_axle,
            disturbance,
            radius,
            rate,
            q1,
            q2: fixed("q2", q2)?,
            r1,
            r2,
            k1,
            k2,
            gamma,
            leakage,
            boundary_layer,
            centers,
            width,
            input_map,
            q0: fixed("q0", q0)?,
            v0: fixed("v0", v0)?,
            method: Method::parse("integrator", integrator).map_err(to_py)?,
        };
        let inner = config.build().map_err(to_py)?;
        Ok(Self { config, inner })
    }

    /// The paper's simulation, Section 4.
    #[staticmethod]
    fn paper() -> PyResult<Self> {
        let config = SimConfig::paper();
        let inner = config.build().map_err(to_py)?;
        Ok(Self { config, inner })
    }

    /// Simulate from the current time to `t_end` [s] with RK4 (or Euler) step `dt`, recording
    /// every `log_every` steps and the start. The GIL is released; Ctrl-C stops the run.
    #[pyo3(signature = (t_end, dt = 1e-3, log_every = 1))]
    fn run(&mut self, py: Python<'_>, t_end: f64, dt: f64, log_every: i64) -> PyResult<Trajectory> {
        let log_every = log_every_u64(log_every)?;
        let mut log = self.inner.new_log(t_end, dt, log_every).map_err(to_py)?;
        let mut pending: Option<PyErr> = None;
        let inner = &mut self.inner;
        let result = py.detach(|| {
            inner.run_into_with(t_end, dt, log_every, &mut log, SIGNAL_CHECK_EVERY, || {
                match Python::attach(|py| py.check_signals()) {
                    Ok(()) => false,
                    Err(e) => {
                        pending = Some(e);
                        true
                    }
                }
            })
        });
        match result {
            Ok(()) => Trajectory::from_log(
                py,
                log,
                self.inner.system().tracker.controller.network().nodes(),
            ),
            Err(Error::Interrupted { .. }) => {
                Err(pending.unwrap_or_else(|| PyRuntimeError::new_err("interrupted")))
            }
            Err(e) => Err(to_py(e)),
        }
    }

    /// Advance one step of size `dt` [s].
    #[pyo3(signature = (dt = 1e-3))]
    fn step(&mut self, dt: f64) -> PyResult<()> {
        self.inner.step(dt).map(|_| ()).map_err(to_py)
    }

    /// Back to the initial state, weights and time.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Current time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// Current q (3,), v (2,) and weights (l, 2) as numpy arrays (copies).
    #[getter]
    fn state(&self, py: Python<'_>) -> PyResult<State> {
        let s = self.inner.state();
        let nodes = self.nodes();
        let w = self.inner.weights().to_vec();
        Ok(State {
            q: PyArray1::from_slice(py, s.q.as_slice()).into_any().unbind(),
            v: PyArray1::from_slice(py, s.v.as_slice()).into_any().unbind(),
            weights: rows(py, w, nodes, 2)?,
        })
    }

    /// Number of RBF nodes l.
    #[getter]
    fn nodes(&self) -> usize {
        self.inner.system().tracker.controller.network().nodes()
    }

    /// Overwrite the state (q, v, and optionally weights (l, 2) and time).
    #[pyo3(signature = (q, v, weights = None, time = None))]
    fn set_state(
        &mut self,
        q: Vec<f64>,
        v: Vec<f64>,
        weights: Option<Vec<Vec<f64>>>,
        time: Option<f64>,
    ) -> PyResult<()> {
        let q = fixed::<3>("q", q)?;
        let v = fixed::<2>("v", v)?;
        let nodes = self.nodes();
        let w = match weights {
            None => self.inner.weights().to_vec(),
            Some(rows) => {
                if rows.len() != nodes || rows.iter().any(|r| r.len() != 2) {
                    return Err(PyValueError::new_err(format!(
                        "weights must have shape ({nodes}, 2)"
                    )));
                }
                rows.concat()
            }
        };
        let t = time.unwrap_or(self.inner.time());
        self.inner
            .set_state(PlantState::new(q.into(), v.into()), &w, t)
            .map_err(to_py)
    }

    /// Evaluate the control law at the current state without stepping: a dict with tau,
    /// weight_rate (l, 2), u, u_star, u_star_dot, x, x_dot, x_e, p_xe, cross, q_ref, psi.
    fn evaluate<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = self.inner.evaluate().map_err(to_py)?;
        let s = e.signals;
        let d = PyDict::new(py);
        let vec = |x: &[f64]| PyArray1::from_slice(py, x);
        d.set_item("tau", vec(e.output.tau.as_slice()))?;
        d.set_item("psi_max", e.output.psi_max)?;
        d.set_item("u", vec(s.u.as_slice()))?;
        d.set_item("u_star", vec(s.plan.u_star.as_slice()))?;
        d.set_item("u_star_dot", vec(s.plan.u_star_dot.as_slice()))?;
        d.set_item("x", vec(s.x.as_slice()))?;
        d.set_item("x_dot", vec(s.x_dot.as_slice()))?;
        d.set_item("x_e", vec(s.plan.x_e.as_slice()))?;
        d.set_item("p_xe", vec(s.plan.p_xe.as_slice()))?;
        d.set_item("cross", vec(s.plan.cross.as_slice()))?;
        let t = self.inner.time();
        let q_ref = self.inner.system().tracker.reference.sample(t).q;
        d.set_item("q_ref", vec(q_ref.as_slice()))?;
        let nodes = self.nodes();
        let deriv = self.inner.last_derivative();
        d.set_item("state_rate", vec(&deriv[..PlantState::DIM]))?;
        d.set_item(
            "weight_rate",
            rows(py, deriv[PlantState::DIM..].to_vec(), nodes, 2)?,
        )?;
        d.set_item(
            "psi",
            vec(self.inner.system().tracker.controller.last_activations()),
        )?;
        Ok(d)
    }

    /// The settings this simulator was built with.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.config;
        let d = PyDict::new(py);
        d.set_item("mass", c.mass)?;
        d.set_item("inertia", c.inertia)?;
        d.set_item("wheel_radius", c.wheel_radius)?;
        d.set_item("half_axle", c.half_axle)?;
        d.set_item("radius", c.radius)?;
        d.set_item("rate", c.rate)?;
        d.set_item("q1", c.q1)?;
        d.set_item("q2", c.q2.to_vec())?;
        d.set_item("r1", c.r1)?;
        d.set_item("r2", c.r2)?;
        d.set_item("k1", c.k1)?;
        d.set_item("k2", c.k2)?;
        d.set_item("gamma", c.gamma)?;
        d.set_item("leakage", c.leakage)?;
        d.set_item("boundary_layer", c.boundary_layer)?;
        d.set_item("centers", c.centers.clone())?;
        d.set_item("width", c.width)?;
        d.set_item(
            "input_map",
            match c.input_map {
                InputMap::Error => "error",
                _ => "paper",
            },
        )?;
        d.set_item("q0", c.q0.to_vec())?;
        d.set_item("v0", c.v0.to_vec())?;
        d.set_item("integrator", c.method.name())?;
        d.set_item(
            "disturbance_amplitude",
            c.disturbance.amplitude.as_slice().to_vec(),
        )?;
        d.set_item(
            "disturbance_frequency",
            c.disturbance.frequency.as_slice().to_vec(),
        )?;
        d.set_item("disturbance_phase", c.disturbance.phase.as_slice().to_vec())?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulator(time={}, nodes={}, integrator={:?})",
            self.inner.time(),
            self.nodes(),
            self.config.method.name()
        )
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("PAPER_CENTERS", PAPER_CENTERS.to_vec())?;
    m.add("DivergenceError", m.py().get_type::<DivergenceError>())?;
    m.add_class::<Simulator>()?;
    m.add_class::<Trajectory>()?;
    m.add_class::<State>()?;
    Ok(())
}
