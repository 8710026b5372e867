//! Every number of Section 4 in one place, each overridable, and a builder for the paper's
//! closed loop.

use nalgebra::{Vector2, Vector3};

use crate::chained::model::{Geometry, Inertia};
use crate::control::input_map::InputMap;
use crate::control::rbf::{RbfNetwork, PAPER_CENTERS};
use crate::control::tracker::Tracker;
use crate::control::{NeuralAdaptiveController, NeuralGains, Switching};
use crate::error::Result;
use crate::planner::{RiccatiPlanner, RiccatiWeights};
use crate::plant::{PlantState, SinusoidalDisturbance, UnicycleDynamics};
use crate::reference::Circle;
use crate::sim::continuous::Simulator;
use crate::sim::integrate::Method;
use crate::validate;

/// The simulator type of the paper's setup: unicycle (29), circle, planner (17)-(18),
/// controller (22)-(23).
pub type PaperSimulator =
    Simulator<UnicycleDynamics, Circle, RiccatiPlanner<3>, NeuralAdaptiveController>;

/// Section 4's initial state q(0) = [3, 0, 0.5], q'(0) = 0.
pub const PAPER_INITIAL_Q: [f64; 3] = [3.0, 0.0, 0.5];

/// All settings of the paper's simulation. [`SimConfig::paper`] holds Section 4's numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// m0 \[kg\] (Section 4: 0.5)
    pub mass: f64,
    /// I0 [kg m^2] (0.5)
    pub inertia: f64,
    /// R \[m\] (0.1)
    pub wheel_radius: f64,
    /// L \[m\] (1.0)
    pub half_axle: f64,
    /// d1(t) (none in the paper)
    pub disturbance: SinusoidalDisturbance,
    /// Circle radius \[m\] (2)
    pub radius: f64,
    /// Circle rate [rad/s] (1)
    pub rate: f64,
    /// q1 (10)
    pub q1: f64,
    /// diag(Q2) (10, 10)
    pub q2: [f64; 2],
    /// r1 (0.01)
    pub r1: f64,
    /// r2 (0.01)
    pub r2: f64,
    /// k1 (10)
    pub k1: f64,
    /// k2 (10)
    pub k2: f64,
    /// Gamma = gamma I (10)
    pub gamma: f64,
    /// sigma-modification (0)
    pub leakage: f64,
    /// `None`: sgn as written; `Some(eps)`: tanh(u_e / eps)
    pub boundary: Option<f64>,
    /// Center values, one node each, all coordinates equal (the nine of Section 4)
    pub centers: Vec<f64>,
    /// eta (1)
    pub width: f64,
    /// Network input (20)
    pub input_map: InputMap,
    /// q(0) = [3, 0, 0.5]
    pub q0: [f64; 3],
    /// v(0) = [0, 0]
    pub v0: [f64; 2],
    /// Integrator (RK4)
    pub method: Method,
}

impl SimConfig {
    /// Section 4 of the paper.
    pub fn paper() -> Self {
        // every number from the domain types' own Section-4 constructors and constants
        let (inertia, geometry) = (Inertia::PAPER, Geometry::PAPER);
        let w = RiccatiWeights::paper(3);
        let g = NeuralGains::paper();
        Self {
            mass: inertia.mass,
            inertia: inertia.inertia,
            wheel_radius: geometry.wheel_radius,
            half_axle: geometry.half_axle,
            disturbance: SinusoidalDisturbance::zero(),
            radius: Circle::PAPER_RADIUS,
            rate: Circle::PAPER_RATE,
            q1: w.q1,
            q2: [w.q2[0], w.q2[1]],
            r1: w.r1,
            r2: w.r2,
            k1: g.k1[0],
            k2: g.k2[0],
            gamma: g.gamma,
            leakage: g.leakage,
            boundary: None,
            centers: PAPER_CENTERS.to_vec(),
            width: RbfNetwork::PAPER_WIDTH,
            input_map: InputMap::Paper,
            q0: PAPER_INITIAL_Q,
            v0: [0.0, 0.0],
            method: Method::Rk4,
        }
    }

    /// The controller's gains.
    pub fn gains(&self) -> Result<NeuralGains> {
        let switching = match self.boundary {
            None => Switching::Sign,
            Some(eps) => Switching::boundary_layer(eps)?,
        };
        let g = NeuralGains {
            k1: [self.k1; 2],
            k2: [self.k2; 2],
            gamma: self.gamma,
            leakage: self.leakage,
            switching,
        };
        g.validate()?;
        Ok(g)
    }

    /// Validate everything and build the simulator.
    pub fn build(&self) -> Result<PaperSimulator> {
        let inertia = Inertia::new(self.mass, self.inertia)?;
        let geometry = Geometry::new(self.wheel_radius, self.half_axle)?;
        let plant = UnicycleDynamics::new(inertia, geometry, self.disturbance);
        let reference = Circle::new(self.radius, self.rate)?;
        let planner = RiccatiPlanner::<3>::new(RiccatiWeights {
            q1: self.q1,
            r1: self.r1,
            q2: self.q2.to_vec(),
            r2: self.r2,
        })?;
        let network = RbfNetwork::diagonal(self.input_map.dim(), 2, &self.centers, self.width)?;
        let controller =
            NeuralAdaptiveController::new(geometry, self.gains()?, network, self.input_map)?;
        validate::all_finite("q0", &self.q0)?;
        validate::all_finite("v0", &self.v0)?;
        let initial = PlantState::new(Vector3::from(self.q0), Vector2::from(self.v0));
        Simulator::new(
            plant,
            Tracker::new(reference, planner, controller),
            initial,
            0.0,
            self.method,
        )
    }
}

impl Default for SimConfig {
    fn default() -> Self {
        Self::paper()
    }
}

impl PaperSimulator {
    /// The paper's simulation, Section 4.
    pub fn paper() -> Result<Self> {
        SimConfig::paper().build()
    }
}
