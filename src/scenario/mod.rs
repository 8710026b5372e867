//! Scenario files: one TOML schema for everything a run needs, read by Rust (serde) and Python.
//! Every key has a default (Section 4 of the paper), unknown keys are rejected, and every
//! invalid value is reported with its key, e.g. `robot.mass must be > 0, got -1`.
//!
//! ```toml
//! [robot]            # the true plant
//! mass = 0.5
//! [nominal]          # what the controller believes (each key defaults to the robot's)
//! wheel_radius = 0.1
//! [reference]
//! kind = "circle"    # circle | arc | profile | path
//! [controller]
//! kind = "neural"    # neural | robust | computed_torque | regressor | integral
//! [simulation]
//! t_end = 10.0
//! ```

mod built;
mod car;
mod default_kind;
mod defaults;
pub use defaults::{CAR_BOUNDARY, CAR_K1, CAR_K2};
mod exact_array;
mod values;

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::chained::model::{Geometry, Inertia};
use crate::chart::{Frame, PathChart};
use crate::control::computed_torque::ComputedTorque;
use crate::control::input_map::{InputMap, NetworkInput};
use crate::control::integral::IntegralAction;
use crate::control::neural::NeuralAdaptiveController;
use crate::control::rbf::{RbfNetwork, PAPER_CENTERS};
use crate::control::regressor::RegressorAdaptive;
use crate::control::robust::RobustNoNN;
use crate::control::tracker::Tracker;
use crate::control::{NeuralGains, Switching};
use crate::error::{Error, Result};
use crate::metrics::stream::MetricsStream;
use crate::metrics::Metrics;
use crate::planner::kanayama::KanayamaPlanner;
use crate::planner::{RiccatiPlanner, RiccatiWeights};
use crate::plant::{
    BandLimitedNoise, PlantState, SensorNoise, SinusoidalDisturbance, UnicycleDynamics,
};
use crate::reference::car::{LaneChange, SineRoad};
use crate::reference::{
    Arc, Circle, PathSpline, Reference, Requirement, Road, Segment, Sines, SpeedProfile, Spline,
};
use crate::sim::continuous::Simulator;
use crate::sim::dispatch::{
    AnyChart, AnyController, AnyPlanner, AnyReference, ScenarioReference, ScenarioSimulator,
};
use crate::sim::integrate::{Method, Tolerance};
use crate::sim::log::Log;
use crate::sim::sampled::{PlantSimulator, SampledController, SampledSimulator};
use built::Built;

/// The sampled-data simulator a scenario builds.
pub type SampledScenarioSimulator =
    SampledSimulator<UnicycleDynamics, ScenarioReference, AnyPlanner, AnyController>;

/// The sampled-data controller a scenario builds ([`Scenario::build_controller`]).
pub type ScenarioController = SampledController<ScenarioReference, AnyPlanner, AnyController>;

/// A complete run description. `Scenario::default()` is Section 4 of the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// The true plant.
    pub robot: Robot,
    /// What the controller believes about the plant.
    pub nominal: Nominal,
    /// The desired trajectory.
    #[serde(deserialize_with = "crate::scenario::default_kind::or_default_kind")]
    pub reference: ReferenceSpec,
    /// Initial state.
    pub initial: Initial,
    /// The kinematic planner.
    #[serde(deserialize_with = "crate::scenario::default_kind::or_default_kind")]
    pub planner: PlannerSpec,
    /// The torque-level controller.
    pub controller: ControllerSpec,
    /// How to run it.
    pub simulation: Simulation,
}

/// `[robot]`: the true plant. For the car (`kind = "car"`) `mass` is the chassis mass,
/// `inertia` its yaw inertia about the rear-axle midpoint, `wheel_radius` the driven rear
/// wheels', `friction` acts on [speed, steering rate] and the disturbance on [drive, steering];
/// `half_axle` and the sensor model are the unicycle's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Robot {
    /// unicycle (the paper's, default) | car
    pub kind: RobotKind,
    /// m0 \[kg\]
    pub mass: f64,
    /// I0 [kg m^2]
    pub inertia: f64,
    /// R \[m\]
    pub wheel_radius: f64,
    /// L \[m\] (the unicycle's)
    pub half_axle: f64,
    /// the car's wheelbase l \[m\] (default [`Robot::WHEELBASE`])
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheelbase: Option<f64>,
    /// the car's steering inertia I_s [kg m^2] (default [`Robot::STEERING_INERTIA`])
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steering_inertia: Option<f64>,
    /// viscous friction on v1 [N s/m] and v2 [N m s/rad]
    #[serde(deserialize_with = "crate::scenario::exact_array::exact")]
    pub friction: [f64; 2],
    /// symmetric limit on each wheel torque [N m]; absent: none
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<f64>,
    /// `[robot.disturbance]`
    pub disturbance: DisturbanceSpec,
    /// `[robot.sensor]`
    pub sensor: SensorSpec,
}

/// `planner.q2` for a chain of length `n`: n - 1 entries.
pub(crate) fn q2_for(q2: &[f64], n: usize, robot: &str) -> Result<Vec<f64>> {
    if q2.len() != n - 1 {
        return Err(Error::Invalid {
            field: "planner.q2".into(),
            reason: format!(
                "{robot}'s chain has n = {n}, so Q2 has {} entries, got {}",
                n - 1,
                q2.len()
            ),
        });
    }
    Ok(q2.to_vec())
}

/// `robot.kind`: which nonholonomic system the scenario drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotKind {
    /// The paper's differentially driven unicycle (n = 3).
    #[default]
    Unicycle,
    /// The car-like robot, rear-wheel drive and front steering (n = 4).
    Car,
}

impl Robot {
    /// The car's wheelbase when `wheelbase` is not given \[m\].
    pub const WHEELBASE: f64 = crate::chained::Car::DEFAULT.wheelbase;
    /// The car's steering inertia when `steering_inertia` is not given [kg m^2].
    pub const STEERING_INERTIA: f64 = crate::chained::CarInertia::DEFAULT.steering_inertia;
    /// The unicycle's half axle when `half_axle` is not given \[m\] (the paper's).
    pub const HALF_AXLE: f64 = Geometry::PAPER.half_axle;
}

impl Default for Robot {
    fn default() -> Self {
        Self {
            kind: RobotKind::Unicycle,
            mass: Inertia::PAPER.mass,
            inertia: Inertia::PAPER.inertia,
            wheel_radius: Geometry::PAPER.wheel_radius,
            half_axle: Robot::HALF_AXLE,
            wheelbase: None,
            steering_inertia: None,
            friction: [0.0, 0.0],
            torque_limit: None,
            disturbance: DisturbanceSpec::default(),
            sensor: SensorSpec::default(),
        }
    }
}

/// `[robot.disturbance]`: d1(t) = a sin(w t + phi) + band-limited noise, per channel
/// (force \[N\], yaw torque [N m]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceSpec {
    /// sinusoid amplitudes
    #[serde(deserialize_with = "crate::scenario::exact_array::exact")]
    pub amplitude: [f64; 2],
    /// sinusoid angular frequencies [rad/s]
    #[serde(deserialize_with = "crate::scenario::exact_array::exact")]
    pub frequency: [f64; 2],
    /// sinusoid phases \[rad\]
    #[serde(deserialize_with = "crate::scenario::exact_array::exact")]
    pub phase: [f64; 2],
    /// bound of the band-limited noise per channel (0: none)
    #[serde(deserialize_with = "crate::scenario::exact_array::exact")]
    pub noise_amplitude: [f64; 2],
    /// bandwidth of the noise \[Hz\]
    pub noise_bandwidth: f64,
}

