//! Errors crossing into Python: `ValueError` for bad input, `DivergenceError` with the
//! records up to a blow-up.

use numpy::PyArray1;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use super::trajectory::Trajectory;
use crate::error::Error;

create_exception!(
    nhtrack._core,
    DivergenceError,
    PyRuntimeError,
    "The closed loop produced a non-finite state or one beyond the divergence bound."
);

pub(crate) fn to_py(e: Error) -> PyErr {
    match e {
        Error::Divergence { .. } => Python::attach(|py| divergence_with_trajectory(py, e, None)),
        Error::Memory { .. } => pyo3::exceptions::PyMemoryError::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// A DivergenceError with attributes `time`, `step`, `last_state` (numpy) and `trajectory`
/// (the records up to the divergence, or None).
pub(crate) fn divergence_with_trajectory(
    py: Python<'_>,
    e: Error,
    trajectory: Option<Trajectory>,
) -> PyErr {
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
