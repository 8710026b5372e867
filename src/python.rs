//! Python bindings (feature "python"): the only file that knows pyo3. No control logic here:
//! arguments are converted, validated by the core, and results moved into numpy.

use numpy::ndarray::{Array1, Array2, ArrayViewMut};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::batch::{self, Keep};
use crate::dynamic::ScenarioSimulator;
use crate::error::Error;
use crate::log::Log;
use crate::metrics::Metrics;
use crate::plant::PlantState;
use crate::rbf::PAPER_CENTERS;
use crate::reference::Reference;
use crate::scenario::{ReferenceSpec, Scenario};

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
        Error::Divergence { .. } => Python::attach(|py| divergence_with_trajectory(py, e, None)),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// A DivergenceError with attributes `time`, `step`, `last_state` (numpy) and `trajectory`
/// (the records up to the divergence, or None).
fn divergence_with_trajectory(py: Python<'_>, e: Error, trajectory: Option<Trajectory>) -> PyErr {
    let err = DivergenceError::new_err(e.to_string());
    if let Error::Divergence {
        t,
        step,
        last_state,
        ..
    } = e
    {
        let value = err.value(py);
        let _ = value.setattr("time", t);
        let _ = value.setattr("step", step);
        let _ = value.setattr("last_state", PyArray1::from_vec(py, last_state));
        let traj = match trajectory {
            Some(tr) => Py::new(py, tr)
                .map(|p| p.into_any())
                .unwrap_or_else(|_| py.None()),
            None => py.None(),
        };
        let _ = value.setattr("trajectory", traj);
    }
    err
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

/// The name of a value's type, for messages ("str", "float64", ...).
fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default()
}

/// The numpy dtype kind of a numpy scalar or array ('b' bool, 'i'/'u' integer, 'f' float,
/// 'c' complex, ...); `None` for anything that is not numpy's.
fn numpy_kind(v: &Bound<'_, PyAny>) -> Option<String> {
    if v.is_instance_of::<pyo3::types::PyFloat>() || v.is_instance_of::<pyo3::types::PyInt>() {
        return None; // numpy's float64 is a Python float too; it is a real number either way
    }
    // anything whose dtype has no string `kind` (a torch tensor, say) is not numpy's
    v.getattr("dtype")
        .and_then(|dtype| dtype.getattr("kind"))
        .and_then(|kind| kind.extract::<String>())
        .ok()
}

/// Whether `v` is a numpy bool scalar.
fn is_numpy_bool(v: &Bound<'_, PyAny>) -> PyResult<bool> {
    Ok(numpy_kind(v).as_deref() == Some("b") && v.getattr("ndim")?.extract::<usize>()? == 0)
}

/// The value of a real number: a Python int or float (not a bool) or a numpy integer or float
/// scalar; `None` for anything else (bools, strings, complex numbers of any imaginary part),
/// and for an int too large for a double.
fn real_number(v: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    use pyo3::types::{PyBool, PyFloat, PyInt};
    if v.is_instance_of::<PyBool>() {
        return Ok(None);
    }
    if v.is_instance_of::<PyFloat>() || v.is_instance_of::<PyInt>() {
        return Ok(v.extract::<f64>().ok());
    }
    match numpy_kind(v).as_deref() {
        Some("i" | "u" | "f") if v.getattr("ndim")?.extract::<usize>()? == 0 => {
            Ok(v.extract::<f64>().ok())
        }
        _ => Ok(None),
    }
}

