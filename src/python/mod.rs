//! Python bindings (feature "python"): the only place that knows pyo3, one file per class or
//! job. No control logic here: arguments are converted, validated by the core, and results
//! moved into numpy.

mod batch;
mod controller;
mod convert;
mod errors;
mod keywords;
mod memory;
mod plant;
mod reference;
mod scenario;
mod simulator;
mod trajectory;
mod vector;

use pyo3::prelude::*;

use crate::control::rbf::PAPER_CENTERS;
use batch::{friction_needed, metrics, run_batch, run_scenario};
use controller::{_restore_controller, Controller};
use errors::DivergenceError;
use memory::{memory_budget, set_memory_budget};
use plant::{_restore_plant, Plant};
use reference::Reference;
use scenario::PyScenario;
use simulator::{_restore_simulator, Simulator};
use trajectory::{_restore_state, _restore_trajectory, State, Trajectory};

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("PAPER_CENTERS", PAPER_CENTERS.to_vec())?;
    m.add("DivergenceError", m.py().get_type::<DivergenceError>())?;
    m.add_class::<Simulator>()?;
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(metrics, m)?)?;
    m.add_function(wrap_pyfunction!(friction_needed, m)?)?;
    m.add_function(wrap_pyfunction!(set_memory_budget, m)?)?;
    m.add_function(wrap_pyfunction!(memory_budget, m)?)?;
    m.add_function(wrap_pyfunction!(run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(_restore_simulator, m)?)?;
    m.add_class::<Trajectory>()?;
    m.add_class::<State>()?;
    m.add_class::<Plant>()?;
    m.add_class::<Controller>()?;
    m.add_class::<Reference>()?;
    m.add_class::<vector::PlantBatch>()?;
    m.add_function(wrap_pyfunction!(vector::_restore_plant_batch, m)?)?;
    m.add_function(wrap_pyfunction!(vector::tracking_observation, m)?)?;
    m.add_function(wrap_pyfunction!(_restore_plant, m)?)?;
    m.add_function(wrap_pyfunction!(_restore_controller, m)?)?;
    m.add_function(wrap_pyfunction!(_restore_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(_restore_state, m)?)?;
    Ok(())
}