impl Default for DisturbanceSpec {
    fn default() -> Self {
        Self {
            amplitude: [0.0; 2],
            frequency: [0.0; 2],
            phase: [0.0; 2],
            noise_amplitude: [0.0; 2],
            noise_bandwidth: 5.0,
        }
    }
}

/// `[robot.sensor]`: Gaussian noise on the measured q and v, redrawn at `rate` Hz.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSpec {
    /// standard deviations of x, y \[m\], theta \[rad\]
    #[serde(deserialize_with = "crate::scenario::exact_array::exact")]
    pub q_std: [f64; 3],
    /// standard deviations of v1 [m/s], v2 [rad/s]
    #[serde(deserialize_with = "crate::scenario::exact_array::exact")]
    pub v_std: [f64; 2],
    /// sample rate \[Hz\]
    pub rate: f64,
}

impl Default for SensorSpec {
    fn default() -> Self {
        Self {
            q_std: [0.0; 3],
            v_std: [0.0; 2],
            rate: 1000.0,
        }
    }
}

/// `[nominal]`: the model the controller believes; each key defaults to the robot's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Nominal {
    /// m0 the controller believes (used by `computed_torque` with `model = "nominal"`)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// I0 the controller believes
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia: Option<f64>,
    /// R the controller uses in B2^+
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheel_radius: Option<f64>,
    /// L the controller uses in B2^+
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_axle: Option<f64>,
    /// the car's wheelbase l the controller uses in B2^+
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheelbase: Option<f64>,
    /// friction the controller believes
    #[serde(skip_serializing_if = "Option::is_none")]
    #[serde(default, deserialize_with = "crate::scenario::exact_array::optional")]
    pub friction: Option<[f64; 2]>,
}

/// `[reference]`, selected by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceSpec {
    /// q_d = [r sin(w t), -r cos(w t), w t]
    Circle {
        /// r \[m\]
        #[serde(default = "paper_radius")]
        radius: f64,
        /// w [rad/s]
        #[serde(default = "paper_rate")]
        rate: f64,
    },
    /// constant speed and yaw rate from a start pose
    Arc {
        /// start x \[m\]
        #[serde(default)]
        x0: f64,
        /// start y \[m\]
        #[serde(default = "minus_two")]
        y0: f64,
        /// start heading \[rad\]
        #[serde(default)]
        theta0: f64,
        /// v [m/s]
        #[serde(default = "two")]
        speed: f64,
        /// w [rad/s], non-zero
        #[serde(default = "one")]
        rate: f64,
    },
    /// v_d(t), w_d(t) as sums of sines from a start pose
    Profile {
        /// start x \[m\]
        #[serde(default)]
        x0: f64,
        /// start y \[m\]
        #[serde(default = "minus_two")]
        y0: f64,
        /// start heading \[rad\]
        #[serde(default)]
        theta0: f64,
        /// speed profile v_d(t)
        v: SinesSpec,
        /// turn-rate profile w_d(t), must keep one sign
        w: SinesSpec,
        /// last time the profile is needed \[s\] (default: simulation.t_end)
        #[serde(default, skip_serializing_if = "Option::is_none")]
        horizon: Option<f64>,
    },
    /// lines, arcs and clothoids from a start pose, at a speed profile
    Road {
        /// start x \[m\]
        #[serde(default)]
        x0: f64,
        /// start y \[m\]
        #[serde(default)]
        y0: f64,
        /// start heading \[rad\]
        #[serde(default)]
        theta0: f64,
        /// speed profile v_d(t) > 0 [m/s] (default 1)
        #[serde(default)]
        speed: SinesSpec,
        /// the segments, in order
        #[serde(deserialize_with = "crate::scenario::default_kind::segments")]
        segments: Vec<Segment>,
    },
    /// the car's lane change: x_d = speed t, y_d = width s((t - start) / duration), s a
    /// smooth step of order 9 (`robot.kind = "car"`)
    LaneChange {
        /// x_d' [m/s], > 0
        #[serde(default = "lane_speed")]
        speed: f64,
        /// lateral offset at the end \[m\]
        #[serde(default = "lane_width")]
        width: f64,
        /// when the manoeuvre starts \[s\]
        #[serde(default = "lane_start")]
        start: f64,
        /// how long it takes \[s\], > 0
        #[serde(default = "lane_duration")]
        duration: f64,
    },
    /// the car's sinusoidal road: x_d = speed t, y_d = amplitude sin(2 pi x_d / wavelength)
    /// (`robot.kind = "car"`)
    SineRoad {
        /// x_d' [m/s], > 0
        #[serde(default = "road_speed")]
        speed: f64,
        /// lateral amplitude \[m\]
        #[serde(default = "road_amplitude")]
        amplitude: f64,
        /// wavelength along x \[m\], > 0
        #[serde(default = "road_wavelength")]
        wavelength: f64,
    },
    /// a planar path x(t), y(t) given at times t (a spline through them, flat outputs)
    Path {
        /// times \[s\], increasing
        t: Vec<f64>,
        /// x(t) \[m\]
        x: Vec<f64>,
        /// y(t) \[m\]
        y: Vec<f64>,
        /// cubic (default) | quintic
        #[serde(default)]
        spline: Spline,
    },
}

/// offset + sum_k amplitude_k sin(frequency_k t + phase_k)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SinesSpec {
    /// constant part
    pub offset: f64,
    /// amplitudes
    pub amplitude: Vec<f64>,
    /// angular frequencies [rad/s]
    pub frequency: Vec<f64>,
    /// phases \[rad\]
    pub phase: Vec<f64>,
}

impl Default for SinesSpec {
    fn default() -> Self {
        Self {
            offset: 1.0,
            amplitude: Vec::new(),
            frequency: Vec::new(),
            phase: Vec::new(),
        }
    }
}

impl SinesSpec {
    fn build(&self, field: &str) -> Result<Sines> {
        let phase = if self.phase.is_empty() {
            vec![0.0; self.amplitude.len()]
        } else {
            self.phase.clone()
        };
        Sines::new(self.offset, &self.amplitude, &self.frequency, &phase)
            .map_err(|e| within(field, e))
    }
}

fn minus_two() -> f64 {
    -2.0
}

fn one() -> f64 {
    1.0
}

fn two() -> f64 {
    2.0
}

// the car's references: their own defaults
fn lane_speed() -> f64 {
    LaneChange::default().speed
}
fn lane_width() -> f64 {
    LaneChange::default().width
}
fn lane_start() -> f64 {
    LaneChange::default().start
}
fn lane_duration() -> f64 {
    LaneChange::default().duration
}
fn road_speed() -> f64 {
    SineRoad::default().speed
}
fn road_amplitude() -> f64 {
    SineRoad::default().amplitude
}
fn road_wavelength() -> f64 {
    SineRoad::default().wavelength
}

impl ReferenceSpec {
    /// The value of its `kind` key.
    pub fn kind(&self) -> &'static str {
        match self {
            ReferenceSpec::Circle { .. } => "circle",
            ReferenceSpec::Arc { .. } => "arc",
            ReferenceSpec::Profile { .. } => "profile",
            ReferenceSpec::Road { .. } => "road",
            ReferenceSpec::LaneChange { .. } => "lane_change",
            ReferenceSpec::SineRoad { .. } => "sine_road",
            ReferenceSpec::Path { .. } => "path",
        }
    }
}

