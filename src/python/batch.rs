//! Runs with the GIL released: one scenario, a batch on all cores, and the metrics of a run.

use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{positive_int, real_vec, type_name};
use super::errors::{divergence_with_trajectory, to_py};
use super::scenario::PyScenario;
use super::trajectory::Trajectory;
use crate::metrics::Metrics;
use crate::plant::traction::Traction;
use crate::scenario::Scenario;
use crate::sim::batch::{self, Keep};

/// Steps between two checks for Ctrl-C during a long run.
pub(crate) const SIGNAL_CHECK_EVERY: u64 = 20_000;

/// Run `work` on a worker thread with the GIL released, while this thread polls for Ctrl-C
/// (setting `cancel`, which the work checks) and reports `done` out of `total` to `progress`.
/// Returns the work's result, or the pending Python error (KeyboardInterrupt, a failing
/// progress callback).
pub(crate) fn with_signals<T: Send>(
    py: Python<'_>,
    total: usize,
    progress: Option<Py<PyAny>>,
    work: impl FnOnce(&std::sync::atomic::AtomicBool, &std::sync::atomic::AtomicUsize) -> T + Send,
) -> PyResult<T> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let cancel = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let mut pending: Option<PyErr> = None;
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            // the worker says when it is done, so a short run is not held up by the poll period
            let (finished_tx, finished_rx) = std::sync::mpsc::channel::<()>();
            let (c, d) = (&cancel, &done);
            let worker = scope.spawn(move || {
                let out = work(c, d);
                let _ = finished_tx.send(());
                out
            });
            let mut reported = usize::MAX;
            let mut finished = false;
            loop {
                Python::attach(|py| {
                    if pending.is_none() {
                        if let Err(e) = py.check_signals() {
                            cancel.store(true, Ordering::Relaxed);
                            pending = Some(e);
                        }
                    }
                    let n = done.load(Ordering::Relaxed);
                    if let Some(cb) = &progress {
                        if n != reported && pending.is_none() {
                            reported = n;
                            if let Err(e) = cb.bind(py).call1((n, total)) {
                                cancel.store(true, Ordering::Relaxed);
                                pending = Some(e);
                            }
                        }
                    }
                });
                if finished {
                    break worker.join();
                }
                finished = !matches!(
                    finished_rx.recv_timeout(std::time::Duration::from_millis(20)),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout)
                );
            }
        })
    });
    if let Some(e) = pending {
        return Err(e);
    }
    outcome.map_err(|_| PyRuntimeError::new_err("a worker thread failed"))
}

/// Run a scenario as its `[simulation]` section says (continuous or sampled-data mode), with
/// the GIL released; Ctrl-C stops it; a divergence raises DivergenceError with the records up
/// to that point.
#[pyfunction]
pub(crate) fn run_scenario(
    py: Python<'_>,
    scenario: PyRef<'_, PyScenario>,
) -> PyResult<Trajectory> {
    let s = scenario.inner.clone();
    let result = with_signals(py, 1, None, |cancel, _| {
        batch::run_one(&s, Keep::Full, &[0.1], cancel)
    })?;
    let r = result.map_err(to_py)?;
    let traj = Trajectory::from_log(py, r.log.unwrap_or_default())?;
    match r.divergence {
        None => Ok(traj),
        // the run's own error, whole: its message, step and last finite state
        Some(e) => Err(divergence_with_trajectory(py, e, Some(traj))),
    }
}

/// Metrics of a trajectory's columns (see `nhtrack.metrics`).
#[pyfunction]
#[pyo3(signature = (t, q, q_ref, tau, tau_applied, thresholds, dim = 3))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn metrics<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArray1<'py, f64>,
    q_ref: PyReadonlyArray1<'py, f64>,
    tau: PyReadonlyArray1<'py, f64>,
    tau_applied: PyReadonlyArray1<'py, f64>,
    thresholds: Bound<'py, PyAny>,
    dim: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let thresholds = real_vec("thresholds", &thresholds)?;
    if !(3..=8).contains(&dim) {
        return Err(to_py(crate::Error::Invalid {
            field: "dim".into(),
            reason: format!("a configuration of 3 to 8 coordinates, got {dim}"),
        }));
    }
    let m = Metrics::compute_dim(
        dim,
        contiguous(&t, "t")?,
        contiguous(&q, "q")?,
        contiguous(&q_ref, "q_ref")?,
        contiguous(&tau, "tau")?,
        contiguous(&tau_applied, "tau_applied")?,
        &thresholds,
    )
    .map_err(to_py)?;
    metrics_dict(py, &m)
}

