//! `Simulator`: the continuous closed loop of a scenario, stepped or run from Python.

use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::batch::SIGNAL_CHECK_EVERY;
use super::convert::{fixed, positive_int, real, real_vec, rows, type_name, typed_result};
use super::errors::{divergence_with_trajectory, to_py};
use super::keywords::{name_keyword, scenario_arg};
use super::scenario::PyScenario;
use super::trajectory::{State, Trajectory};
use crate::control::AdaptiveController;
use crate::error::Error;
use crate::plant::PlantState;
use crate::reference::ChainedReference;
use crate::scenario::Scenario;
use crate::sim::dispatch::car::CarScenarioSimulator;
use crate::sim::dispatch::ScenarioSimulator;

/// The closed loop of either robot.
#[allow(clippy::large_enum_variant)] // one per Python object; the unicycle's is the common case
pub(crate) enum Loop {
    /// The unicycle (n = 3).
    Unicycle(ScenarioSimulator),
    /// The car (n = 4).
    Car(Box<CarScenarioSimulator>),
}

/// `$body` with `$s` bound to the loop's simulator, whichever robot it drives (the body is
/// compiled once per robot).
macro_rules! each_loop {
    ($inner:expr, $s:ident => $body:expr) => {
        match $inner {
            Loop::Unicycle($s) => $body,
            Loop::Car($s) => $body,
        }
    };
}

/// The closed loop of a scenario (default: the paper's Section 4); keyword arguments override
/// single numbers of it.
///
/// Keywords (the scenario key each sets): mass (robot.mass), inertia (robot.inertia),
/// wheel_radius (robot.wheel_radius), half_axle (robot.half_axle; the unicycle's), wheelbase,
/// steering_inertia (`robot.*`; the car's), radius (reference.radius),
/// rate (reference.rate), q1, q2, r1, r2 (`planner.*`), k1, k2, ki, gamma, leakage (`controller.*`),
/// boundary (controller.boundary, and switching = "boundary"), centers, width
/// (`controller.network.*`), input_map (controller.network.input), q0 (initial.q), v0
/// (initial.v), integrator (simulation.integrator), disturbance_amplitude,
/// disturbance_frequency, disturbance_phase (robot.disturbance.*). Scalars must be real
/// numbers; q2, q0, v0 and the disturbance's take 2, 3, 2 and 2 of them; k1 and k2 one number
/// (both channels) or two ([u1 channel, u2 channel]); None leaves a key as the scenario has it.
///
/// A car scenario (robot.kind = "car") gives the car's loop: q has 4 entries [x, y, theta,
/// phi]; set its keys with `Simulator(scenario.with_values({...}))`.
#[pyclass(module = "nhtrack._core")]
pub struct Simulator {
    pub(crate) scenario: Scenario,
    pub(crate) inner: Loop,
}

impl Simulator {
    /// The current weights.
    fn weights(&self) -> &[f64] {
        each_loop!(&self.inner, sim => sim.weights())
    }

    /// The continuous loop's entry points refuse a sampled-data scenario.
    fn continuous_only(&self) -> PyResult<()> {
        if self.scenario.simulation.mode == crate::scenario::ModeSpec::Sampled {
            return Err(PyValueError::new_err(
                "simulation.mode = \"sampled\": Simulator runs the continuous loop; use nhtrack.run_scenario(scenario)",
            ));
        }
        Ok(())
    }
}

pub(crate) fn build(scenario: Scenario) -> PyResult<Simulator> {
    let named = |e| match e {
        Error::Divergence { .. } => to_py(e),
        other => name_keyword(other.to_string()),
    };
    let inner = if scenario.is_car() {
        Loop::Car(Box::new(scenario.build_car().map_err(named)?))
    } else {
        Loop::Unicycle(scenario.build().map_err(named)?)
    };
    Ok(Simulator { scenario, inner })
}

#[pymethods]
impl Simulator {
    #[new]
    #[pyo3(signature = (scenario = None, **overrides))]
    fn new(
        scenario: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        build(scenario_arg("Simulator", scenario, overrides)?)
    }

    /// The paper's simulation, Section 4.
    #[staticmethod]
    fn paper() -> PyResult<Self> {
        build(Scenario::paper())
    }

    /// The car-like robot's default loop (`Scenario.car()`: the shipped lane change).
    #[staticmethod]
    fn car() -> PyResult<Self> {
        build(Scenario::car())
    }

