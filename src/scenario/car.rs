//! The car-like robot of a scenario (`[robot] kind = "car"`): its plant, references, planner,
//! controller and simulator from the same sections the unicycle reads. What only the unicycle
//! has is refused with its key: `robot.half_axle`, the sensor and noise models, Kanayama's
//! law, the world frame, the regressor and integral action. `planner.chart` is
//! the car's world chart (Murray and Sastry about the x axis) or its path chart (any road).
//! Computed torque believes `[nominal]` mass, inertia (yaw), friction, wheelbase and wheel
//! radius (`model = "nominal"`) with the robot's steering inertia, or the true car.

use nalgebra::{Vector2, Vector4};

use crate::chained::{Car, CarInertia, ChainedSystem};
use crate::control::computed_torque::SystemComputedTorque;
use crate::control::input_map::{InputMap, NetworkInput};
use crate::control::neural::NeuralAdaptiveController;
use crate::control::robust::RobustNoNN;
use crate::control::tracker::Tracker;
use crate::error::{Error, Result};
use crate::planner::{RiccatiPlanner, RiccatiWeights};
use crate::plant::{CarDynamics, PlantState, SinusoidalDisturbance};
use crate::reference::car::{CarChart, CarReference, LaneChange, SineRoad};
use crate::reference::{ChainedReference, Circle};
use crate::scenario::{
    within, ChartKind, ControllerKind, ModelChoice, PlannerSpec, ReferenceSpec, Robot, RobotKind,
    Scenario,
};
use crate::sim::continuous::Simulator;
use crate::sim::dispatch::car::{
    AnyCarController, AnyFlatOutput, CarSampledSimulator, CarScenarioController,
    CarScenarioSimulator,
};
use crate::sim::sampled::{PlantSimulator, SampledController};

