//! The default scenario of each robot kind: what a scenario holds for every key it does not
//! set. The unicycle's is Section 4 of the paper ([`Scenario::paper`]); the car's
//! ([`Scenario::car`]) is `scenarios/car_lane_change.toml`, with gains tuned for RK4 at a fixed
//! step of 1 ms. A document or dict with `robot.kind = "car"` starts from the car's, and a
//! new `robot.kind` in [`Scenario::with_values`] starts from that robot's.

use super::{
    ChannelGain, ControllerSpec, Initial, NetworkSpec, PlannerSpec, ReferenceSpec, Robot,
    RobotKind, Scenario, Simulation, SwitchingSpec,
};
use crate::chained::{Car, CarInertia};
use crate::error::Result;
use crate::reference::car::LaneChange;

/// The car's gains per channel [drive, steering]: the steering channel is light in chained
/// form, so the paper's k1 = 10 there is too stiff for RK4 at 1 ms (measured: the steering
/// angle runs past pi/2 in the lane change), and 5 drives the controller with its torque
/// held over 1 ms out of the chart; 2 holds in both.
pub const CAR_K1: [f64; 2] = [5.0, 2.0];
/// The car's k2 per channel [drive, steering] (a switching gain as large as the drive
/// channel's makes the steering torque chatter).
pub const CAR_K2: [f64; 2] = [0.5, 0.2];

/// The car's boundary layer (both channels). Measured on the lane change and the circle: 0.05
/// tracks best in the continuous loop (3.7e-4 m, 1.6e-5 m over the last second) but makes the
/// steering torque held over 1 ms flip sign on every tick (total variation 1.9e3 and 3.4e4 N m
/// against 5 and 3 continuous); 0.2 tracks alike in both loops (6.7e-4 m, 5.5e-5 m) without
/// that chatter.
pub const CAR_BOUNDARY: f64 = 0.2;

impl Scenario {
    /// The car's default scenario: a 1 m lane change at 1 m/s from 0.2 m and 0.1 rad off, the
    /// planner's Q2 = I (3 entries) with q1 = 1 and r = 0.1, the neural law with gains
    /// per channel ([`CAR_K1`], [`CAR_K2`]), a boundary layer of 0.2 ([`CAR_BOUNDARY`]) and the network on the
    /// error map (the car's x1 = x grows with time), RK4 at 1 ms for 10 s, every 10th step
    /// logged. Equal to `scenarios/car_lane_change.toml` (tested).
    pub fn car() -> Self {
        let car = Car::DEFAULT;
        let inertia = CarInertia::DEFAULT;
        let lane = LaneChange::default();
        let paper = Scenario::paper();
        Self {
            robot: Robot {
                kind: RobotKind::Car,
                mass: inertia.mass,
                inertia: inertia.yaw_inertia,
                wheel_radius: car.wheel_radius,
                wheelbase: Some(car.wheelbase),
                steering_inertia: Some(inertia.steering_inertia),
                ..Robot::default()
            },
            reference: ReferenceSpec::LaneChange {
                speed: lane.speed,
                width: lane.width,
                start: lane.start,
                duration: lane.duration,
            },
            initial: Initial {
                q: vec![0.0, 0.2, 0.1, 0.0],
                v: [lane.speed, 0.0],
            },
            planner: PlannerSpec::Riccati {
                q1: 1.0,
                q2: vec![1.0; 3],
                r1: 0.1,
                r2: 0.1,
                chart: "world".into(),
                frame: None,
            },
            controller: ControllerSpec {
                k1: ChannelGain::PerChannel(CAR_K1),
                k2: ChannelGain::PerChannel(CAR_K2),
                switching: SwitchingSpec::Boundary,
                boundary: Some(CAR_BOUNDARY),
                network: NetworkSpec {
                    input: "error".into(),
                    ..NetworkSpec::default()
                },
                ..ControllerSpec::default()
            },
            simulation: Simulation {
                log_every: 10,
                ..Simulation::default()
            },
            ..paper
        }
    }

    /// The default scenario of a robot kind: [`Scenario::paper`] or [`Scenario::car`].
    pub fn default_for(kind: RobotKind) -> Self {
        match kind {
            RobotKind::Unicycle => Scenario::paper(),
            RobotKind::Car => Scenario::car(),
        }
    }
}