    /// Simulate from the current time to `t_end` [s] with step `dt`, recording the start, the
    /// state before every `log_every`-th step and the final state at `t_end` (defaults: the
    /// scenario's `[simulation]`). The GIL is released; Ctrl-C stops the run.
    #[pyo3(signature = (t_end = None, dt = None, log_every = None))]
    fn run(
        &mut self,
        py: Python<'_>,
        t_end: Option<Bound<'_, PyAny>>,
        dt: Option<Bound<'_, PyAny>>,
        log_every: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Trajectory> {
        self.continuous_only()?;
        let sim = &self.scenario.simulation;
        let t_end = match t_end {
            None => sim.t_end,
            Some(v) => real("t_end", &v)?,
        };
        let dt = match dt {
            None => sim.dt,
            Some(v) => real("dt", &v)?,
        };
        let log_every = match log_every {
            None => sim.log_every,
            Some(v) => positive_int("log_every", &v)?,
        };
        let mut log =
            each_loop!(&self.inner, sim => sim.new_log(t_end, dt, log_every)).map_err(to_py)?;
        let mut pending: Option<PyErr> = None;
        let inner = &mut self.inner;
        let result = py.detach(|| {
            let interrupt = || match Python::attach(|py| py.check_signals()) {
                Ok(()) => false,
                Err(e) => {
                    pending = Some(e);
                    true
                }
            };
            match inner {
                Loop::Unicycle(sim) => crate::sim::dispatch::run_into_dispatched(
                    sim,
                    t_end,
                    dt,
                    log_every,
                    &mut log,
                    SIGNAL_CHECK_EVERY,
                    interrupt,
                ),
                Loop::Car(sim) => sim.run_into_with(
                    t_end,
                    dt,
                    log_every,
                    &mut log,
                    SIGNAL_CHECK_EVERY,
                    interrupt,
                ),
            }
        });
        match result {
            Ok(()) => Trajectory::from_log(py, log),
            Err(Error::Interrupted { .. }) => {
                Err(pending.unwrap_or_else(|| PyRuntimeError::new_err("interrupted")))
            }
            Err(e @ Error::Divergence { .. }) => {
                let partial = Trajectory::from_log(py, log)?;
                Err(divergence_with_trajectory(py, e, Some(partial)))
            }
            Err(e) => Err(to_py(e)),
        }
    }

    /// Advance one step of size `dt` [s] (default: the scenario's simulation.dt) of the
    /// continuous loop.
    #[pyo3(signature = (dt = None))]
    fn step(&mut self, dt: Option<Bound<'_, PyAny>>) -> PyResult<()> {
        let dt = match dt {
            None => self.scenario.simulation.dt,
            Some(v) => real("dt", &v)?,
        };
        self.continuous_only()?;
        each_loop!(&mut self.inner, sim => sim.step(dt).map(|_| ())).map_err(to_py)
    }

    /// Back to the initial state, weights and time.
    fn reset(&mut self) {
        each_loop!(&mut self.inner, sim => sim.reset());
    }

    /// Current time [s].
    #[getter]
    fn time(&self) -> f64 {
        each_loop!(&self.inner, sim => sim.time())
    }

    /// Current q (3,; the car's 4,), v (2,) and weights (l, 2) as numpy arrays (copies).
    #[getter]
    fn state(&self, py: Python<'_>) -> PyResult<State> {
        let (q, v) = each_loop!(&self.inner, sim => {
            let s = sim.state();
            (s.q.as_slice().to_vec(), s.v.as_slice().to_vec())
        });
        let w = self.weights().to_vec();
        Ok(State {
            q: PyArray1::from_vec(py, q).into_any().unbind(),
            v: PyArray1::from_vec(py, v).into_any().unbind(),
            weights: rows(py, w, self.nodes(), 2)?,
        })
    }

    /// Number of RBF nodes l (0 for controllers without a network).
    #[getter]
    fn nodes(&self) -> usize {
        each_loop!(&self.inner, sim => sim.weight_len()) / 2
    }

    /// The scenario this simulator was built from.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// Overwrite the state (q, v, and optionally weights (l, 2) and time).
    #[pyo3(signature = (q, v, weights = None, time = None))]
    fn set_state(
        &mut self,
        q: Bound<'_, PyAny>,
        v: Bound<'_, PyAny>,
        weights: Option<Bound<'_, PyAny>>,
        time: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let q = real_vec("q", &q)?;
        let v = fixed::<2>("v", real_vec("v", &v)?)?;
        let nodes = self.nodes();
        let w = match weights {
            None => self.weights().to_vec(),
            Some(obj) => {
                let mut rows = Vec::new();
                let items = obj.try_iter().map_err(|_| {
                    pyo3::exceptions::PyTypeError::new_err(format!(
                        "weights must be an array of shape ({nodes}, 2), got {}",
                        type_name(&obj)
                    ))
                })?;
                for (i, row) in items.enumerate() {
                    rows.push(real_vec(&format!("weights[{i}]"), &row?)?);
                }
                if rows.len() != nodes || rows.iter().any(|r| r.len() != 2) {
                    return Err(PyValueError::new_err(format!(
                        "weights must have shape ({nodes}, 2)"
                    )));
                }
                rows.concat()
            }
        };
        let t = match time {
            None => self.time(),
            Some(v) => real("time", &v)?,
        };
        match &mut self.inner {
            Loop::Unicycle(sim) => {
                let q = fixed::<3>("q", q)?;
                sim.set_state(PlantState::new(q.into(), v.into()), &w, t)
            }
            Loop::Car(sim) => {
                let q = fixed::<4>("q", q)?;
                // inside the chart about the reference at `t` (a state outside it would fail
                // the next step as a divergence); the check leaves the chart's memory as it was
                let reference = &sim.system().tracker.reference;
                let projection = reference.projection();
                let m = crate::plant::Measurement {
                    q: q.into(),
                    v: v.into(),
                };
                let inside =
                    reference.chart_point(t, &m, crate::chained::unicycle::HeadingTrig::of(q[2]));
                reference.set_projection(projection);
                if let Err(e) = inside {
                    return Err(PyValueError::new_err(format!("q: {e}")));
                }
                sim.set_state(PlantState::new(q.into(), v.into()), &w, t)
            }
        }
        .map_err(to_py)
    }

    /// Evaluate the control law at the current state without stepping: an
    /// `nhtrack.results.Evaluation` (tau, weight_rate (l, 2), state_rate (n + 2,), u, u_star,
    /// u_star_dot, x, x_dot, x_e, p_xe, cross, q_ref, psi, psi_max).
    fn evaluate<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let nodes = self.nodes();
        let fields = match &mut self.inner {
            Loop::Unicycle(sim) => evaluate(py, sim, nodes),
            Loop::Car(sim) => evaluate(py, sim, nodes),
        }?;
        typed_result("Evaluation", fields)
    }

