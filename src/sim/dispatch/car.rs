//! Run-time choice of the car's reference and controller, for scenario files and Python (the
//! car's counterpart of the unicycle's enums in [`crate::sim::dispatch`]).

use crate::chained::Car;
use crate::control::computed_torque::SystemComputedTorque;
use crate::control::neural::NeuralAdaptiveController;
use crate::control::robust::RobustNoNN;
use crate::control::signals::Signals;
use crate::control::{AdaptiveController, ControlOutput};
use crate::error::Result;
use crate::planner::RiccatiPlanner;
use crate::plant::CarDynamics;
use crate::reference::car::{CarReference, FlatOutput, LaneChange, SineRoad};
use crate::reference::Circle;
use crate::sim::continuous::Simulator;

/// The sampled-data controller a [`crate::scenario::Scenario`] with `robot.kind = "car"`
/// builds, as on the car.
pub type CarScenarioController = crate::sim::sampled::SampledController<
    CarReference<AnyFlatOutput>,
    RiccatiPlanner<4>,
    AnyCarController,
    4,
>;

/// The sampled-data simulator a [`crate::scenario::Scenario`] with `robot.kind = "car"` and
/// `simulation.mode = "sampled"` builds.
pub type CarSampledSimulator = crate::sim::sampled::SampledSimulator<
    CarDynamics,
    CarReference<AnyFlatOutput>,
    RiccatiPlanner<4>,
    AnyCarController,
    4,
>;

/// The simulator a [`crate::scenario::Scenario`] with `robot.kind = "car"` builds.
pub type CarScenarioSimulator =
    Simulator<CarDynamics, CarReference<AnyFlatOutput>, RiccatiPlanner<4>, AnyCarController, 4>;

/// Any of the car's flat outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum AnyFlatOutput {
    /// A lane change.
    LaneChange(LaneChange),
    /// A sinusoidal road.
    SineRoad(SineRoad),
    /// A circle (the car's path chart).
    Circle(Circle),
}

impl FlatOutput for AnyFlatOutput {
    fn settles_after(&self) -> Option<f64> {
        match self {
            AnyFlatOutput::LaneChange(o) => o.settles_after(),
            AnyFlatOutput::SineRoad(o) => o.settles_after(),
            AnyFlatOutput::Circle(o) => o.settles_after(),
        }
    }

    fn fast_window(&self) -> Option<(f64, f64)> {
        match self {
            AnyFlatOutput::LaneChange(o) => o.fast_window(),
            AnyFlatOutput::SineRoad(o) => o.fast_window(),
            AnyFlatOutput::Circle(o) => o.fast_window(),
        }
    }

    fn heading(&self, t: f64) -> Option<f64> {
        match self {
            AnyFlatOutput::LaneChange(o) => o.heading(t),
            AnyFlatOutput::SineRoad(o) => o.heading(t),
            AnyFlatOutput::Circle(o) => o.heading(t),
        }
    }

    #[inline]
    fn at(&self, t: f64) -> ([f64; 5], [f64; 5]) {
        match self {
            AnyFlatOutput::LaneChange(o) => o.at(t),
            AnyFlatOutput::SineRoad(o) => o.at(t),
            AnyFlatOutput::Circle(o) => o.at(t),
        }
    }
}

/// The controllers that drive the car.
#[allow(clippy::large_enum_variant)] // one per simulator; boxing would add an indirection per call
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum AnyCarController {
    /// (22)-(23) with the network input (20) of the chain of length 4.
    Neural(NeuralAdaptiveController<4, Car>),
    /// (22) without the network.
    Robust(RobustNoNN<Car>),
    /// Computed torque with the car's model.
    ComputedTorque(SystemComputedTorque<Car, 4>),
}

impl AdaptiveController<4> for AnyCarController {
    fn weight_len(&self) -> usize {
        match self {
            AnyCarController::Neural(c) => c.weight_len(),
            AnyCarController::Robust(c) => AdaptiveController::<4>::weight_len(c),
            AnyCarController::ComputedTorque(c) => c.weight_len(),
        }
    }

    fn initial_weights(&self, w: &mut [f64]) {
        match self {
            AnyCarController::Neural(c) => c.initial_weights(w),
            AnyCarController::Robust(c) => AdaptiveController::<4>::initial_weights(c, w),
            AnyCarController::ComputedTorque(c) => c.initial_weights(w),
        }
    }

    #[inline(always)]
    fn control(&mut self, s: &Signals<4>, w: &[f64], w_dot: &mut [f64]) -> Result<ControlOutput> {
        match self {
            AnyCarController::Neural(c) => c.control(s, w, w_dot),
            AnyCarController::Robust(c) => c.control(s, w, w_dot),
            AnyCarController::ComputedTorque(c) => c.control(s, w, w_dot),
        }
    }

    fn activations(&self) -> &[f64] {
        match self {
            AnyCarController::Neural(c) => c.activations(),
            AnyCarController::Robust(_) | AnyCarController::ComputedTorque(_) => &[],
        }
    }
}