fn metrics_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("duration", m.duration)?;
    for (name, e) in [("position", m.position), ("heading", m.heading)] {
        let sub = PyDict::new(py);
        sub.set_item("iae", e.iae)?;
        sub.set_item("ise", e.ise)?;
        sub.set_item("itae", e.itae)?;
        sub.set_item("rms", e.rms)?;
        sub.set_item("final", e.last)?;
        sub.set_item("max", e.max)?;
        d.set_item(name, sub)?;
    }
    let st = PyDict::new(py);
    for (th, ts) in &m.settling {
        st.set_item(th.to_string(), *ts)?;
    }
    d.set_item("settling_time", st)?;
    let tail = PyDict::new(py);
    tail.set_item("position_rms", m.tail.rms)?;
    tail.set_item("position_max", m.tail.max)?;
    tail.set_item("heading_rms", m.tail_heading.rms)?;
    tail.set_item("heading_max", m.tail_heading.max)?;
    tail.set_item("torque_variation", m.tail_torque_variation)?;
    d.set_item("last_third", tail)?;
    d.set_item("peak_torque", m.peak_torque)?;
    d.set_item("control_energy", m.control_energy)?;
    d.set_item("torque_variation", m.torque_variation)?;
    if let Some(tr) = &m.traction {
        d.set_item("friction_needed", traction_dict(py, tr)?)?;
    }
    Ok(d)
}

/// {"peak": max over wheels, "wheels": [{"peak", "time"}, {"peak", "time"}]}.
fn traction_dict<'py>(py: Python<'py>, tr: &Traction) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("peak", tr.peak())?;
    let wheels = pyo3::types::PyList::empty(py);
    for w in &tr.wheels {
        let wd = PyDict::new(py);
        wd.set_item("peak", w.peak)?;
        wd.set_item("time", w.time)?;
        wheels.append(wd)?;
    }
    d.set_item("wheels", wheels)?;
    Ok(d)
}

/// The tyre friction each wheel needs over a run (see `nhtrack.friction_needed`).
#[pyfunction]
#[pyo3(signature = (t, v, tau_applied, mass, wheel_radius))]
pub(crate) fn friction_needed<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    v: PyReadonlyArray1<'py, f64>,
    tau_applied: PyReadonlyArray1<'py, f64>,
    mass: f64,
    wheel_radius: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let tr = Traction::compute(
        contiguous(&t, "t")?,
        contiguous(&v, "v")?,
        contiguous(&tau_applied, "tau_applied")?,
        mass,
        wheel_radius,
    )
    .map_err(to_py)?;
    traction_dict(py, &tr)
}

fn contiguous<'a>(a: &'a PyReadonlyArray1<'_, f64>, name: &str) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a contiguous float64 array")))
}

/// The flat metric columns of a batch, in order: (name, value of one result).
fn metric_columns(m: &Metrics) -> Vec<(String, f64)> {
    let mut c = vec![("duration".to_string(), m.duration)];
    for (name, e) in [("position", m.position), ("heading", m.heading)] {
        for (k, v) in [
            ("iae", e.iae),
            ("ise", e.ise),
            ("itae", e.itae),
            ("rms", e.rms),
            ("final", e.last),
            ("max", e.max),
        ] {
            c.push((format!("{name}_{k}"), v));
        }
    }
    for (th, ts) in &m.settling {
        c.push((format!("settling_{th}"), ts.unwrap_or(f64::NAN)));
    }
    c.push(("peak_torque".into(), m.peak_torque));
    c.push(("control_energy".into(), m.control_energy));
    c.push(("max_activation".into(), m.max_activation));
    c.push(("max_abs_weight".into(), m.max_abs_weight));
    c.push(("tail_position_rms".into(), m.tail.rms));
    c.push(("tail_position_max".into(), m.tail.max));
    c.push(("tail_heading_rms".into(), m.tail_heading.rms));
    c.push(("tail_heading_max".into(), m.tail_heading.max));
    c.push(("torque_variation".into(), m.torque_variation));
    c.push(("tail_torque_variation".into(), m.tail_torque_variation));
    for (i, w) in m.traction.unwrap_or_default().wheels.iter().enumerate() {
        let known = m.traction.is_some();
        c.push((
            format!("friction_needed_{}", i + 1),
            if known { w.peak } else { f64::NAN },
        ));
    }
    c
}