impl crate::scenario::default_kind::DefaultKind for ReferenceSpec {
    const DEFAULT_KIND: &'static str = "circle";
}

impl Default for ReferenceSpec {
    fn default() -> Self {
        ReferenceSpec::Circle {
            radius: 2.0,
            rate: 1.0,
        }
    }
}

/// `[initial]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Initial {
    /// q(0) = [x, y, theta] (the car's: [x, y, theta, phi])
    pub q: Vec<f64>,
    /// v(0) = [v1, v2]
    #[serde(deserialize_with = "crate::scenario::exact_array::exact")]
    pub v: [f64; 2],
}

impl Default for Initial {
    fn default() -> Self {
        Self {
            q: crate::sim::config::PAPER_INITIAL_Q.to_vec(),
            v: [0.0, 0.0],
        }
    }
}

/// `[planner]`, selected by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PlannerSpec {
    /// (17)-(18) with Q = diag{q1, Q2}, R = diag{r1, r2}
    Riccati {
        /// q1
        #[serde(default = "paper_q1")]
        q1: f64,
        /// diag(Q2), n - 1 entries (2 for the unicycle, 3 for the car)
        #[serde(default = "paper_q2")]
        q2: Vec<f64>,
        /// r1
        #[serde(default = "paper_r1")]
        r1: f64,
        /// r2
        #[serde(default = "paper_r2")]
        r2: f64,
        /// world | path
        #[serde(default = "world", skip_serializing_if = "is_world")]
        chart: String,
        /// the world chart's frame [x, y, heading] (default: from the reference)
        #[serde(default, skip_serializing_if = "Option::is_none")]
        frame: Option<Vec<f64>>,
    },
    /// Kanayama's law
    Kanayama {
        /// kx [1/s]
        #[serde(default = "ten")]
        kx: f64,
        /// ky [1/m^2]
        #[serde(default = "sixty_four")]
        ky: f64,
        /// ktheta [1/m]
        #[serde(default = "sixteen")]
        ktheta: f64,
        /// world (Kanayama's law is written for it)
        #[serde(default = "world", skip_serializing_if = "is_world")]
        chart: String,
        /// the world chart's frame [x, y, heading] (default: from the reference)
        #[serde(default, skip_serializing_if = "Option::is_none")]
        frame: Option<Vec<f64>>,
    },
}

fn ten() -> f64 {
    10.0
}
// the defaults of a partly given section: the domain types' own Section-4 numbers
fn paper_radius() -> f64 {
    Circle::PAPER_RADIUS
}
fn paper_rate() -> f64 {
    Circle::PAPER_RATE
}
fn paper_q1() -> f64 {
    RiccatiWeights::paper(3).q1
}
fn paper_q2() -> Vec<f64> {
    RiccatiWeights::paper(3).q2
}
fn paper_r1() -> f64 {
    RiccatiWeights::paper(3).r1
}
fn paper_r2() -> f64 {
    RiccatiWeights::paper(3).r2
}
fn sixty_four() -> f64 {
    64.0
}
fn sixteen() -> f64 {
    16.0
}

fn world() -> String {
    "world".into()
}

fn is_world(chart: &str) -> bool {
    chart == "world"
}

/// The chart of the chained form ([`crate::chart`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChartKind {
    /// x1 = theta, x2 = x sin(theta) - y cos(theta), x3 = x cos(theta) + y sin(theta), in a
    /// fixed frame (the paper's)
    #[default]
    World,
    /// the robot's projection onto the reference's path, its lateral deviation and heading
    /// error (Samson's chained form)
    Path,
}

impl ChartKind {
    /// Parse "world" or "path" (as every other kind: exactly); the error names `field`.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `field` for anything else.
    pub fn parse(field: &str, s: &str) -> Result<Self> {
        match s {
            "world" => Ok(ChartKind::World),
            "path" => Ok(ChartKind::Path),
            other => Err(Error::Invalid {
                field: field.into(),
                reason: format!("unknown chart {other:?}; expected \"world\" or \"path\""),
            }),
        }
    }

    /// What this chart needs of the reference (Assumption 3).
    pub fn requirement(&self) -> Requirement {
        match self {
            ChartKind::World => Requirement::TurnRate,
            ChartKind::Path => Requirement::ForwardSpeed,
        }
    }
}

impl PlannerSpec {
    /// The chart and the world chart's frame [x, y, heading], if set.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `planner.chart`, [`Error::Length`] naming `planner.frame`.
    pub fn chart(&self) -> Result<(ChartKind, Option<[f64; 3]>)> {
        let (PlannerSpec::Riccati { chart, frame, .. }
        | PlannerSpec::Kanayama { chart, frame, .. }) = self;
        let kind = ChartKind::parse("planner.chart", chart)?;
        let frame = match frame {
            None => None,
            Some(f) => {
                crate::validate::length("planner.frame", f.len(), 3)?;
                Some([f[0], f[1], f[2]])
            }
        };
        Ok((kind, frame))
    }
}

impl crate::scenario::default_kind::DefaultKind for PlannerSpec {
    const DEFAULT_KIND: &'static str = "riccati";
}

impl Default for PlannerSpec {
    fn default() -> Self {
        let w = RiccatiWeights::paper(3);
        PlannerSpec::Riccati {
            q1: w.q1,
            q2: w.q2,
            r1: w.r1,
            r2: w.r2,
            chart: world(),
            frame: None,
        }
    }
}

/// Which torque-level controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// (22)-(23), the paper
    #[default]
    Neural,
    /// (22) without the network
    Robust,
    /// computed torque with a model
    ComputedTorque,
    /// certainty-equivalence adaptive law estimating mass, inertia and friction (a regressor)
    Regressor,
    /// integral action on u_e
    Integral,
}

impl ControllerKind {
    /// The value of the `kind` key.
    pub fn name(&self) -> &'static str {
        match self {
            ControllerKind::Neural => "neural",
            ControllerKind::Robust => "robust",
            ControllerKind::ComputedTorque => "computed_torque",
            ControllerKind::Regressor => "regressor",
            ControllerKind::Integral => "integral",
        }
    }
}

/// Which model a computed-torque controller uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ModelChoice {
    /// the robot's true parameters (the upper bound)
    #[default]
    True,
    /// the `[nominal]` parameters
    Nominal,
}

/// How sgn(u_e) is realised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SwitchingSpec {
    /// sgn as written
    #[default]
    Sign,
    /// tanh(u_e / boundary)
    Boundary,
}

/// `[controller]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSpec {
    /// neural | robust | computed_torque | regressor | integral
    pub kind: ControllerKind,
    /// k1: one number for both channels (the paper) or [u1 channel, u2 channel]
    pub k1: ChannelGain,
    /// k2, as k1
    pub k2: ChannelGain,
    /// sign | boundary
    pub switching: SwitchingSpec,
    /// boundary-layer width of `switching = "boundary"` (unset: 0.05; set with sgn switching,
    /// it is refused)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boundary: Option<f64>,
    /// Gamma = gamma I
    pub gamma: f64,
    /// sigma-modification
    pub leakage: f64,
    /// the model of `kind = "computed_torque"`: true | nominal (unset: true; set with another
    /// kind, it is refused)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelChoice>,
    /// integral gain of `kind = "integral"` (unset: 5: with the paper's fast planner, 25 and
    /// more destabilise the cascade; set with another kind, it is refused)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ki: Option<f64>,
    /// `[controller.network]`
    pub network: NetworkSpec,
}

