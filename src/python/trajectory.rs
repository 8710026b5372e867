//! `Trajectory` (a recorded run, numpy views of its log) and `State` (a simulator's state).

use numpy::ndarray::ArrayViewMut;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use crate::sim::log::Log;

/// A recorded run; every field is a numpy array with one row per record.
#[pyclass(module = "nhtrack._core", frozen)]
pub struct Trajectory {
    /// time of each record [s], (N,)
    #[pyo3(get)]
    t: Py<PyAny>,
    /// configuration q = [x, y, theta] (m, m, rad), (N, 3)
    #[pyo3(get)]
    q: Py<PyAny>,
    /// reference q_d at each record, (N, 3)
    #[pyo3(get)]
    q_ref: Py<PyAny>,
    /// velocities v = [v1, v2] (m/s, rad/s), (N, 2)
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

/// Owns a trajectory's log while numpy arrays view its columns; when the last array is gone
/// the log is dropped and its memory goes back to [`crate::sim::pool`] for the next run. (A view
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
    /// q and q_ref have the robot's n columns (3 for the unicycle, 4 for the car); the weights
    /// are l x 2 (m = 2 inputs), so l = n_weights / 2.
    pub(crate) fn from_log(py: Python<'_>, mut log: Log) -> PyResult<Self> {
        let n = log.len();
        let nodes = log.n_weights() / 2;
        let dim = log.dim();
        let c = log.columns_mut().map(|v| Column::of(v));
        let owner = Bound::new(py, LogMemory { _log: log })?;
        let o = &owner;
        let d1 = numpy::ndarray::Ix1(n);
        let d2 = |w: usize| numpy::ndarray::Ix2(n, w);
        // SAFETY: every column belongs to the log now owned by `owner`.
        unsafe {
            Ok(Self {
                t: c[0].view(o, d1)?,
                q: c[1].view(o, d2(dim))?,
                q_ref: c[2].view(o, d2(dim))?,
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

    /// One figure of the run (`nhtrack.plotting.plot_trajectory`): errors, torques, the x-y
    /// path and the weights, a matplotlib `Figure` outside pyplot (needs matplotlib).
    fn plot<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import("nhtrack.plotting")?
            .getattr("plot_trajectory")?
            .call1((slf,))
    }

    /// Pickle (and deep-copy) as its arrays.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py, (Vec<Py<PyAny>>,)>> {
        let restore = py.import("nhtrack._core")?.getattr("_restore_trajectory")?;
        let fields = [
            &self.t,
            &self.q,
            &self.q_ref,
            &self.v,
            &self.u,
            &self.u_star,
            &self.tau,
            &self.tau_applied,
            &self.weights,
            &self.psi_max,
        ];
        Ok((restore, (fields.iter().map(|f| f.clone_ref(py)).collect(),)))
    }
}

/// What `__reduce__` returns: the function that rebuilds an object, and its arguments.
type Reduced<'py, A> = (Bound<'py, PyAny>, A);

/// A State's q, v and weights.
type StateArrays = (Py<PyAny>, Py<PyAny>, Py<PyAny>);

/// Rebuild a pickled Trajectory from its ten arrays, in field order.
#[pyfunction]
pub(crate) fn _restore_trajectory(py: Python<'_>, fields: Vec<Py<PyAny>>) -> PyResult<Trajectory> {
    let [t, q, q_ref, v, u, u_star, tau, tau_applied, weights, psi_max]: [Py<PyAny>; 10] = fields
        .try_into()
        .map_err(|_| PyRuntimeError::new_err("a pickled Trajectory holds ten arrays"))?;
    let len = t.bind(py).len()?;
    Ok(Trajectory {
        t,
        q,
        q_ref,
        v,
        u,
        u_star,
        tau,
        tau_applied,
        weights,
        psi_max,
        len,
    })
}

/// The state of a simulator: q, v and the weights W (l x 2).
#[pyclass(module = "nhtrack._core", frozen)]
pub struct State {
    /// q = [x, y, theta] (m, m, rad), (3,)
    #[pyo3(get)]
    pub(crate) q: Py<PyAny>,
    /// v = [v1, v2] (m/s, rad/s), (2,)
    #[pyo3(get)]
    pub(crate) v: Py<PyAny>,
    /// weights W, (l, 2)
    #[pyo3(get)]
    pub(crate) weights: Py<PyAny>,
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

    /// Pickle (and deep-copy) as its arrays.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py, StateArrays>> {
        let restore = py.import("nhtrack._core")?.getattr("_restore_state")?;
        Ok((
            restore,
            (
                self.q.clone_ref(py),
                self.v.clone_ref(py),
                self.weights.clone_ref(py),
            ),
        ))
    }
}

/// Rebuild a pickled State.
#[pyfunction]
pub(crate) fn _restore_state(q: Py<PyAny>, v: Py<PyAny>, weights: Py<PyAny>) -> State {
    State { q, v, weights }
}