    /// Pickle as (scenario, time, joint state): the copy continues where this one is.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, SimulatorState)> {
        let restore = py.import("nhtrack._core")?.getattr("_restore_simulator")?;
        Ok((
            restore,
            (
                PyScenario {
                    inner: self.scenario.clone(),
                },
                self.time(),
                each_loop!(&self.inner, sim => sim.joint_state().to_vec()),
                match &self.inner {
                    Loop::Unicycle(sim) => sim.system().tracker.reference.projection(),
                    Loop::Car(_) => None,
                },
            ),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulator({}time={}, nodes={}, controller={:?})",
            if self.scenario.is_car() {
                "robot=\"car\", "
            } else {
                ""
            },
            self.time(),
            self.nodes(),
            self.scenario.controller.kind
        )
    }
}

/// `Simulator.evaluate` for either robot's loop.
fn evaluate<'py, P, R, K, C, const N: usize>(
    py: Python<'py>,
    sim: &mut crate::sim::continuous::Simulator<P, R, K, C, N>,
    nodes: usize,
) -> PyResult<Bound<'py, PyDict>>
where
    P: crate::plant::Plant<N>,
    R: ChainedReference<N>,
    K: crate::planner::KinematicPlanner<N>,
    C: AdaptiveController<N>,
{
    let e = sim.evaluate().map_err(to_py)?;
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
    let t = sim.time();
    let q_ref = ChainedReference::sample(&sim.system().tracker.reference, t).q;
    d.set_item("q_ref", vec(q_ref.as_slice()))?;
    let deriv = sim.last_derivative();
    d.set_item("state_rate", vec(&deriv[..PlantState::<N>::DIM]))?;
    d.set_item(
        "weight_rate",
        rows(py, deriv[PlantState::<N>::DIM..].to_vec(), nodes, 2)?,
    )?;
    d.set_item("psi", vec(sim.system().tracker.controller.activations()))?;
    Ok(d)
}

/// What a pickled Simulator carries: its scenario, time and joint state [q, v, W].
type SimulatorState = (PyScenario, f64, Vec<f64>, Option<f64>);

/// Rebuild a pickled Simulator (see `Simulator.__reduce__`).
#[pyfunction]
#[pyo3(signature = (scenario, time, state, projection = None))]
pub(crate) fn _restore_simulator(
    scenario: PyRef<'_, PyScenario>,
    time: f64,
    state: Vec<f64>,
    projection: Option<f64>,
) -> PyResult<Simulator> {
    let mut sim = build(scenario.inner.clone())?;
    let short = || PyValueError::new_err("state: a pickled simulator needs q, v and its weights");
    match &mut sim.inner {
        Loop::Unicycle(inner) => {
            let x = PlantState::<3>::from_slice(&state).ok_or_else(short)?;
            inner
                .set_state(x, &state[PlantState::<3>::DIM..], time)
                .map_err(to_py)?;
            inner.system().tracker.reference.set_projection(projection);
        }
        Loop::Car(inner) => {
            let x = PlantState::<4>::from_slice(&state).ok_or_else(short)?;
            inner
                .set_state(x, &state[PlantState::<4>::DIM..], time)
                .map_err(to_py)?;
        }
    }
    Ok(sim)
}