impl ControllerSpec {
    /// The boundary layer when `switching = "boundary"` leaves `boundary` unset.
    pub const BOUNDARY: f64 = 0.05;
    /// The integral gain when `kind = "integral"` leaves `ki` unset.
    pub const KI: f64 = 5.0;
}

impl Default for ControllerSpec {
    fn default() -> Self {
        let g = NeuralGains::paper();
        Self {
            kind: ControllerKind::Neural,
            k1: ChannelGain::Both(g.k1[0]),
            k2: ChannelGain::Both(g.k2[0]),
            switching: SwitchingSpec::Sign,
            boundary: None,
            gamma: g.gamma,
            leakage: g.leakage,
            model: None,
            ki: None,
            network: NetworkSpec::default(),
        }
    }
}

/// A gain of (22) per input channel: one number for both (the paper's k1, k2) or
/// [u1 channel, u2 channel].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged, try_from = "toml::Value")]
pub enum ChannelGain {
    /// the same gain on both channels
    Both(f64),
    /// [u1 channel, u2 channel]
    PerChannel([f64; 2]),
}

impl ChannelGain {
    /// The gain of each channel.
    pub fn per_channel(self) -> [f64; 2] {
        match self {
            ChannelGain::Both(k) => [k; 2],
            ChannelGain::PerChannel(k) => k,
        }
    }
}

impl TryFrom<toml::Value> for ChannelGain {
    type Error = String;

    fn try_from(v: toml::Value) -> std::result::Result<Self, String> {
        let number = |v: &toml::Value| match v {
            toml::Value::Float(x) => Some(*x),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        if let Some(k) = number(&v) {
            return Ok(ChannelGain::Both(k));
        }
        match v
            .as_array()
            .map(|a| a.iter().map(number).collect::<Option<Vec<f64>>>())
        {
            Some(Some(k)) if k.len() == 2 => Ok(ChannelGain::PerChannel([k[0], k[1]])),
            _ => Err(format!(
                "expected a number (both channels) or [u1 channel, u2 channel], got {v}"
            )),
        }
    }
}

/// Center layout of the network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LayoutSpec {
    /// node i has every coordinate equal to `centers[i]` (the paper)
    #[default]
    Diagonal,
    /// `grid_points` values per input on [grid_min, grid_max], every combination
    Grid,
}

/// `[controller.network]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetworkSpec {
    /// paper ([X, X', u*, u*']) | error ([x_e, x_e', u*, u*'])
    pub input: String,
    /// a subset of the input's signals by name (empty: all ten)
    pub signals: Vec<String>,
    /// per-signal scale (empty: 1)
    pub scale: Vec<f64>,
    /// per-signal offset (empty: 0)
    pub offset: Vec<f64>,
    /// diagonal | grid
    pub layout: LayoutSpec,
    /// diagonal center values
    pub centers: Vec<f64>,
    /// grid: points per input
    pub grid_points: usize,
    /// grid: lowest value
    pub grid_min: f64,
    /// grid: highest value
    pub grid_max: f64,
    /// eta of (10)
    pub width: f64,
}

impl Default for NetworkSpec {
    fn default() -> Self {
        Self {
            input: "paper".into(),
            signals: Vec::new(),
            scale: Vec::new(),
            offset: Vec::new(),
            layout: LayoutSpec::Diagonal,
            centers: PAPER_CENTERS.to_vec(),
            grid_points: 3,
            grid_min: -1.0,
            grid_max: 1.0,
            width: RbfNetwork::PAPER_WIDTH,
        }
    }
}

/// Continuous (the paper's) or sampled-data control.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ModeSpec {
    /// the controller inside every integration stage, W integrated with the plant
    #[default]
    Continuous,
    /// the controller at `control_period`, torque held in between
    Sampled,
}

/// `[simulation]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Simulation {
    /// end time \[s\]
    pub t_end: f64,
    /// integration step \[s\]
    pub dt: f64,
    /// rk4 | euler | rk45 (adaptive Dormand-Prince; `dt` is then the output interval)
    pub integrator: String,
    /// record every this many steps (continuous) or ticks (sampled)
    pub log_every: u64,
    /// seed of every random effect
    pub seed: u64,
    /// continuous | sampled
    pub mode: ModeSpec,
    /// control period \[s\] in sampled mode
    pub control_period: f64,
    /// relative tolerance of `integrator = "rk45"` (unset: 1e-6, [`Tolerance::default`]); set with
    /// a fixed-step integrator, it is refused
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    /// absolute tolerance of `integrator = "rk45"` (unset: 1e-9), as `rtol`
    #[serde(skip_serializing_if = "Option::is_none")]
    pub atol: Option<f64>,
}

impl Default for Simulation {
    fn default() -> Self {
        Self {
            t_end: 10.0,
            dt: 1e-3,
            integrator: "rk4".into(),
            log_every: 1,
            seed: 0,
            mode: ModeSpec::Continuous,
            control_period: 1e-3,
            rtol: None,
            atol: None,
        }
    }
}

/// The world chart's frame a reference implies: its centre of curvature at the start, turned
/// by its start heading. For a circle about the origin that is the world frame itself (`None`),
/// for an arc its centre. The world chart's x2, x3 are then the robot's distances from that
/// centre (x2 = the radius on a circle, as in the paper), and they move with the reference when
/// the user moves the whole scene. (The world chart needs w_d != 0, so the centre is finite.)
fn default_frame(r: &AnyReference) -> Result<Option<Frame>> {
    if let AnyReference::Circle(_) = r {
        return Ok(None);
    }
    let start = match r {
        AnyReference::Path(p) => p.times()[0],
        _ => 0.0,
    };
    let s = r.sample(start);
    let radius = s.v[0] / s.v[1];
    let (sin, cos) = s.q[2].sin_cos();
    Frame::new([s.q[0] - radius * sin, s.q[1] + radius * cos], s.q[2])
        .map(Some)
        .map_err(|e| within("planner", e))
}

/// Prefix an error's field with the TOML section it came from.
pub(crate) fn within(section: &str, e: Error) -> Error {
    let p = |f: String| format!("{section}.{f}");
    match e {
        Error::NonFinite { field, value } => Error::NonFinite {
            field: p(field),
            value,
        },
        Error::NonPositive { field, value } => Error::NonPositive {
            field: p(field),
            value,
        },
        Error::Negative { field, value } => Error::Negative {
            field: p(field),
            value,
        },
        Error::Length {
            field,
            expected,
            got,
        } => Error::Length {
            field: p(field),
            expected,
            got,
        },
        Error::Invalid { field, reason } => Error::Invalid {
            field: p(field),
            reason,
        },
        Error::Memory { field, reason } => Error::Memory {
            field: p(field),
            reason,
        },
        // the section whose weights gave an unsolvable equation
        Error::Riccati(why) => Error::Invalid {
            field: section.into(),
            reason: format!("Riccati equation (18) could not be solved for its weights: {why}"),
        },
        other => other,
    }
}

impl Scenario {
    /// Section 4 of the paper.
    pub fn paper() -> Self {
        Self::default()
    }

