//! # nhtrack
//!
//! Adaptive neural-network tracking control of uncertain nonholonomic robots, after
//! J. Wang, Z. Qu, M. S. Obeng and X. Wu, "Approximation Based Adaptive Tracking Control of
//! Uncertain Nonholonomic Mechanical Systems". Equation numbers in the documentation are the
//! paper's.
//!
//! The closed loop:
//!
//! ```text
//! plant (true, uncertain)  <-- tau --  adaptive controller (22)-(23)
//!     |  q, v                                ^   u*, u*', P x_e
//!     v                                      |
//! chained transform T1, T2  --> X, u --> kinematic planner (17)-(18)  <-- reference q_d(t)
//! ```
//!
//! ```
//! use nhtrack::PaperSimulator;
//! let mut sim = PaperSimulator::paper().unwrap();
//! let mut log = sim.new_log(10.0, 1e-3, 100).unwrap();
//! sim.run_into(10.0, 1e-3, 100, &mut log).unwrap();
//! let q = sim.state().q;
//! let qd = [2.0 * 10f64.sin(), -2.0 * 10f64.cos(), 10.0];
//! let err = ((q[0] - qd[0]).powi(2) + (q[1] - qd[1]).powi(2) + (q[2] - qd[2]).powi(2)).sqrt();
//! assert!(err < 1e-3);
//! ```

pub mod batch;
pub mod chained;
pub mod chart;
pub mod computed_torque;
pub mod config;
pub mod controller;
mod default_kind;
pub mod dynamic;
pub mod error;
mod exact_array;
pub mod fastmath;
pub mod input_map;
pub mod integral;
pub mod integrate;
pub mod kanayama;
pub mod log;
pub mod memory;
pub mod metrics;
pub mod metrics_stream;
pub mod model;
pub mod neural;
pub mod noise;
pub mod planner;
pub mod plant;
pub mod pool;
pub mod rbf;
pub mod reference;
pub mod regressor;
pub mod riccati;
pub mod robust;
pub mod sampled;
pub mod scenario;
pub mod signals;
pub mod sim;
#[cfg(target_arch = "x86_64")]
mod simd;
mod suggest;
pub mod tracker;
pub mod traction;
mod validate;

#[cfg(feature = "python")]
mod python;

pub use config::{PaperSimulator, SimConfig};
pub use controller::{
    AdaptiveController, ComputedTorque, ControlOutput, IntegralAction, NeuralAdaptiveController,
    NeuralGains, RegressorAdaptive, RobustNoNN, Switching,
};
pub use error::{Error, Result};
pub use input_map::InputMap;
pub use integrate::Method;
pub use kanayama::KanayamaPlanner;
pub use log::Log;
pub use model::{Geometry, Inertia};
pub use planner::{KinematicPlanner, Plan, RiccatiPlanner, RiccatiWeights};
pub use plant::{Measurement, Plant, PlantState, SinusoidalDisturbance, UnicycleDynamics};
pub use rbf::RbfNetwork;
pub use reference::{ChainedRef, Circle, RefSample, Reference};
pub use sampled::{HeadingLift, PlantSimulator, SampledController, SampledSimulator, Update};
pub use signals::Signals;
pub use sim::Simulator;
pub use tracker::{Evaluation, Tracker};
pub use traction::{Traction, WheelTraction};

/// The README's Rust example, compiled and run by `cargo test`.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