/// The robot kind a scenario document names (`robot.kind`), if it names a known one.
pub(crate) fn kind_of(document: &toml::Table) -> Option<RobotKind> {
    let kind = document.get("robot")?.get("kind")?.clone();
    RobotKind::deserialize_from(kind)
}

impl RobotKind {
    fn deserialize_from(value: toml::Value) -> Option<Self> {
        serde::Deserialize::deserialize(value).ok()
    }
}

/// Every leaf of a document as a dotted key and its value (arrays are leaves), in document
/// order.
pub(crate) fn leaves(document: toml::Table) -> Vec<(String, toml::Value)> {
    fn walk(prefix: &str, table: toml::Table, out: &mut Vec<(String, toml::Value)>) {
        for (key, value) in table {
            let dotted = if prefix.is_empty() {
                key
            } else {
                format!("{prefix}.{key}")
            };
            match value {
                // an empty table is a section given with no keys: nothing to set
                toml::Value::Table(t) => walk(&dotted, t, out),
                other => out.push((dotted, other)),
            }
        }
    }
    let mut out = Vec::new();
    walk("", document, &mut out);
    out
}

/// A document over the default scenario of the robot it names: its keys set on that
/// scenario one by one, as [`Scenario::with_values`] sets them (a section with a new kind
/// starts afresh, a new selector drops the keys only the old value used).
pub(crate) fn over_defaults(kind: RobotKind, document: toml::Table) -> Result<Scenario> {
    Scenario::default_for(kind).with_values(leaves(document))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_car_s_defaults_are_the_shipped_lane_change_and_fill_a_short_car_file() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/car_lane_change.toml");
        let shipped = Scenario::from_toml_file(&path).unwrap();
        assert_eq!(shipped, Scenario::car());
        Scenario::car().validate().unwrap();
        // a car file with one key: the car's reference, planner, gains and start
        let short = Scenario::from_toml_str("[robot]\nkind = \"car\"\nmass = 3.0\n").unwrap();
        assert_eq!(
            short,
            Scenario {
                robot: Robot {
                    mass: 3.0,
                    ..Scenario::car().robot
                },
                ..Scenario::car()
            }
        );
        // a section with a new kind starts afresh; a new switching drops the boundary layer
        let text = "[robot]\nkind = \"car\"\n[reference]\nkind = \"sine_road\"\namplitude = \
                    0.3\n[controller]\nswitching = \"sign\"\n";
        let s = Scenario::from_toml_str(text).unwrap();
        assert!(matches!(
            s.reference,
            ReferenceSpec::SineRoad { amplitude, speed, .. } if amplitude == 0.3 && speed == 1.0
        ));
        assert_eq!(
            (s.controller.switching, s.controller.boundary),
            (SwitchingSpec::Sign, None)
        );
        assert_eq!(s.controller.k1, ChannelGain::PerChannel(CAR_K1));
        // a bad key is named as in any file
        let e = Scenario::from_toml_str("[robot]\nkind = \"car\"\nmasss = 3.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("masss"), "{e}");
        let e = Scenario::from_toml_str("[robot]\nkind = \"car\"\n[reference]\nwidth = \"x\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("reference.width"), "{e}");
    }

    #[test]
    fn a_new_robot_kind_starts_from_that_robot_s_defaults() {
        let car = Scenario::paper()
            .with_values([("robot.kind".to_string(), toml::Value::String("car".into()))])
            .unwrap();
        assert_eq!(car, Scenario::car());
        let car = Scenario::paper()
            .with_values([
                ("robot.mass".to_string(), toml::Value::Float(3.0)),
                ("robot.kind".to_string(), toml::Value::String("car".into())),
            ])
            .unwrap();
        assert_eq!(car.robot.mass, 3.0);
        assert_eq!(car.planner, Scenario::car().planner);
        let back = car
            .with_values([(
                "robot.kind".to_string(),
                toml::Value::String("unicycle".into()),
            )])
            .unwrap();
        assert_eq!(back, Scenario::paper());
        // the same kind again keeps the scenario
        let same = car
            .with_values([("robot.kind".to_string(), toml::Value::String("car".into()))])
            .unwrap();
        assert_eq!(same, car);
    }
}
