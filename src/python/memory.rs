//! The memory budget from Python (see [`crate::sim::memory`]).

use pyo3::prelude::*;

use super::convert::integer_of;

/// Set the memory budget in bytes (> 0) that runs and batches are checked against before they
/// start (a MemoryError names the setting to change beyond it); None restores the default,
/// half the memory available when first asked.
#[pyfunction]
#[pyo3(signature = (bytes = None))]
pub(crate) fn set_memory_budget(bytes: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
    let value = match bytes {
        None => 0,
        Some(b) => {
            let i = integer_of(b).ok_or_else(|| {
                pyo3::exceptions::PyTypeError::new_err("bytes must be an integer or None")
            })?;
            match i.extract::<u64>() {
                Ok(n) if n > 0 => n,
                _ => {
                    return Err(pyo3::exceptions::PyValueError::new_err(format!(
                        "bytes must be from 1 to 2^64 - 1 (None: the default), got {i}"
                    )))
                }
            }
        }
    };
    crate::sim::memory::set_budget(value);
    Ok(())
}

/// The memory budget in bytes.
#[pyfunction]
pub(crate) fn memory_budget() -> u64 {
    crate::sim::memory::budget()
}