/// A 1-d sequence of real numbers (a list, a tuple, or a numpy array of a real dtype); anything
/// else is a TypeError naming the argument.
fn real_vec(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    use pyo3::exceptions::PyTypeError;
    let bad = |what: String| {
        PyTypeError::new_err(format!(
            "{name} must be a 1-d sequence of real numbers, got {what}"
        ))
    };
    if v.is_instance_of::<pyo3::types::PyString>() || v.is_instance_of::<pyo3::types::PyBytes>() {
        return Err(bad(type_name(v)));
    }
    if let (Some(kind), Ok(ndim)) = (numpy_kind(v), v.getattr("ndim")) {
        let ndim: usize = ndim.extract()?;
        if !matches!(kind.as_str(), "f" | "i" | "u") {
            return Err(bad(format!(
                "an array of dtype {}",
                v.getattr("dtype")?.str()?
            )));
        }
        if ndim != 1 {
            return Err(bad(format!("an array with {ndim} dimensions")));
        }
    }
    let mut out = Vec::new();
    for (i, item) in v.try_iter().map_err(|_| bad(type_name(v)))?.enumerate() {
        let item = item?;
        match real_number(&item)? {
            Some(x) => out.push(x),
            None => return Err(bad(format!("{} at index {i}", type_name(&item)))),
        }
    }
    Ok(out)
}

/// The integer a Python int or a numpy integer scalar holds, as a Python int; `None` for
/// anything else (bools, Python's or numpy's, included).
fn integer_of<'py>(v: &Bound<'py, PyAny>) -> Option<Bound<'py, PyAny>> {
    if v.is_instance_of::<pyo3::types::PyBool>() || v.is_instance_of::<pyo3::types::PyFloat>() {
        return None;
    }
    if v.is_instance_of::<pyo3::types::PyInt>() {
        return Some(v.clone());
    }
    match numpy_kind(v).as_deref() {
        Some("i" | "u") => v.call_method0("__index__").ok(),
        _ => None,
    }
}

/// A positive integer argument; anything else is a ValueError (or TypeError) naming it.
fn positive_int(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    let Some(i) = integer_of(v) else {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "{name} must be an integer, got {}",
            type_name(v)
        )));
    };
    match i.extract::<i64>() {
        Ok(n) if n >= 1 => Ok(n as u64),
        Ok(_) => Err(PyValueError::new_err(format!(
            "{name} must be >= 1, got {v}"
        ))),
        Err(_) => Err(PyValueError::new_err(format!(
            "{name} must be an integer from 1 to 2^63 - 1, got {v}"
        ))),
    }
}

/// A recorded run; every field is a numpy array with one row per record.
#[pyclass(module = "nhtrack._core", frozen)]
pub struct Trajectory {
    /// time of each record [s], (N,)
    #[pyo3(get)]
    t: Py<PyAny>,
    /// configuration q = [x, y, theta] [m, m, rad], (N, 3)
    #[pyo3(get)]
    q: Py<PyAny>,
    /// reference q_d at each record, (N, 3)
    #[pyo3(get)]
    q_ref: Py<PyAny>,
    /// velocities v = [v1, v2] [m/s, rad/s], (N, 2)
    #[pyo3(get)]
    v: Py<PyAny>,
    /// chained-form inputs u = T2^-1 v, (N, 2)
    #[pyo3(get)]
    u: Py<PyAny>,
    /// planner output u* (the velocities the kinematic law asks for), (N, 2)
    #[pyo3(get)]
    u_star: Py<PyAny>,
    /// wheel torques of the law (22) at the recorded state [N m], (N, 2)
    #[pyo3(get)]
    tau: Py<PyAny>,
    /// torque the wheels applied over the step starting at each record (RK4 stage mean, after the
    /// robot's torque limit; at the last record, the torque applied at that state) [N m], (N, 2)
    #[pyo3(get)]
    tau_applied: Py<PyAny>,
    /// RBF weights W at each record, (N, l, 2)
    #[pyo3(get)]
    weights: Py<PyAny>,
    /// largest RBF activation at each record, (N,)
    #[pyo3(get)]
    psi_max: Py<PyAny>,
    len: usize,
}

/// A small array copied into numpy (state snapshots; trajectories use [`view`]).
fn rows(py: Python<'_>, data: Vec<f64>, n: usize, w: usize) -> PyResult<Py<PyAny>> {
    let a =
        Array2::from_shape_vec((n, w), data).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}

