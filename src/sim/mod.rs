//! Running the closed loop: the continuous-time [`Simulator`] and its integrators, the
//! sampled-data loop, the log, run-time dispatch over the scenario's component kinds, the
//! batch engine and its memory budget.

#[cfg(feature = "batch")]
pub mod batch;
pub mod config;
pub mod continuous;
pub mod dispatch;
pub mod integrate;
pub mod lanes;
pub mod log;
pub mod memory;
pub mod pool;
pub mod sampled;
pub mod vector;

pub use continuous::Simulator;