fn refuse(field: &str, reason: impl Into<String>) -> Error {
    Error::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

impl Scenario {
    /// Whether the scenario drives the car (`robot.kind = "car"`).
    pub fn is_car(&self) -> bool {
        self.robot.kind == RobotKind::Car
    }

    /// The unicycle's keys a car scenario must leave at their defaults (they would change
    /// nothing, silently), and the unicycle's keys of a car scenario refused by the unicycle.
    pub(crate) fn check_robot_keys(&self) -> Result<()> {
        let r = &self.robot;
        match r.kind {
            RobotKind::Unicycle => {
                for (key, set) in [
                    ("robot.wheelbase", r.wheelbase.is_some()),
                    ("robot.steering_inertia", r.steering_inertia.is_some()),
                    ("nominal.wheelbase", self.nominal.wheelbase.is_some()),
                ] {
                    if set {
                        return Err(refuse(key, "is the car's; set robot.kind = \"car\""));
                    }
                }
            }
            RobotKind::Car => {
                let d = &r.disturbance;
                let s = &r.sensor;
                let unset = crate::scenario::SensorSpec::default();
                for (key, set) in [
                    ("robot.half_axle", r.half_axle != Robot::HALF_AXLE),
                    ("nominal.half_axle", self.nominal.half_axle.is_some()),
                    (
                        "robot.disturbance.noise_amplitude",
                        d.noise_amplitude != [0.0; 2],
                    ),
                    ("robot.sensor", s.q_std != [0.0; 3] || s.v_std != [0.0; 2]),
                    ("robot.sensor.rate", s.rate != unset.rate),
                ] {
                    if set {
                        return Err(refuse(
                            key,
                            "is the unicycle's (the car has no such model yet); remove it",
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The car's geometry and inertia as `[robot]` gives them.
    fn car_model(&self) -> Result<(Car, CarInertia)> {
        let r = &self.robot;
        let w = |e| within("robot", e);
        let car = Car::new(r.wheelbase.unwrap_or(Robot::WHEELBASE), r.wheel_radius).map_err(w)?;
        let inertia = CarInertia::new(
            r.mass,
            r.inertia,
            r.steering_inertia.unwrap_or(Robot::STEERING_INERTIA),
        )
        .map_err(w)?;
        Ok((car, inertia))
    }

    /// The true car: `[robot]` with `kind = "car"`.
    ///
    /// # Errors
    ///
    /// Any invalid `robot.*` key, named; a unicycle's key set.
    pub fn car_plant(&self) -> Result<CarDynamics> {
        self.check_robot_keys()?;
        let (car, inertia) = self.car_model()?;
        let r = &self.robot;
        let d = &r.disturbance;
        let w = |e| within("robot", e);
        let sine = SinusoidalDisturbance::new(d.amplitude, d.frequency, d.phase).map_err(w)?;
        let mut plant = CarDynamics::new(car, inertia, sine).with_friction(r.friction)?;
        if let Some(limit) = r.torque_limit {
            plant = plant.with_torque_limit(limit)?;
        }
        Ok(plant)
    }

    /// The car the controller believes in: `nominal.wheelbase` and `nominal.wheel_radius`,
    /// by default the robot's.
    fn nominal_car(&self) -> Result<Car> {
        let (r, n) = (&self.robot, &self.nominal);
        Car::new(
            n.wheelbase.or(r.wheelbase).unwrap_or(Robot::WHEELBASE),
            n.wheel_radius.unwrap_or(r.wheel_radius),
        )
        .map_err(|e| within("nominal", e))
    }

    /// The car's chart (`planner.chart`).
    fn car_chart(&self) -> Result<CarChart> {
        Ok(match self.planner.chart()?.0 {
            ChartKind::World => CarChart::World,
            ChartKind::Path => CarChart::Path,
        })
    }

    /// The car's reference (a flat output, `kind = "lane_change"`, `"sine_road"` or, in the path
    /// chart, `"circle"`), checked for u1d > 0 and the chart up to where it settles, so it
    /// runs for ever (a controller on a car, a run extended past `simulation.t_end`).
    ///
    /// # Errors
    ///
    /// Any invalid `reference.*` key, named; a reference of the unicycle.
    pub fn car_reference(&self) -> Result<CarReference<AnyFlatOutput>> {
        let output = match &self.reference {
            ReferenceSpec::LaneChange {
                speed,
                width,
                start,
                duration,
            } => AnyFlatOutput::LaneChange(LaneChange::new(*speed, *width, *start, *duration)?),
            ReferenceSpec::SineRoad {
                speed,
                amplitude,
                wavelength,
            } => AnyFlatOutput::SineRoad(SineRoad::new(*speed, *amplitude, *wavelength)?),
            ReferenceSpec::Circle { radius, rate } => AnyFlatOutput::Circle(
                Circle::new(*radius, *rate).map_err(|e| within("reference", e))?,
            ),
            other => {
                return Err(refuse(
                    "reference.kind",
                    format!(
                        "{:?} is a reference of the unicycle; the car follows lane_change, \
                         sine_road or circle",
                        other.kind()
                    ),
                ))
            }
        };
        // which keys make a reference that steers past the chart's edge
        let sharper = match output {
            AnyFlatOutput::LaneChange(_) => "lengthen reference.duration or narrow reference.width",
            AnyFlatOutput::SineRoad(_) => {
                "lengthen reference.wavelength or lower reference.amplitude"
            }
            _ => "widen reference.radius",
        };
        // the reference in chained form and the chart are the controller's: its wheelbase
        CarReference::with_chart(
            self.nominal_car()?,
            output,
            f64::INFINITY,
            self.car_chart()?,
        )
        .map_err(|e| match e {
            Error::Invalid { field, reason }
                if field == "reference" && reason.contains("phi_d") =>
            {
                Error::Invalid {
                    field,
                    reason: format!("{reason}: the car cannot steer that sharply; {sharper}"),
                }
            }
            other => other,
        })
    }

    /// The car's planner: (17)-(18) for n = 4 (`planner.q2` of 3 entries) in the car's world
    /// or path chart.
    ///
    /// # Errors
    ///
    /// Any invalid `planner.*` key, named; Kanayama's law or a frame.
    pub fn car_planner(&self) -> Result<RiccatiPlanner<4>> {
        let PlannerSpec::Riccati {
            q1,
            q2,
            r1,
            r2,
            chart,
            frame,
        } = &self.planner
        else {
            return Err(refuse(
                "planner.kind",
                "Kanayama's law is the unicycle's; the car takes kind = \"riccati\"",
            ));
        };
        ChartKind::parse("planner.chart", chart)?;
        if frame.is_some() {
            return Err(refuse(
                "planner.frame",
                "the car's chart is tied to the world's x axis; it takes no frame",
            ));
        }
        RiccatiPlanner::<4>::new(RiccatiWeights {
            q2: crate::scenario::q2_for(q2, 4, "the car")?,
            q1: *q1,
            r1: *r1,
            r2: *r2,
        })
        .map_err(|e| within("planner", e))
    }

    /// The car's controller: the neural law (22)-(23) with the network input (20) of the chain
    /// of length 4 (12 signals), or the robust law.
    ///
    /// # Errors
    ///
    /// Any invalid `controller.*` key, named; a kind the car does not have.
    pub fn car_controller(&self) -> Result<AnyCarController> {
        let gains = self.gains()?;
        let car = self.nominal_car()?;
        let w = |e| within("controller", e);
        Ok(match self.controller.kind {
            ControllerKind::Neural => {
                let (net, input) = self.car_network()?;
                AnyCarController::Neural(
                    NeuralAdaptiveController::<4, Car>::for_system(car, gains, net, input)
                        .map_err(w)?,
                )
            }
            ControllerKind::Robust => {
                AnyCarController::Robust(RobustNoNN::new(car, gains).map_err(w)?)
            }
            ControllerKind::ComputedTorque if self.car_chart()? == CarChart::Path => {
                return Err(refuse(
                    "controller.kind",
                    "computed_torque uses the car's world chart (its T2 and T2'); use \
                     planner.chart = \"world\"",
                ))
            }
            ControllerKind::ComputedTorque => {
                let (r, n) = (&self.robot, &self.nominal);
                let (system, inertia, friction) = match self.controller.model.unwrap_or_default() {
                    ModelChoice::True => {
                        let (car, inertia) = self.car_model()?;
                        (car, inertia, r.friction)
                    }
                    ModelChoice::Nominal => (
                        car,
                        CarInertia::new(
                            n.mass.unwrap_or(r.mass),
                            n.inertia.unwrap_or(r.inertia),
                            r.steering_inertia.unwrap_or(Robot::STEERING_INERTIA),
                        )
                        .map_err(|e| within("nominal", e))?,
                        n.friction.unwrap_or(r.friction),
                    ),
                };
                AnyCarController::ComputedTorque(
                    SystemComputedTorque::new(system, inertia, friction, gains).map_err(w)?,
                )
            }
            other => {
                return Err(refuse(
                    "controller.kind",
                    format!(
                        "{:?} is written for the unicycle's model; the car takes \"neural\", \
                         \"robust\" or \"computed_torque\"",
                        other.name()
                    ),
                ))
            }
        })
    }

    /// The car's network: `[controller.network]` over the 12 signals of the chain of length 4.
    pub(crate) fn car_network(&self) -> Result<(crate::control::rbf::RbfNetwork, NetworkInput)> {
        let n = &self.controller.network;
        let map = InputMap::parse("controller.network.input", &n.input)?;
        let input = NetworkInput::new_for(map, 4, &n.signals, &n.scale, &n.offset)
            .map_err(|e| within("controller", e))?;
        Ok((self.rbf_network(input.dim())?, input))
    }

    /// The initial state of the car: `initial.q` = [x, y, theta, phi], `initial.v` = [speed,
    /// steering rate].
    ///
    /// # Errors
    ///
    /// `initial.q` not of 4 entries, or not finite.
    pub fn car_initial_state(&self) -> Result<PlantState<4>> {
        let q: [f64; 4] = self.initial_q()?;
        crate::validate::all_finite("initial.v", &self.initial.v)?;
        let state = PlantState::new(Vector4::from(q), Vector2::from(self.initial.v));
        let in_initial_q = |e| match e {
            Error::Invalid { reason, .. } => refuse("initial.q", reason),
            other => other,
        };
        match self.car_chart()? {
            // inside the car's chart |theta|, |phi| < pi/2 (T1 says which coordinate is not)
            CarChart::World => {
                self.car_model()?.0.t1(&state.q).map_err(in_initial_q)?;
            }
            // inside the path chart about the reference at t = 0
            CarChart::Path => {
                let m = crate::plant::Measurement {
                    q: state.q,
                    v: state.v,
                };
                let trig = crate::chained::unicycle::HeadingTrig::of(q[2]);
                self.car_reference()?
                    .chart_point(0.0, &m, trig)
                    .map_err(in_initial_q)?;
            }
        }
        Ok(state)
    }

    /// The car's sampled-data controller, as on the car: reference, planner and law with their
    /// adaptive weights, commanding torques within `robot.torque_limit` when it is set.
    ///
    /// # Errors
    ///
    /// Any invalid key, named.
    pub fn build_car_controller(&self) -> Result<CarScenarioController> {
        self.check_robot_keys()?;
        let tracker = Tracker::new(
            self.car_reference()?,
            self.car_planner()?,
            self.car_controller()?,
        );
        let ctrl = SampledController::new(tracker).map_err(|e| within("controller", e))?;
        match self.robot.torque_limit {
            None => Ok(ctrl),
            Some(l) => ctrl.with_torque_limit(l).map_err(|e| within("robot", e)),
        }
    }

    /// The true car of this scenario on its own (parameters, friction, disturbance, torque
    /// limit) at its initial state at t = 0, stepped by `simulation.integrator`.
    ///
    /// # Errors
    ///
    /// Any invalid key, named.
    pub fn build_car_plant(&self) -> Result<PlantSimulator<CarDynamics, 4>> {
        let mut p = PlantSimulator::new(
            self.car_plant()?,
            self.car_initial_state()?,
            0.0,
            self.method()?,
        )?;
        p.set_tolerance(self.tolerance()?)?;
        Ok(p)
    }

    /// Validate everything and build the car's sampled-data simulator: the controller
    /// ([`Scenario::build_car_controller`]) at `control_period`, torque held, the car
    /// integrated with ceil(control_period / dt) substeps per tick.
    ///
    /// # Errors
    ///
    /// Any invalid key, named.
    pub fn build_car_sampled(&self) -> Result<CarSampledSimulator> {
        self.check_simulation()?;
        self.sampled(
            self.car_plant()?,
            self.build_car_controller()?,
            self.car_initial_state()?,
        )
    }

    /// Validate everything and build the car's continuous closed loop (whatever
    /// `simulation.mode` says: the sampled loop is [`Scenario::build_car_sampled`]).
    ///
    /// # Errors
    ///
    /// Any invalid key, named.
    pub fn build_car(&self) -> Result<CarScenarioSimulator> {
        self.check_simulation()?;
        let plant = self.car_plant()?;
        let tracker = Tracker::new(
            self.car_reference()?,
            self.car_planner()?,
            self.car_controller()?,
        );
        let mut sim = Simulator::new(
            plant,
            tracker,
            self.car_initial_state()?,
            0.0,
            self.method()?,
        )?;
        sim.set_tolerance(self.tolerance()?)?;
        Ok(sim)
    }
}