/// Owns a trajectory's log while numpy arrays view its columns; when the last array is gone
/// the log is dropped and its memory goes back to [`crate::pool`] for the next run. (A view
/// of any column keeps the whole log alive.)
#[pyclass(module = "nhtrack._core", frozen)]
struct LogMemory {
    /// Held only for its memory: Python reads it through the views.
    _log: Log,
}

/// A column of a log about to be handed to numpy: where its numbers are and how many.
struct Column {
    ptr: *mut f64,
    len: usize,
}

impl Column {
    /// Taken from the owned `Vec` (a pointer with write permission; moving the `Vec` into the
    /// owner does not move its buffer).
    fn of(v: &mut [f64]) -> Self {
        Self {
            ptr: v.as_mut_ptr(),
            len: v.len(),
        }
    }

    /// A read-write numpy view of the column as `shape`, kept alive by `owner`.
    ///
    /// # Safety
    /// The column must belong to `owner`'s log.
    unsafe fn view<D: numpy::ndarray::Dimension>(
        &self,
        owner: &Bound<'_, LogMemory>,
        shape: D,
    ) -> PyResult<Py<PyAny>> {
        if shape.size() != self.len {
            return Err(PyRuntimeError::new_err(format!(
                "a log column holds {} numbers, not {}",
                self.len,
                shape.size()
            )));
        }
        // SAFETY: the pointer is valid for `len` numbers and writable (taken from the owned
        // `Vec`); the frozen `LogMemory` never resizes or reads its log again, and frees it only
        // when `owner`, the array's base object, is gone.
        let array = unsafe { ArrayViewMut::from_shape_ptr(shape, self.ptr) };
        let a = unsafe { numpy::PyArray::borrow_from_array(&array, owner.clone().into_any()) };
        Ok(a.into_any().unbind())
    }
}