/// The engine `lanes` asks for: None or "auto" the CPU's lanes, "off" none, 1, 4 or 8 (or
/// "1", "4", "8") that many robots per pass.
pub(crate) fn lanes_engine(lanes: Option<Bound<'_, PyAny>>) -> PyResult<batch::Engine> {
    let Some(v) = lanes else {
        return Ok(batch::Engine::Auto);
    };
    let bad = |what: String| {
        PyValueError::new_err(format!(
            "lanes must be \"auto\", \"off\", 1, 4 or 8 (robots per pass), got {what}"
        ))
    };
    // text: the crate's parser ("auto", "off", and a width as the CLI and a sweep file give it)
    if let Ok(name) = v.extract::<String>() {
        return batch::Engine::parse(&name).map_err(|_| bad(format!("{name:?}")));
    }
    // an int of any kind (numpy's too), not a bool
    if !v.is_instance_of::<pyo3::types::PyBool>() {
        if let Ok(i) = v.call_method0("__index__") {
            return match i.extract::<i64>() {
                Ok(n @ (1 | 4 | 8)) => Ok(batch::Engine::Lanes(n as usize)),
                _ => Err(bad(i
                    .str()
                    .map_or_else(|_| "an int".into(), |s| s.to_string()))),
            };
        }
    }
    Err(PyTypeError::new_err(format!(
        "lanes must be \"auto\", \"off\", 1, 4 or 8, got {}",
        type_name(&v)
    )))
}

/// Run many scenarios on all cores (see `nhtrack.run_batch`).
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (scenarios, threads, keep, stride = None, thresholds = None, progress = None, lanes = None))]
pub(crate) fn run_batch<'py>(
    py: Python<'py>,
    scenarios: Vec<PyRef<'py, PyScenario>>,
    threads: Option<Bound<'py, PyAny>>,
    keep: Bound<'py, PyAny>,
    stride: Option<Bound<'py, PyAny>>,
    thresholds: Option<Bound<'py, PyAny>>,
    progress: Option<Bound<'py, PyAny>>,
    lanes: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let engine = lanes_engine(lanes)?;
    let threads = match threads {
        None => None,
        Some(v) => Some(positive_int("threads", &v)? as usize),
    };
    let thresholds = match thresholds {
        None => vec![0.1, 0.01],
        Some(v) => real_vec("thresholds", &v)?,
    };
    let keep_name: String = keep.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "keep must be \"metrics\", \"decimated\" or \"full\", got {}",
            type_name(&keep)
        ))
    })?;
    let stride = match stride {
        None => None,
        Some(v) => Some(positive_int("stride", &v)? as usize),
    };
    if stride.is_some() && keep_name != "decimated" {
        return Err(PyValueError::new_err(format!(
            "stride is only used with keep=\"decimated\" (keep is {keep_name:?})"
        )));
    }
    let keep = match keep_name.as_str() {
        "metrics" => Keep::Metrics,
        "decimated" => Keep::Decimated(stride.unwrap_or(10)),
        "full" => Keep::Full,
        other => {
            return Err(PyValueError::new_err(format!(
                "keep: unknown value {other:?}; expected \"metrics\", \"decimated\" or \"full\""
            )))
        }
    };
    let list: Vec<Scenario> = scenarios.iter().map(|s| s.inner.clone()).collect();
    let total = list.len();
    let progress = progress.map(|p| p.unbind());
    let results = with_signals(py, total, progress, |cancel, done| {
        batch::run_batch_with(&list, threads, keep, &thresholds, cancel, done, engine)
    })?
    .map_err(to_py)?;
    let d = PyDict::new(py);
    let n = results.len();
    // the column names of a run's metrics (of an empty batch too: the same columns, empty)
    let empty = Metrics {
        settling: thresholds.iter().map(|&th| (th, None)).collect(),
        traction: Some(Traction::default()),
        ..Metrics::default()
    };
    {
        let names = metric_columns(results.first().map_or(&empty, |r| &r.metrics));
        let cols: Vec<Vec<(String, f64)>> =
            results.iter().map(|r| metric_columns(&r.metrics)).collect();
        for (j, (name, _)) in names.iter().enumerate() {
            let col: Vec<f64> = cols
                .iter()
                .map(|c| c.get(j).map_or(f64::NAN, |x| x.1))
                .collect();
            d.set_item(name, Array1::from_vec(col).into_pyarray(py))?;
        }
    }
    let diverged: Vec<bool> = results.iter().map(|r| r.diverged_at.is_some()).collect();
    let at: Vec<f64> = results
        .iter()
        .map(|r| r.diverged_at.unwrap_or(f64::NAN))
        .collect();
    d.set_item("diverged", numpy::PyArray1::from_vec(py, diverged))?;
    d.set_item("diverged_at", Array1::from_vec(at).into_pyarray(py))?;
    if keep != Keep::Metrics {
        let trajectories = pyo3::types::PyList::empty(py);
        for r in results {
            if let Some(log) = r.log {
                trajectories.append(Py::new(py, Trajectory::from_log(py, log)?)?)?;
            }
        }
        d.set_item("trajectories", trajectories)?;
    }
    d.set_item("n", n)?;
    Ok(d)
}
