//! The car-like robot (n = 4) in closed loop: the same planner (17)-(18) and robust law (22)
//! that drive the unicycle, through the generic simulator.

use nalgebra::{Vector2, Vector4};
use nhtrack::chained::{Car, CarInertia};
use nhtrack::plant::{CarDynamics, PlantState, SinusoidalDisturbance};
use nhtrack::reference::car::{CarReference, FlatOutput, LaneChange, SineRoad};
use nhtrack::reference::ChainedReference;
use nhtrack::{
    Method, NeuralGains, RiccatiPlanner, RiccatiWeights, RobustNoNN, Simulator, Switching, Tracker,
};

/// Position error |(x, y) - (x_d, y_d)| over the last second of a 10 s run from an offset, and
/// the largest |q - q_d| over that second.
fn track<F: FlatOutput + Clone>(output: F) -> (f64, f64) {
    let car = Car::new(0.5, 0.1).unwrap();
    let plant = CarDynamics::new(
        car,
        CarInertia::new(2.0, 0.3, 0.02).unwrap(),
        SinusoidalDisturbance::zero(),
    );
    let reference = CarReference::new(car, output, 12.0).unwrap();
    let weights = RiccatiWeights {
        q1: 1.0,
        r1: 0.1,
        q2: vec![1.0, 1.0, 1.0],
        r2: 0.1,
    };
    let planner = RiccatiPlanner::<4>::new(weights).unwrap();
    let gains = NeuralGains {
        k1: 5.0,
        k2: 0.5,
        gamma: 1.0,
        leakage: 0.0,
        switching: Switching::boundary_layer(0.05).unwrap(),
    };
    let controller = RobustNoNN::new(car, gains).unwrap();
    let start = ChainedReference::sample(&reference, 0.0);
    let q0 = start.q + Vector4::new(0.0, 0.2, 0.1, 0.0);
    let tracker = Tracker::new(reference, planner, controller);
    let initial = PlantState::new(q0, Vector2::new(start.v[0], 0.0));
    let mut sim = Simulator::new(plant, tracker, initial, 0.0, Method::Rk4).unwrap();
    let mut log = sim.new_log(10.0, 1e-3, 10).unwrap();
    sim.run_into(10.0, 1e-3, 10, &mut log).unwrap();
    let (mut position, mut worst) = (0.0f64, 0.0f64);
    for k in 0..log.len() {
        if log.t[k] < 9.0 {
            continue;
        }
        let (q, qd) = (&log.q[4 * k..4 * k + 4], &log.q_ref[4 * k..4 * k + 4]);
        position = position.max(((q[0] - qd[0]).powi(2) + (q[1] - qd[1]).powi(2)).sqrt());
        worst = worst.max((0..4).map(|j| (q[j] - qd[j]).abs()).fold(0.0, f64::max));
    }
    (position, worst)
}

/// Measured: lane change 7.2e-4 m, sine road 2.6e-3 m (robust law, k1 = 5, k2 = 0.5, a
/// boundary layer of 0.05, RK4 at 1 ms, from 0.2 m and 0.1 rad off).
#[test]
fn the_car_converges_on_a_lane_change_and_a_sinusoidal_road_from_an_offset() {
    for (name, (position, worst)) in [
        (
            "lane change",
            track(LaneChange::new(1.0, 1.0, 2.0, 4.0).unwrap()),
        ),
        ("sine road", track(SineRoad::new(1.0, 0.5, 8.0).unwrap())),
    ] {
        assert!(
            position < 5e-3,
            "{name}: position error {position:e} over the last second"
        );
        assert!(
            worst < 1e-2,
            "{name}: |q - q_d| {worst:e} over the last second"
        );
    }
}

#[test]
fn a_car_that_leaves_its_chart_is_a_divergence_with_the_coordinate_and_the_time() {
    // the paper's k1 = 10 on the light steering channel with RK4 at 1 ms: the steering angle
    // runs past pi/2 within the lane change
    let car = Car::new(0.5, 0.1).unwrap();
    let plant = CarDynamics::new(
        car,
        CarInertia::new(2.0, 0.3, 0.02).unwrap(),
        SinusoidalDisturbance::zero(),
    );
    let reference =
        CarReference::new(car, LaneChange::new(1.0, 1.0, 2.0, 4.0).unwrap(), 12.0).unwrap();
    let planner = RiccatiPlanner::<4>::new(RiccatiWeights {
        q1: 1.0,
        r1: 0.1,
        q2: vec![1.0, 1.0, 1.0],
        r2: 0.1,
    })
    .unwrap();
    let gains = NeuralGains {
        k1: 10.0,
        k2: 1.0,
        gamma: 1.0,
        leakage: 0.0,
        switching: Switching::boundary_layer(0.05).unwrap(),
    };
    let start = ChainedReference::sample(&reference, 0.0);
    let initial = PlantState::new(start.q + Vector4::new(0.0, 0.2, 0.1, 0.0), start.v);
    let tracker = Tracker::new(reference, planner, RobustNoNN::new(car, gains).unwrap());
    let mut sim = Simulator::new(plant, tracker, initial, 0.0, Method::Rk4).unwrap();
    let mut log = sim.new_log(10.0, 1e-3, 10).unwrap();
    match sim.run_into(10.0, 1e-3, 10, &mut log) {
        Err(nhtrack::Error::Divergence { t, reason, .. }) => {
            assert!(t > 0.5 && t < 10.0, "{t}");
            assert!(
                reason.contains("planner.chart") && reason.contains("robot.phi"),
                "{reason}"
            );
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
}