    /// Parse a TOML document (unknown keys are errors). A `[reference]` or `[planner]`
    /// section without `kind` is the default kind's (the paper's circle and Riccati planner).
    /// A document with `robot.kind = "car"` starts from [`Scenario::car`]: the keys it does
    /// not set are the car's defaults.
    ///
    /// # Errors
    ///
    /// A parse error, an unknown key (with a suggestion), or any invalid value, named by its key
    /// ([`Scenario::validate`]: one validation, at construction).
    pub fn from_toml_str(text: &str) -> Result<Self> {
        // a car's document starts from the car's defaults
        if let Ok(document) = toml::from_str::<toml::Table>(text) {
            if let Some(kind @ RobotKind::Car) = defaults::kind_of(&document) {
                return defaults::over_defaults(kind, document);
            }
        }
        let s: Self = toml::from_str(text).map_err(|e: toml::de::Error| Error::Invalid {
            field: "scenario".into(),
            reason: crate::suggest::with_suggestion(e.to_string().trim_end()),
        })?;
        s.validate()?;
        Ok(s)
    }

    /// Check every value: build what the scenario describes (the simulator of its mode), so
    /// that whatever a run would refuse is refused here, with its key.
    ///
    /// # Errors
    ///
    /// Any invalid key, named.
    pub fn validate(&self) -> Result<()> {
        if self.is_car() {
            self.build_car()?;
            if self.simulation.mode == ModeSpec::Sampled {
                self.build_car_sampled()?;
            }
            return Ok(());
        }
        self.build()?;
        if self.simulation.mode == ModeSpec::Sampled {
            self.build_sampled()?;
        }
        Ok(())
    }

    /// A scenario from a TOML value (say, built from a Python dict). Errors name the key,
    /// e.g. "robot.mass: invalid type: string \"x\", expected f64". As for a document, a
    /// `[reference]` or `[planner]` table without `kind` is the default kind's.
    ///
    /// # Errors
    ///
    /// As [`Scenario::from_toml_str`].
    pub fn from_toml_value(value: toml::Value) -> Result<Self> {
        if let toml::Value::Table(document) = &value {
            if let Some(kind @ RobotKind::Car) = defaults::kind_of(document) {
                let toml::Value::Table(document) = value else {
                    unreachable!("matched above")
                };
                return defaults::over_defaults(kind, document);
            }
        }
        Self::from_whole_value(value)
    }

    /// A scenario from a TOML value that holds every key it sets (no kind's defaults merged).
    pub(crate) fn from_whole_value(value: toml::Value) -> Result<Self> {
        let s = Self::deserialize(value).map_err(|e| {
            let text = e.to_string();
            let text = text.trim_end();
            // the deserializer's "message\nin `key`" as "key: message"
            let (mut field, mut reason) = match text.rsplit_once("\nin `") {
                Some((message, key)) => (key.trim_end_matches('`').to_string(), message.trim_end()),
                None => ("scenario".to_string(), text),
            };
            // a section selected by kind names the key inside it first ("speed: invalid ..."):
            // that is the end of the dotted key
            if let Some((key, rest)) = reason.split_once(": ") {
                let is_key = |c: char| c.is_ascii_alphanumeric() || "_[]".contains(c);
                if field != "scenario" && !key.is_empty() && key.chars().all(is_key) {
                    field = format!("{field}.{key}");
                    reason = rest;
                }
            }
            Error::Invalid {
                field,
                reason: crate::suggest::with_suggestion(reason),
            }
        })?;
        s.validate()?;
        Ok(s)
    }