impl Trajectory {
    /// Hand a log to numpy without copying: the arrays are views of the log's columns.
    /// The weights are l x 2 (the unicycle has m = 2 inputs), so l = n_weights / 2.
    fn from_log(py: Python<'_>, mut log: Log) -> PyResult<Self> {
        let n = log.len();
        let nodes = log.n_weights() / 2;
        let c = log.columns_mut().map(|v| Column::of(v));
        let owner = Bound::new(py, LogMemory { _log: log })?;
        let o = &owner;
        let d1 = numpy::ndarray::Ix1(n);
        let d2 = |w: usize| numpy::ndarray::Ix2(n, w);
        // SAFETY: every column belongs to the log now owned by `owner`.
        unsafe {
            Ok(Self {
                t: c[0].view(o, d1)?,
                q: c[1].view(o, d2(3))?,
                q_ref: c[2].view(o, d2(3))?,
                v: c[3].view(o, d2(2))?,
                u: c[4].view(o, d2(2))?,
                u_star: c[5].view(o, d2(2))?,
                tau: c[6].view(o, d2(2))?,
                tau_applied: c[7].view(o, d2(2))?,
                weights: c[8].view(o, numpy::ndarray::Ix3(n, nodes, 2))?,
                psi_max: c[9].view(o, d1)?,
                len: n,
            })
        }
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
    /// q = [x, y, theta] [m, m, rad], (3,)
    #[pyo3(get)]
    q: Py<PyAny>,
    /// v = [v1, v2] [m/s, rad/s], (2,)
    #[pyo3(get)]
    v: Py<PyAny>,
    /// weights W, (l, 2)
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

/// A scenario: everything a run needs (see the TOML schema in the README).
#[pyclass(module = "nhtrack._core", name = "Scenario")]
#[derive(Clone)]
pub struct PyScenario {
    inner: Scenario,
}

fn py_to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if is_numpy_bool(v)? {
        return Ok(toml::Value::Boolean(v.is_truthy()?));
    }
    if let Some(i) = integer_of(v) {
        // an integer beyond i64 goes on as a float: the scenario's type check then names the
        // key if it wants an integer
        return Ok(match i.extract::<i64>() {
            Ok(n) => toml::Value::Integer(n),
            Err(_) => toml::Value::Float(i.extract::<f64>()?),
        });
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, val) in d.iter() {
            let k: String = k.extract()?;
            let sub = py_to_toml(&val, &format!("{key}.{k}"))?;
            t.insert(k, sub);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(items) = v.try_iter() {
        let mut out = Vec::new();
        for (i, item) in items.enumerate() {
            out.push(py_to_toml(&item?, &format!("{key}[{i}]"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    Err(PyValueError::new_err(format!(
        "{key}: cannot use a value of type {} in a scenario",
        type_name(v)
    )))
}

fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => pyo3::types::PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let l = pyo3::types::PyList::empty(py);
            for x in a {
                l.append(toml_to_py(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

fn scenario_value(s: &Scenario) -> PyResult<toml::Value> {
    toml::Value::try_from(s).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

fn scenario_from_value(v: toml::Value) -> PyResult<Scenario> {
    Scenario::from_toml_value(v).map_err(to_py)
}

/// A copy of `s` with the dotted keys set. Setting a section's `kind` starts that section
/// afresh, so the other keys given for it are the new kind's.
fn set_values(s: &Scenario, mut items: Vec<(String, toml::Value)>) -> PyResult<Scenario> {
    let mut v = scenario_value(s)?;
    items.sort_by_key(|(k, _)| !k.ends_with(".kind"));
    for (key, value) in items {
        if let Some(section) = key.strip_suffix(".kind") {
            let mut fresh = toml::map::Map::new();
            fresh.insert("kind".into(), value);
            set_dotted(&mut v, section, toml::Value::Table(fresh))?;
        } else {
            set_dotted(&mut v, &key, value)?;
        }
    }
    scenario_from_value(v)
}

/// Set `value` at the dotted `key` of a scenario table, creating the last level if needed.
fn set_dotted(root: &mut toml::Value, key: &str, value: toml::Value) -> PyResult<()> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = root;
    for (i, part) in parts.iter().enumerate() {
        let table = node.as_table_mut().ok_or_else(|| {
            PyValueError::new_err(format!("{key}: {} is not a section", parts[..i].join(".")))
        })?;
        if i + 1 == parts.len() {
            let value = match (table.get(*part), value) {
                // a whole number where the scenario holds an integer (a numpy float from a
                // sweep, say) is that integer
                (Some(toml::Value::Integer(_)), toml::Value::Float(f))
                    if f.fract() == 0.0 && f.abs() < 9.0e15 =>
                {
                    toml::Value::Integer(f as i64)
                }
                // a section given without its kind keeps the kind it has (it is not the
                // default kind's, as in a document)
                (Some(toml::Value::Table(old)), toml::Value::Table(mut new))
                    if old.contains_key("kind") && !new.contains_key("kind") =>
                {
                    new.insert("kind".into(), old["kind"].clone());
                    toml::Value::Table(new)
                }
                (_, value) => value,
            };
            table.insert((*part).to_string(), value);
            return Ok(());
        }
        node = table
            .entry((*part).to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
    }
    Ok(())
}

#[pymethods]
impl PyScenario {
    /// An empty constructor is the paper (Section 4).
    #[new]
    fn new() -> Self {
        Self {
            inner: Scenario::paper(),
        }
    }

    /// Section 4 of the paper.
    #[staticmethod]
    fn paper() -> Self {
        Self::new()
    }

    /// Read a TOML scenario file.
    #[staticmethod]
    fn from_toml(path: std::path::PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::from_toml_file(&path).map_err(to_py)?,
        })
    }

    /// Parse a TOML document.
    #[staticmethod]
    fn from_toml_str(text: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::from_toml_str(text).map_err(to_py)?,
        })
    }

    /// From a nested dict with the TOML layout.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self {
            inner: scenario_from_value(py_to_toml(d, "scenario")?)?,
        })
    }

    /// The scenario as TOML text.
    fn to_toml(&self) -> PyResult<String> {
        self.inner.to_toml().map_err(to_py)
    }

    /// The scenario as a nested dict (the TOML layout).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        toml_to_py(py, &scenario_value(&self.inner)?)
    }

    /// A copy with dotted keys set, e.g. `s.with_values({"robot.mass": 2.0})`. Setting a
    /// section's `kind` (e.g. `"reference.kind": "path"`) starts that section afresh, so the
    /// other keys given for it are the new kind's. A section given as a whole table without
    /// `kind` (`{"reference": {"rate": 0.5}}`) keeps the kind it has.
    fn with_values(&self, values: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut items = Vec::new();
        for (k, x) in values.iter() {
            let key: String = k.extract()?;
            let value = py_to_toml(&x, &key)?;
            items.push((key, value));
        }
        Ok(Self {
            inner: set_values(&self.inner, items)?,
        })
    }

    /// The value at a dotted key, e.g. `s.get("robot.mass")`.
    fn get<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let mut node = scenario_value(&self.inner)?;
        for part in key.split('.') {
            node = node.get(part).cloned().ok_or_else(|| {
                PyValueError::new_err(format!(
                    "{key}: no such key, or an optional one this scenario does not set"
                ))
            })?;
        }
        toml_to_py(py, &node)
    }

    /// Check every value (builds the simulator once); raises ValueError naming the key.
    fn validate(&self) -> PyResult<()> {
        self.inner.build().map(|_| ()).map_err(to_py)
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        let kind = match &self.inner.reference {
            ReferenceSpec::Circle { .. } => "circle",
            ReferenceSpec::Arc { .. } => "arc",
            ReferenceSpec::Profile { .. } => "profile",
            ReferenceSpec::Path { .. } => "path",
        };
        format!(
            "Scenario(reference={kind:?}, controller={:?}, t_end={})",
            self.inner.controller.kind, self.inner.simulation.t_end
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let cls = py.get_type::<PyScenario>();
        Ok((cls.getattr("from_toml_str")?, (self.to_toml()?,)))
    }
}

/// The closed loop of a scenario (default: the paper's Section 4); keyword arguments override
/// single numbers of it.
///
/// Keywords (the scenario key each sets): mass (robot.mass), inertia (robot.inertia),
/// wheel_radius (robot.wheel_radius), half_axle (robot.half_axle), radius (reference.radius),
/// rate (reference.rate), q1, q2, r1, r2 (planner.*), k1, k2, gamma, leakage (controller.*),
/// boundary_layer (controller.boundary, and switching = "boundary"), centers, width
/// (controller.network.*), input_map (controller.network.input), q0 (initial.q), v0
/// (initial.v), integrator (simulation.integrator), disturbance_amplitude,
/// disturbance_frequency, disturbance_phase (robot.disturbance.*). Scalars must be real
/// numbers; q2, q0, v0 and the disturbance's take 2, 3, 2 and 2 of them; None leaves a key as
/// the scenario has it.
#[pyclass(module = "nhtrack._core")]
pub struct Simulator {
    scenario: Scenario,
    inner: ScenarioSimulator,
}

/// The Simulator's keyword arguments and the scenario keys they set.
const KEYWORDS: [(&str, &str); 24] = [
    ("mass", "robot.mass"),
    ("inertia", "robot.inertia"),
    ("wheel_radius", "robot.wheel_radius"),
    ("half_axle", "robot.half_axle"),
    ("radius", "reference.radius"),
    ("rate", "reference.rate"),
    ("q1", "planner.q1"),
    ("q2", "planner.q2"),
    ("r1", "planner.r1"),
    ("r2", "planner.r2"),
    ("k1", "controller.k1"),
    ("k2", "controller.k2"),
    ("gamma", "controller.gamma"),
    ("leakage", "controller.leakage"),
    ("boundary_layer", "controller.boundary"),
    ("centers", "controller.network.centers"),
    ("width", "controller.network.width"),
    ("input_map", "controller.network.input"),
    ("q0", "initial.q"),
    ("v0", "initial.v"),
    ("integrator", "simulation.integrator"),
    ("disturbance_amplitude", "robot.disturbance.amplitude"),
    ("disturbance_frequency", "robot.disturbance.frequency"),
    ("disturbance_phase", "robot.disturbance.phase"),
];

/// Keywords whose value is an array of real numbers (checked by [`real_vec`]), with the
/// length it must have (None: any).
const ARRAY_KEYWORDS: [(&str, Option<usize>); 7] = [
    ("q2", Some(2)),
    ("centers", None),
    ("q0", Some(3)),
    ("v0", Some(2)),
    ("disturbance_amplitude", Some(2)),
    ("disturbance_frequency", Some(2)),
    ("disturbance_phase", Some(2)),
];

/// The scenario with the Simulator's keyword overrides applied.
fn with_keywords(base: &Scenario, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Scenario> {
    let Some(overrides) = overrides else {
        return Ok(base.clone());
    };
    let mut items = Vec::new();
    for (k, x) in overrides.iter() {
        let kw: String = k.extract()?;
        let key = KEYWORDS
            .iter()
            .find(|(name, _)| *name == kw)
            .map(|(_, key)| *key)
            .ok_or_else(|| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "Simulator() got an unexpected keyword argument '{kw}'"
                ))
            })?;
        if x.is_none() {
            continue; // None leaves the scenario's value
        }
        let value = if let Some((_, len)) = ARRAY_KEYWORDS.iter().find(|(name, _)| *name == kw) {
            let v = real_vec(&kw, &x)?;
            if let Some(expected) = *len {
                if v.len() != expected {
                    return Err(to_py(Error::Length {
                        field: kw,
                        expected,
                        got: v.len(),
                    }));
                }
            }
            toml::Value::Array(v.into_iter().map(toml::Value::Float).collect())
        } else if kw == "input_map" || kw == "integrator" {
            py_to_toml(&x, &kw)?
        } else {
            let v = real_number(&x)?.ok_or_else(|| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "{kw} must be a real number, got {}",
                    type_name(&x)
                ))
            })?;
            toml::Value::Float(v)
        };
        if kw == "boundary_layer" {
            items.push((
                "controller.switching".to_string(),
                toml::Value::String("boundary".into()),
            ));
        }
        items.push((key.to_string(), value));
    }
    set_values(base, items).map_err(|e| name_keyword(e.value(overrides.py()).to_string()))
}

/// Name the keyword next to the scenario key in a message, e.g.
/// "boundary_layer (controller.boundary) must be > 0".
fn name_keyword(msg: String) -> PyErr {
    for (kw, key) in KEYWORDS {
        if !key.ends_with(kw) && msg.starts_with(key) {
            return PyValueError::new_err(msg.replacen(key, &format!("{kw} ({key})"), 1));
        }
    }
    PyValueError::new_err(msg)
}

impl Simulator {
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

fn build(scenario: Scenario) -> PyResult<Simulator> {
    let inner = scenario.build().map_err(|e| match e {
        Error::Divergence { .. } => to_py(e),
        other => name_keyword(other.to_string()),
    })?;
    Ok(Simulator { scenario, inner })
}

#[pymethods]
impl Simulator {
    #[new]
    #[pyo3(signature = (scenario = None, **overrides))]
    fn new(
        scenario: Option<PyRef<'_, PyScenario>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let base = scenario.map(|p| p.inner.clone()).unwrap_or_default();
        build(with_keywords(&base, overrides)?)
    }

    /// The paper's simulation, Section 4.
    #[staticmethod]
    fn paper() -> PyResult<Self> {
        build(Scenario::paper())
    }

    /// Simulate from the current time to `t_end` [s] with step `dt`, recording the start, the
    /// state before every `log_every`-th step and the final state at `t_end` (defaults: the
    /// scenario's `[simulation]`). The GIL is released; Ctrl-C stops the run.
    #[pyo3(signature = (t_end = None, dt = None, log_every = None))]
    fn run(
        &mut self,
        py: Python<'_>,
        t_end: Option<f64>,
        dt: Option<f64>,
        log_every: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Trajectory> {
        self.continuous_only()?;
        let sim = &self.scenario.simulation;
        let t_end = t_end.unwrap_or(sim.t_end);
        let dt = dt.unwrap_or(sim.dt);
        let log_every = match log_every {
            None => sim.log_every,
            Some(v) => positive_int("log_every", &v)?,
        };
        let mut log = self.inner.new_log(t_end, dt, log_every).map_err(to_py)?;
        let mut pending: Option<PyErr> = None;
        let inner = &mut self.inner;
        let result = py.detach(|| {
            crate::dynamic::run_into_dispatched(
                inner,
                t_end,
                dt,
                log_every,
                &mut log,
                SIGNAL_CHECK_EVERY,
                || match Python::attach(|py| py.check_signals()) {
                    Ok(()) => false,
                    Err(e) => {
                        pending = Some(e);
                        true
                    }
                },
            )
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

    /// Advance one step of size `dt` [s] of the continuous loop.
    #[pyo3(signature = (dt = 1e-3))]
    fn step(&mut self, dt: f64) -> PyResult<()> {
        self.continuous_only()?;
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
        let w = self.inner.weights().to_vec();
        Ok(State {
            q: PyArray1::from_slice(py, s.q.as_slice()).into_any().unbind(),
            v: PyArray1::from_slice(py, s.v.as_slice()).into_any().unbind(),
            weights: rows(py, w, self.nodes(), 2)?,
        })
    }

    /// Number of RBF nodes l (0 for controllers without a network).
    #[getter]
    fn nodes(&self) -> usize {
        self.inner.system().tracker.controller.nodes()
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
        time: Option<f64>,
    ) -> PyResult<()> {
        let q = fixed::<3>("q", real_vec("q", &q)?)?;
        let v = fixed::<2>("v", real_vec("v", &v)?)?;
        let nodes = self.nodes();
        let w = match weights {
            None => self.inner.weights().to_vec(),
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
        let t = time.unwrap_or(self.inner.time());
        self.inner
            .set_state(PlantState::new(q.into(), v.into()), &w, t)
            .map_err(to_py)
    }

    /// Evaluate the control law at the current state without stepping: a dict with tau,
    /// weight_rate (l, 2), state_rate (5,), u, u_star, u_star_dot, x, x_dot, x_e, p_xe, cross,
    /// q_ref, psi, psi_max.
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
            vec(crate::controller::AdaptiveController::activations(
                &self.inner.system().tracker.controller,
            )),
        )?;
        Ok(d)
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
                self.inner.time(),
                self.inner.joint_state().to_vec(),
            ),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulator(time={}, nodes={}, controller={:?})",
            self.inner.time(),
            self.nodes(),
            self.scenario.controller.kind
        )
    }
}

/// Run `work` on a worker thread with the GIL released, while this thread polls for Ctrl-C
/// (setting `cancel`, which the work checks) and reports `done` out of `total` to `progress`.
/// Returns the work's result, or the pending Python error (KeyboardInterrupt, a failing
/// progress callback).
fn with_signals<T: Send>(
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
fn run_scenario(py: Python<'_>, scenario: PyRef<'_, PyScenario>) -> PyResult<Trajectory> {
    let s = scenario.inner.clone();
    let result = with_signals(py, 1, None, |cancel, _| {
        batch::run_one(&s, Keep::Full, &[0.1], cancel)
    })?;
    let r = result.map_err(to_py)?;
    let log = r.log.unwrap_or_default();
    // the joint state [q, v, W] of the last record
    let k = log.len().saturating_sub(1);
    let nw = log.n_weights();
    let mut last = Vec::with_capacity(5 + nw);
    if !log.is_empty() {
        last.extend_from_slice(&log.q[3 * k..3 * k + 3]);
        last.extend_from_slice(&log.v[2 * k..2 * k + 2]);
        last.extend_from_slice(&log.weights[nw * k..nw * (k + 1)]);
    }
    let traj = Trajectory::from_log(py, log)?;
    match r.diverged_at {
        None => Ok(traj),
        Some(t) => {
            let err = DivergenceError::new_err(format!("simulation diverged at t = {t}"));
            let value = err.value(py);
            value.setattr("time", t)?;
            value.setattr("step", (t / s.simulation.dt).round() as u64)?;
            value.setattr("last_state", PyArray1::from_vec(py, last))?;
            value.setattr("trajectory", Py::new(py, traj)?)?;
            Err(err)
        }
    }
}

/// What a pickled Simulator carries: its scenario, time and joint state [q, v, W].
type SimulatorState = (PyScenario, f64, Vec<f64>);

/// Rebuild a pickled Simulator (see `Simulator.__reduce__`).
#[pyfunction]
fn _restore_simulator(
    scenario: PyRef<'_, PyScenario>,
    time: f64,
    state: Vec<f64>,
) -> PyResult<Simulator> {
    let mut sim = build(scenario.inner.clone())?;
    let x = PlantState::from_slice(&state).ok_or_else(|| {
        PyValueError::new_err("state: a pickled simulator needs at least 5 numbers")
    })?;
    sim.inner
        .set_state(x, &state[PlantState::DIM..], time)
        .map_err(to_py)?;
    Ok(sim)
}

/// Metrics of a trajectory's columns (see `nhtrack.metrics`).
#[pyfunction]
#[pyo3(signature = (t, q, q_ref, tau, tau_applied, thresholds))]
fn metrics<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArray1<'py, f64>,
    q_ref: PyReadonlyArray1<'py, f64>,
    tau: PyReadonlyArray1<'py, f64>,
    tau_applied: PyReadonlyArray1<'py, f64>,
    thresholds: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    fn sl<'a>(a: &'a PyReadonlyArray1<'_, f64>, name: &str) -> PyResult<&'a [f64]> {
        a.as_slice().map_err(|_| {
            PyValueError::new_err(format!("{name} must be a contiguous float64 array"))
        })
    }
    let m = Metrics::compute(
        sl(&t, "t")?,
        sl(&q, "q")?,
        sl(&q_ref, "q_ref")?,
        sl(&tau, "tau")?,
        sl(&tau_applied, "tau_applied")?,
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
    d.set_item("last_third", tail)?;
    d.set_item("peak_torque", m.peak_torque)?;
    d.set_item("control_energy", m.control_energy)?;
    Ok(d)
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
    c
}

/// Run many scenarios on all cores (see `nhtrack.run_batch`).
#[pyfunction]
#[pyo3(signature = (scenarios, threads = None, keep = "metrics", stride = None, thresholds = vec![0.1, 0.01], progress = None))]
fn run_batch<'py>(
    py: Python<'py>,
    scenarios: Vec<PyRef<'py, PyScenario>>,
    threads: Option<Bound<'py, PyAny>>,
    keep: &str,
    stride: Option<Bound<'py, PyAny>>,
    thresholds: Vec<f64>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let threads = match threads {
        None => None,
        Some(v) => Some(positive_int("threads", &v)? as usize),
    };
    let stride = match stride {
        None => 10,
        Some(v) => positive_int("stride", &v)? as usize,
    };
    let keep = match keep {
        "metrics" => Keep::Metrics,
        "decimated" => Keep::Decimated(stride),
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
        batch::run_batch(&list, threads, keep, &thresholds, cancel, done)
    })?
    .map_err(to_py)?;
    let d = PyDict::new(py);
    let n = results.len();
    if let Some(first) = results.first() {
        let names = metric_columns(&first.metrics);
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

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("PAPER_CENTERS", PAPER_CENTERS.to_vec())?;
    m.add("DivergenceError", m.py().get_type::<DivergenceError>())?;
    m.add_class::<Simulator>()?;
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(metrics, m)?)?;
    m.add_function(wrap_pyfunction!(run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(_restore_simulator, m)?)?;
    m.add_class::<Trajectory>()?;
    m.add_class::<State>()?;
    Ok(())
}