    /// Read a TOML file.
    pub fn from_toml_file(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Invalid {
            field: "scenario".into(),
            reason: format!("cannot read {}: {e}", path.display()),
        })?;
        Self::from_toml_str(&text)
    }

    /// The scenario as TOML ([`Scenario::to_value`]'s keys).
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(&self.to_value()?).map_err(|e| Error::Invalid {
            field: "scenario".into(),
            reason: e.to_string(),
        })
    }

    /// The scenario as a TOML value, every key its robot reads: a car's leaves out the
    /// unicycle's `robot.half_axle`, `robot.sensor` and the disturbance's noise (which it
    /// refuses when set).
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `scenario` if it cannot be written (a NaN in a key holds).
    pub fn to_value(&self) -> Result<toml::Value> {
        let mut v = toml::Value::try_from(self).map_err(|e| Error::Invalid {
            field: "scenario".into(),
            reason: e.to_string(),
        })?;
        if self.is_car() {
            if let Some(robot) = v.get_mut("robot").and_then(|r| r.as_table_mut()) {
                robot.remove("half_axle");
                robot.remove("sensor");
                if let Some(d) = robot.get_mut("disturbance").and_then(|d| d.as_table_mut()) {
                    d.remove("noise_amplitude");
                    d.remove("noise_bandwidth");
                }
            }
        }
        Ok(v)
    }

    /// The true plant (the unicycle's; [`Scenario::car_plant`] for the car).
    ///
    /// # Errors
    ///
    /// Any invalid `robot.*` key, named; `robot.kind = "car"`.
    pub fn plant(&self) -> Result<UnicycleDynamics> {
        self.unicycle_only()?;
        self.check_robot_keys()?;
        let r = &self.robot;
        let w = |e| within("robot", e);
        let inertia = Inertia::new(r.mass, r.inertia).map_err(w)?;
        let geometry = Geometry::new(r.wheel_radius, r.half_axle).map_err(w)?;
        let d = &r.disturbance;
        let sine = SinusoidalDisturbance::new(d.amplitude, d.frequency, d.phase).map_err(w)?;
        let mut plant = UnicycleDynamics::new(inertia, geometry, sine)
            .with_friction(r.friction)
            .map_err(w)?;
        if let Some(limit) = r.torque_limit {
            plant = plant.with_torque_limit(limit).map_err(w)?;
        }
        if d.noise_amplitude != [0.0, 0.0] {
            let noise =
                BandLimitedNoise::new(d.noise_amplitude, d.noise_bandwidth, self.simulation.seed)
                    .map_err(w)?;
            plant = plant.with_noise_disturbance(noise);
        }
        let s = &r.sensor;
        let sensor = SensorNoise::new(s.q_std, s.v_std, s.rate, self.simulation.seed).map_err(w)?;
        Ok(plant.with_sensor_noise(sensor))
    }

    /// The model the controller believes: `[nominal]` with the robot's values as defaults.
    pub fn nominal_model(&self) -> Result<(Inertia, Geometry, [f64; 2])> {
        let (r, n) = (&self.robot, &self.nominal);
        let w = |e| within("nominal", e);
        let inertia =
            Inertia::new(n.mass.unwrap_or(r.mass), n.inertia.unwrap_or(r.inertia)).map_err(w)?;
        let geometry = Geometry::new(
            n.wheel_radius.unwrap_or(r.wheel_radius),
            n.half_axle.unwrap_or(r.half_axle),
        )
        .map_err(w)?;
        Ok((inertia, geometry, n.friction.unwrap_or(r.friction)))
    }

    /// The reference (in world coordinates), checked for what the planner's chart needs of it.
    ///
    /// # Errors
    ///
    /// Any invalid `reference.*` key, named.
    pub fn reference(&self) -> Result<AnyReference> {
        self.unicycle_only()?;
        let w = |e| within("reference", e);
        let need = self.planner.chart()?.0.requirement();
        Ok(match &self.reference {
            ReferenceSpec::Circle { radius, rate } => {
                AnyReference::Circle(Circle::with_requirement(*radius, *rate, need).map_err(w)?)
            }
            ReferenceSpec::Arc {
                x0,
                y0,
                theta0,
                speed,
                rate,
            } => AnyReference::Arc(
                Arc::with_requirement(*x0, *y0, *theta0, *speed, *rate, need).map_err(w)?,
            ),
            ReferenceSpec::Profile {
                x0,
                y0,
                theta0,
                v,
                w: wd,
                horizon,
            } => {
                let horizon = horizon.unwrap_or(self.simulation.t_end);
                AnyReference::Profile(Box::new(
                    SpeedProfile::with_requirement(
                        *x0,
                        *y0,
                        *theta0,
                        v.build("reference.v")?,
                        wd.build("reference.w")?,
                        horizon,
                        need,
                    )
                    .map_err(w)?,
                ))
            }
            ReferenceSpec::Road {
                x0,
                y0,
                theta0,
                speed,
                segments,
            } => AnyReference::Road(Box::new(
                Road::new(
                    [*x0, *y0, *theta0],
                    segments,
                    speed.build("reference.speed")?,
                    need,
                )
                .map_err(w)?,
            )),
            ReferenceSpec::Path { t, x, y, spline } => AnyReference::Path(Box::new(
                PathSpline::with_spline(t, x, y, *spline, need).map_err(w)?,
            )),
            ReferenceSpec::LaneChange { .. } | ReferenceSpec::SineRoad { .. } => {
                return Err(Error::Invalid {
                    field: "reference.kind".into(),
                    reason: format!(
                        "{:?} is a reference of the car (robot.kind = \"car\"); the unicycle \
                         follows circle, arc, profile, road or path",
                        self.reference.kind()
                    ),
                })
            }
        })
    }

    /// The reference with its chart: `planner.chart`, and for the world chart the frame
    /// `planner.frame` or, by default, one taken from the reference (its centre of curvature at
    /// the start, turned by its start heading; a circle's is the world frame itself), so
    /// results do not depend on where the user puts the world frame.
    ///
    /// # Errors
    ///
    /// Any invalid `reference.*` or `planner.*` key, named; `planner.chart = "path"` with the
    /// Kanayama planner or computed torque, or with a frame.
    pub fn charted_reference(&self) -> Result<ScenarioReference> {
        let reference = self.reference()?;
        let (chart, frame) = self.planner.chart()?;
        let chart = match chart {
            ChartKind::World => AnyChart::World(
                match frame {
                    Some(f) => {
                        Some(Frame::new([f[0], f[1]], f[2]).map_err(|e| within("planner", e))?)
                    }
                    None => default_frame(&reference)?,
                }
                .filter(|f| !f.is_identity()),
            ),
            ChartKind::Path => {
                let refuse = |field: &str, why: &str| Error::Invalid {
                    field: field.into(),
                    reason: why.into(),
                };
                if frame.is_some() {
                    return Err(refuse(
                        "planner.frame",
                        "the path chart takes no frame (it is the reference's own)",
                    ));
                }
                if matches!(self.planner, PlannerSpec::Kanayama { .. }) {
                    return Err(refuse(
                        "planner.chart",
                        "Kanayama's law is written for the world chart; use kind = \"riccati\"",
                    ));
                }
                if self.controller.kind == ControllerKind::ComputedTorque {
                    return Err(refuse(
                        "planner.chart",
                        "computed_torque's M2, C2 are written for the world chart",
                    ));
                }
                if self.controller.kind == ControllerKind::Regressor {
                    return Err(refuse(
                        "planner.chart",
                        "the regressor's Y is written for the world chart's M2, C2",
                    ));
                }
                AnyChart::Path(PathChart::new())
            }
        };
        Ok(ScenarioReference { reference, chart })
    }

    /// The planner.
    pub fn planner(&self) -> Result<AnyPlanner> {
        let w = |e| within("planner", e);
        Ok(match &self.planner {
            PlannerSpec::Riccati { q1, q2, r1, r2, .. } => AnyPlanner::Riccati(
                RiccatiPlanner::<3>::new(RiccatiWeights {
                    q2: q2_for(q2, 3, "the unicycle")?,
                    q1: *q1,
                    r1: *r1,
                    r2: *r2,
                })
                .map_err(w)?,
            ),
            PlannerSpec::Kanayama { kx, ky, ktheta, .. } => {
                AnyPlanner::Kanayama(KanayamaPlanner::new(*kx, *ky, *ktheta).map_err(w)?)
            }
        })
    }

    /// A key of `[controller]` that only another kind or switching uses is refused (it would
    /// change nothing, silently), unless it holds the default (scenario files written by
    /// earlier versions hold every key).
    fn unused_controller_keys(&self) -> Result<()> {
        let c = &self.controller;
        let unused = [
            (
                "ki",
                c.ki.is_some_and(|k| k != ControllerSpec::KI) && c.kind != ControllerKind::Integral,
                "kind = \"integral\"",
            ),
            (
                "model",
                c.model.is_some_and(|m| m != ModelChoice::default())
                    && c.kind != ControllerKind::ComputedTorque,
                "kind = \"computed_torque\"",
            ),
            (
                "boundary",
                c.boundary.is_some_and(|b| b != ControllerSpec::BOUNDARY)
                    && c.switching != SwitchingSpec::Boundary,
                "switching = \"boundary\"",
            ),
        ];
        if let Some((key, _, user)) = unused.into_iter().find(|(_, unused, _)| *unused) {
            return Err(Error::Invalid {
                field: format!("controller.{key}"),
                reason: format!("is set but only {user} uses it; remove it"),
            });
        }
        // `[controller.network]` is checked whichever kind runs (a typo there is an error
        // even while the network is unused)
        if self.is_car() {
            self.car_network().map(|_| ())
        } else {
            self.network().map(|_| ())
        }
    }

    /// The controller's gains.
    pub fn gains(&self) -> Result<NeuralGains> {
        let c = &self.controller;
        self.unused_controller_keys()?;
        let switching = match c.switching {
            SwitchingSpec::Sign => Switching::Sign,
            SwitchingSpec::Boundary => {
                let boundary = c.boundary.unwrap_or(ControllerSpec::BOUNDARY);
                crate::validate::positive("controller.boundary", boundary)?;
                Switching::boundary_layer(boundary).map_err(|e| within("controller", e))?
            }
        };
        let g = NeuralGains {
            k1: c.k1.per_channel(),
            k2: c.k2.per_channel(),
            gamma: c.gamma,
            leakage: c.leakage,
            switching,
        };
        g.validate().map_err(|e| within("controller", e))?;
        Ok(g)
    }

    /// The network of a neural controller.
    pub fn network(&self) -> Result<(RbfNetwork, NetworkInput)> {
        let n = &self.controller.network;
        let w = |e| within("controller.network", e);
        let map = InputMap::parse("input", &n.input).map_err(w)?;
        let input = NetworkInput::new(map, &n.signals, &n.scale, &n.offset)
            .map_err(|e| within("controller", e))?;
        Ok((self.rbf_network(input.dim())?, input))
    }

    /// `[controller.network]`'s layout for an input of `dim` signals.
    fn rbf_network(&self, dim: usize) -> Result<RbfNetwork> {
        let n = &self.controller.network;
        match n.layout {
            LayoutSpec::Diagonal => RbfNetwork::diagonal(dim, 2, &n.centers, n.width)
                .map_err(|e| within("controller.network", e)),
            LayoutSpec::Grid => {
                RbfNetwork::grid(dim, 2, n.grid_points, n.grid_min, n.grid_max, n.width)
                    .map_err(|e| within("controller", e))
            }
        }
    }

    /// The torque-level controller.
    pub fn controller(&self) -> Result<AnyController> {
        let (inertia, geometry, friction) = self.nominal_model()?;
        let gains = self.gains()?;
        Ok(match self.controller.kind {
            ControllerKind::Neural => {
                let (net, input) = self.network()?;
                AnyController::Neural(
                    NeuralAdaptiveController::new(geometry, gains, net, input)
                        .map_err(|e| within("controller", e))?,
                )
            }
            ControllerKind::Robust => AnyController::Robust(
                RobustNoNN::new(geometry, gains).map_err(|e| within("controller", e))?,
            ),
            ControllerKind::ComputedTorque => {
                let (inertia, friction) = match self.controller.model.unwrap_or_default() {
                    ModelChoice::Nominal => (inertia, friction),
                    ModelChoice::True => (
                        Inertia::new(self.robot.mass, self.robot.inertia)
                            .map_err(|e| within("robot", e))?,
                        self.robot.friction,
                    ),
                };
                AnyController::ComputedTorque(
                    ComputedTorque::new(geometry, inertia, friction, gains)
                        .map_err(|e| within("controller", e))?,
                )
            }
            ControllerKind::Regressor => AnyController::Regressor(
                RegressorAdaptive::new(
                    geometry,
                    gains,
                    [inertia.mass, inertia.inertia, friction[0], friction[1]],
                )
                .map_err(|e| within("controller", e))?,
            ),
            ControllerKind::Integral => AnyController::Integral(
                IntegralAction::new(
                    geometry,
                    gains,
                    self.controller.ki.unwrap_or(ControllerSpec::KI),
                )
                .map_err(|e| within("controller", e))?,
            ),
        })
    }

    /// The initial plant state.
    ///
    /// # Errors
    ///
    /// `initial.q` or `initial.v` not finite, or `initial.q` not of 3 entries.
    pub fn initial_state(&self) -> Result<PlantState> {
        let q: [f64; 3] = self.initial_q()?;
        crate::validate::all_finite("initial.v", &self.initial.v)?;
        Ok(PlantState::new(
            Vector3::from(q),
            Vector2::from(self.initial.v),
        ))
    }

    /// `initial.q` as the robot's configuration of `N` entries, finite.
    fn initial_q<const N: usize>(&self) -> Result<[f64; N]> {
        let q = &self.initial.q;
        let names = match self.robot.kind {
            RobotKind::Unicycle => "[x, y, theta] for the unicycle",
            RobotKind::Car => "[x, y, theta, phi] for the car",
        };
        let q: [f64; N] = q.as_slice().try_into().map_err(|_| Error::Invalid {
            field: "initial.q".into(),
            reason: format!("expected {N} values {names}, got {}", q.len()),
        })?;
        crate::validate::all_finite("initial.q", &q)?;
        Ok(q)
    }

    /// The integration method.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming `simulation.integrator`: an unknown name, or `rk45` with sgn
    /// switching (a torque that jumps inside every step defeats step control).
    pub fn method(&self) -> Result<Method> {
        let m = Method::parse("simulation.integrator", &self.simulation.integrator)?;
        if m == Method::Rk45
            && self.controller.switching == SwitchingSpec::Sign
            && self.simulation.mode == ModeSpec::Continuous
        {
            return Err(Error::Invalid {
                field: "simulation.integrator".into(),
                reason: "rk45 with controller.switching = \"sign\": sgn(u_e) jumps inside every \
                         step, so step control shrinks the step without end; use switching = \
                         \"boundary\" (a boundary layer), or a fixed-step integrator"
                    .into(),
            });
        }
        if m != Method::Rk45 {
            let default = Tolerance::default();
            for (field, value, d) in [
                ("simulation.rtol", self.simulation.rtol, default.rtol),
                ("simulation.atol", self.simulation.atol, default.atol),
            ] {
                // the default is accepted: files written by earlier versions hold every key
                if let Some(value) = value.filter(|v| *v != d) {
                    return Err(Error::Invalid {
                        field: field.into(),
                        reason: format!(
                            "{value:e} is set but only integrator = \"rk45\" uses it (this \
                             scenario's integrator is {:?}, a fixed step of simulation.dt); \
                             remove it or choose rk45",
                            self.simulation.integrator
                        ),
                    });
                }
            }
        }
        Ok(m)
    }

    /// The adaptive integrator's tolerances, `simulation.rtol` and `simulation.atol`.
    ///
    /// # Errors
    ///
    /// [`Error::NonPositive`] or [`Error::NonFinite`] naming them.
    pub fn tolerance(&self) -> Result<Tolerance> {
        let (s, default) = (&self.simulation, Tolerance::default());
        Ok(Tolerance {
            rtol: crate::validate::positive("simulation.rtol", s.rtol.unwrap_or(default.rtol))?,
            atol: crate::validate::positive("simulation.atol", s.atol.unwrap_or(default.atol))?,
        })
    }

    /// Check the `[simulation]` numbers.
    pub fn check_simulation(&self) -> Result<()> {
        let s = &self.simulation;
        crate::validate::positive("simulation.dt", s.dt)?;
        crate::validate::positive("simulation.t_end", s.t_end)?;
        crate::validate::positive("simulation.control_period", s.control_period)?;
        if s.dt > s.t_end {
            return Err(Error::Invalid {
                field: "simulation.dt".into(),
                reason: format!("{} is longer than t_end = {}", s.dt, s.t_end),
            });
        }
        if s.mode == ModeSpec::Sampled && s.control_period > s.t_end {
            return Err(Error::Invalid {
                field: "simulation.control_period".into(),
                reason: format!("{} is longer than t_end = {}", s.control_period, s.t_end),
            });
        }
        if s.log_every == 0 {
            return Err(Error::Invalid {
                field: "simulation.log_every".into(),
                reason: "must be >= 1, got 0".into(),
            });
        }
        self.method().map(|_| ())
    }

    /// Validate everything and build the sampled-data simulator: the controller
    /// ([`Scenario::build_controller`]) at `control_period`, torque held, the plant integrated
    /// with ceil(control_period / dt) substeps per tick.
    ///
    /// # Errors
    ///
    /// Any invalid key, named.
    pub fn build_sampled(&self) -> Result<SampledScenarioSimulator> {
        self.unicycle_only()?;
        self.check_simulation()?;
        self.sampled(
            self.plant()?,
            self.build_controller()?,
            self.initial_state()?,
        )
    }

    /// The sampled-data loop of `plant` and `controller` from `initial` at t = 0, as
    /// `[simulation]` says (control period, substeps, integrator and its tolerance): either
    /// robot's.
    pub(crate) fn sampled<P, R, K, C, const N: usize>(
        &self,
        plant: P,
        controller: SampledController<R, K, C, N>,
        initial: PlantState<N>,
    ) -> Result<SampledSimulator<P, R, K, C, N>>
    where
        P: crate::plant::Plant<N>,
        R: crate::reference::ChainedReference<N>,
        K: crate::planner::KinematicPlanner<N>,
        C: crate::control::AdaptiveController<N>,
    {
        let s = &self.simulation;
        let method = self.method()?;
        SampledSimulator::new(
            plant,
            controller,
            initial,
            0.0,
            method,
            s.control_period,
            self.substeps(),
        )
        .and_then(|mut sim| {
            sim.set_tolerance(self.tolerance()?)?;
            Ok(sim)
        })
        .map_err(|e| within("simulation", e))
    }

    /// The bytes the log of this scenario's run holds (its records times their width).
    ///
    /// # Errors
    ///
    /// Any invalid `simulation.*` or `controller.*` key, named.
    pub fn log_bytes(&self) -> Result<f64> {
        let s = &self.simulation;
        let step = match s.mode {
            ModeSpec::Continuous => s.dt,
            ModeSpec::Sampled => s.control_period,
        };
        let steps = crate::sim::continuous::steps_between(0.0, s.t_end, step)
            .map_err(|e| within("simulation", e))?;
        let records = crate::sim::continuous::records_for(steps, s.log_every)
            .map_err(|e| within("simulation", e))?;
        let weights = match self.controller.kind {
            ControllerKind::Neural if self.is_car() => self.car_network()?.0.weight_len(),
            ControllerKind::Neural => self.network()?.0.weight_len(),
            _ => 0,
        };
        Ok(Log::bytes_for(records, self.dim(), weights))
    }

    /// The robot's configuration size: 3 for the unicycle, 4 for the car.
    pub fn dim(&self) -> usize {
        match self.robot.kind {
            RobotKind::Unicycle => 3,
            RobotKind::Car => 4,
        }
    }

    /// Refuse a car scenario where only the unicycle's parts are built.
    fn unicycle_only(&self) -> Result<()> {
        if self.is_car() {
            return Err(Error::Invalid {
                field: "robot.kind".into(),
                reason: "\"car\": this builds the unicycle's parts; the car's are \
                         Scenario::build_car, build_car_sampled, build_car_controller, \
                         build_car_plant and car_reference (in Python every class takes \
                         either robot)"
                    .into(),
            });
        }
        Ok(())
    }

    /// Plant integration steps per control period in sampled mode: ceil(control_period / dt).
    pub fn substeps(&self) -> usize {
        let s = &self.simulation;
        (s.control_period / s.dt).ceil().max(1.0) as usize
    }

    /// The sampled-data controller of this scenario, as on a robot: reference, planner and
    /// law with their adaptive weights, commanding torques within `robot.torque_limit` when
    /// the robot has one. The same controller [`Scenario::build_sampled`] runs.
    ///
    /// # Errors
    ///
    /// Any invalid key, named.
    pub fn build_controller(&self) -> Result<ScenarioController> {
        self.unicycle_only()?;
        let tracker = Tracker::new(
            self.charted_reference()?,
            self.planner()?,
            self.controller()?,
        );
        let ctrl = SampledController::new(tracker).map_err(|e| within("controller", e))?;
        match self.robot.torque_limit {
            None => Ok(ctrl),
            Some(l) => ctrl.with_torque_limit(l).map_err(|e| within("robot", e)),
        }
    }

    /// The true robot of this scenario on its own (parameters, friction, disturbance, torque
    /// limit, sensor model) at its initial state at t = 0, stepped by `simulation.integrator`.
    ///
    /// # Errors
    ///
    /// Any invalid key, named.
    pub fn build_plant(&self) -> Result<PlantSimulator<UnicycleDynamics>> {
        self.unicycle_only()?;
        let mut p = PlantSimulator::new(self.plant()?, self.initial_state()?, 0.0, self.method()?)?;
        p.set_tolerance(self.tolerance()?)?;
        Ok(p)
    }

    /// Run the scenario as its `[simulation]` section says (either mode) and return the log.
    pub fn run(&self) -> Result<Log> {
        let (log, outcome) = self.run_recorded(u64::MAX, || false)?;
        outcome.map(|()| log)
    }

    /// As [`Scenario::run`], polling `interrupt` every `check_every` steps (ticks in sampled mode).
    /// A setup error is the outer error; the run's own outcome comes with its log, which keeps
    /// what was recorded (the records before a divergence, say).
    pub(crate) fn run_recorded(
        &self,
        check_every: u64,
        interrupt: impl FnMut() -> bool,
    ) -> Result<(Log, Result<()>)> {
        let s = &self.simulation;
        let mut sim = Built::of(self)?;
        let mut log = sim
            .new_log(s.t_end, s.dt, s.log_every)
            .map_err(|e| within("simulation", e))?;
        let outcome = sim.run_into(s.t_end, s.dt, s.log_every, &mut log, check_every, interrupt);
        Ok((log, outcome))
    }

    /// Run the scenario and return only its metrics, holding at most `chunk_steps` steps of
    /// log at a time (memory independent of the run's length): the run goes in pieces that
    /// end on its step grid, which give the records of one run bit for bit, and the metrics
    /// are those of [`Metrics::from_log`] with the traction set, computed as the records come
    /// ([`MetricsStream`]). For a run that diverges, the metrics of its finite part (its last
    /// third counted from the planned `t_end`) and the divergence.
    ///
    /// # Errors
    ///
    /// Setup errors as [`Scenario::run`]; the run's own outcome comes with the metrics.
    pub fn run_metrics(
        &self,
        thresholds: &[f64],
        chunk_steps: u64,
        check_every: u64,
        mut interrupt: impl FnMut() -> bool,
    ) -> Result<(Metrics, Result<()>)> {
        let s = &self.simulation;
        let step = match s.mode {
            ModeSpec::Continuous => s.dt,
            ModeSpec::Sampled => s.control_period,
        };
        let named = |e| within("simulation", e);
        let total = crate::sim::continuous::steps_between(0.0, s.t_end, step).map_err(named)?;
        let per = (chunk_steps / s.log_every)
            .max(1)
            .saturating_mul(s.log_every);
        let mut stream = if self.is_car() {
            MetricsStream::without_traction(thresholds, 0.0, s.t_end)
        } else {
            MetricsStream::new(
                thresholds,
                0.0,
                s.t_end,
                self.robot.mass,
                self.robot.wheel_radius,
            )
        };
        let mut sim = Built::of(self)?;
        let weights = sim.weight_len();
        let mut log = Log::for_run(
            crate::sim::continuous::records_for(per.min(total), s.log_every)?,
            self.dim(),
            weights,
        )
        .map_err(named)?;
        let mut done = 0u64;
        loop {
            let last = total - done <= per;
            let t_chunk = if last {
                s.t_end
            } else {
                crate::sim::continuous::grid_time(0.0, done + per, step)
            };
            let outcome = sim.run_into(
                t_chunk,
                step,
                s.log_every,
                &mut log,
                check_every,
                &mut interrupt,
            );
            match outcome {
                Ok(()) => {
                    // a piece's final record is the next piece's first (with the torque applied
                    // over the step that follows it), except at the end of the run
                    let keep = if last { log.len() } else { log.len() - 1 };
                    stream.feed(&log, 0..keep);
                    if last {
                        return Ok((stream.finish()?, Ok(())));
                    }
                    done += per;
                }
                Err(e) => {
                    stream.feed(&log, 0..log.len());
                    let metrics = if stream.is_empty() {
                        Metrics::unknown(thresholds)
                    } else {
                        stream.finish()?
                    };
                    return Ok((metrics, Err(e)));
                }
            }
        }
    }

    pub fn build(&self) -> Result<ScenarioSimulator> {
        self.unicycle_only()?;
        self.check_simulation()?;
        let plant = self.plant()?;
        let reference = self.charted_reference()?;
        let horizon = reference.horizon();
        if self.simulation.t_end > horizon {
            return Err(Error::Invalid {
                field: "simulation.t_end".into(),
                reason: format!(
                    "{:?} is beyond the reference's horizon t = {horizon:?} (where its samples \
                     end)",
                    self.simulation.t_end
                ),
            });
        }
        let tracker = Tracker::new(reference, self.planner()?, self.controller()?);
        let mut sim = Simulator::new(plant, tracker, self.initial_state()?, 0.0, self.method()?)?;
        sim.set_tolerance(self.tolerance()?)?;
        Ok(sim)
    }
}
