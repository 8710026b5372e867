//! The car-like robot (n = 4) in closed loop: the same planner (17)-(18) and robust law (22)
//! that drive the unicycle, through the generic simulator.

mod common;

use common::car_simulator;
use nhtrack::reference::car::{FlatOutput, LaneChange, SineRoad};

/// Position error |(x, y) - (x_d, y_d)| over the last second of a 10 s run from an offset, and
/// the largest |q - q_d| over that second.
fn track<F: FlatOutput>(output: F, k1: [f64; 2], k2: [f64; 2]) -> (f64, f64) {
    let mut sim = car_simulator(output, k1, k2);
    let mut log = sim.new_log(10.0, 1e-3, 10).unwrap();
    sim.run_into(10.0, 1e-3, 10, &mut log).unwrap();
    assert_eq!(log.dim(), 4);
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

/// Measured: lane change 7.2e-4 m, sine road 2.6e-3 m (robust law, k1 = 5, k2 = 0.5 on both
/// channels, a boundary layer of 0.05, RK4 at 1 ms, from 0.2 m and 0.1 rad off).
#[test]
fn the_car_converges_on_a_lane_change_and_a_sinusoidal_road_from_an_offset() {
    let (k1, k2) = ([5.0; 2], [0.5; 2]);
    for (name, (position, worst)) in [
        (
            "lane change",
            track(LaneChange::new(1.0, 1.0, 2.0, 4.0).unwrap(), k1, k2),
        ),
        (
            "sine road",
            track(SineRoad::new(1.0, 0.5, 8.0).unwrap(), k1, k2),
        ),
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

/// The paper's k1 = 10 on the light steering channel with RK4 at 1 ms: the steering angle runs
/// past pi/2 within the lane change, a divergence that names the coordinate; the same k1 on the
/// drive channel only, with a softer steering channel, tracks.
#[test]
fn a_car_that_leaves_its_chart_is_a_divergence_and_per_channel_gains_fix_it() {
    let mut sim = car_simulator(
        LaneChange::new(1.0, 1.0, 2.0, 4.0).unwrap(),
        [10.0; 2],
        [1.0; 2],
    );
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
    let (position, _) = track(
        LaneChange::new(1.0, 1.0, 2.0, 4.0).unwrap(),
        [10.0, 3.0],
        [1.0, 0.3],
    );
    assert!(position < 5e-3, "per channel: {position:e}");
}

/// The paper's law (22)-(23) on the car: the network input (20) of the chain of length 4
/// (12 signals), the paper's 9-node diagonal network; with the disturbance off and the robust
/// gains low, it converges on both references like the robust law, and its weights move
/// (W' = -Gamma^-1 psi u_e is not zero along the run). Measured: 7.2e-4 m and 2.7e-3 m over
/// the last second, largest |W| 3.0e-4 and 2.9e-3 (without a disturbance the network has
/// little to learn: the robust law alone gives the same errors).
#[test]
fn the_neural_law_drives_the_car_with_a_network_of_twelve_inputs() {
    use common::{car_gains, test_car};
    use nhtrack::{InputMap, NetworkInput, NeuralAdaptiveController, RbfNetwork};
    let neural = || {
        let input = NetworkInput::full_for(InputMap::Error, 4);
        assert_eq!(input.dim(), 12);
        NeuralAdaptiveController::<4, _>::for_system(
            test_car().0,
            car_gains([5.0; 2], [0.5; 2], 10.0),
            RbfNetwork::paper(12).unwrap(),
            input,
        )
        .unwrap()
    };
    for (name, position) in [
        (
            "lane change",
            track_with(LaneChange::new(1.0, 1.0, 2.0, 4.0).unwrap(), neural()),
        ),
        (
            "sine road",
            track_with(SineRoad::new(1.0, 0.5, 8.0).unwrap(), neural()),
        ),
    ] {
        assert!(position.0 < 5e-3, "{name}: {:e}", position.0);
        assert!(position.1 > 0.0, "{name}: the weights never moved");
    }
    // an input for the unicycle's chain is refused, naming it
    let err = NeuralAdaptiveController::<4, _>::for_system(
        test_car().0,
        car_gains([5.0; 2], [0.5; 2], 10.0),
        RbfNetwork::paper(10).unwrap(),
        InputMap::Error,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("network.input") && err.contains("length 3"),
        "{err}"
    );
}

/// Largest position error over the last second of a car's log.
#[cfg(feature = "scenario")]
fn last_second(log: &nhtrack::Log) -> f64 {
    let t_end = log.t[log.len() - 1];
    (0..log.len())
        .filter(|&k| log.t[k] >= t_end - 1.0)
        .map(|k| (log.q[4 * k] - log.q_ref[4 * k]).hypot(log.q[4 * k + 1] - log.q_ref[4 * k + 1]))
        .fold(0.0, f64::max)
}

/// Position error over the last second and the largest |W| at the end, for any controller.
fn track_with<F: FlatOutput, C: nhtrack::AdaptiveController<4>>(output: F, c: C) -> (f64, f64) {
    let mut sim = common::car_simulator_with(output, c);
    let mut log = sim.new_log(10.0, 1e-3, 10).unwrap();
    sim.run_into(10.0, 1e-3, 10, &mut log).unwrap();
    let mut position = 0.0f64;
    for k in 0..log.len() {
        if log.t[k] >= 9.0 {
            let (q, qd) = (&log.q[4 * k..4 * k + 4], &log.q_ref[4 * k..4 * k + 4]);
            position = position.max(((q[0] - qd[0]).powi(2) + (q[1] - qd[1]).powi(2)).sqrt());
        }
    }
    let w = sim.weights().iter().fold(0.0f64, |m, x| m.max(x.abs()));
    (position, w)
}

/// The shipped scenario `car_lane_change.toml` is the hand-built simulator of these tests with
/// the neural law, bit for bit, and converges; its streamed metrics are those of its log.
#[test]
#[cfg(feature = "scenario")]
fn the_car_scenario_is_the_generic_simulator_bit_for_bit() {
    use common::{car_gains_layer, test_car};
    use nhtrack::metrics::Metrics;
    use nhtrack::scenario::Scenario;
    use nhtrack::{InputMap, NetworkInput, NeuralAdaptiveController, RbfNetwork};
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/car_lane_change.toml");
    let scenario = Scenario::from_toml_file(&path).unwrap();
    assert!(scenario.is_car());
    let log = scenario.run().unwrap();
    assert_eq!(log.dim(), 4);
    let neural = NeuralAdaptiveController::<4, _>::for_system(
        test_car().0,
        car_gains_layer([5.0, 2.0], [0.5, 0.2], 10.0, 0.2),
        RbfNetwork::paper(12).unwrap(),
        NetworkInput::full_for(InputMap::Error, 4),
    )
    .unwrap();
    let mut sim = common::car_simulator_with(LaneChange::new(1.0, 1.0, 2.0, 4.0).unwrap(), neural);
    let mut by_hand = sim.new_log(10.0, 1e-3, 10).unwrap();
    sim.run_into(10.0, 1e-3, 10, &mut by_hand).unwrap();
    assert_eq!(log.len(), by_hand.len());
    for (name, (a, b)) in nhtrack::Log::COLUMN_NAMES
        .iter()
        .zip(log.columns().into_iter().zip(by_hand.columns()))
    {
        assert!(
            a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
            "column {name} differs"
        );
    }
    let whole = Metrics::from_log(&log, &[0.05]).unwrap();
    eprintln!(
        "tail max {:e} last-second {:e}",
        whole.tail.max,
        last_second(&log)
    );
    assert!(whole.tail.max < 5e-3, "{:e}", whole.tail.max);
    let (streamed, outcome) = scenario.run_metrics(&[0.05], 1000, 1000, || false).unwrap();
    outcome.unwrap();
    assert!(
        streamed.traction.is_none(),
        "the car's wheels have no traction model"
    );
    assert_eq!(streamed.tail.max.to_bits(), whole.tail.max.to_bits());
    assert!(
        (streamed.position.iae - whole.position.iae).abs() < 1e-12 * whole.position.iae.max(1.0)
    );
}

/// What only the unicycle has is refused for the car with its key, and the car's keys for the
/// unicycle.
#[test]
#[cfg(feature = "scenario")]
fn a_car_scenario_refuses_what_only_the_unicycle_has() {
    use nhtrack::scenario::Scenario;
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/car_lane_change.toml");
    let car = std::fs::read_to_string(path).unwrap();
    let edit = |from: &str, to: &str| {
        assert!(car.contains(from), "{from}");
        Scenario::from_toml_str(&car.replacen(from, to, 1))
            .unwrap_err()
            .to_string()
    };
    for (from, to, field) in [
        ("kind = \"lane_change\"\nspeed = 1.0\nwidth = 1.0\nstart = 2.0\nduration = 4.0", "kind = \"arc\"", "reference.kind"),
        (
            "kind = \"riccati\"\nq1 = 1.0\nq2 = [1.0, 1.0, 1.0]       # n - 1 = 3 entries for the car\nr1 = 0.1\nr2 = 0.1",
            "kind = \"kanayama\"",
            "planner.kind",
        ),
        ("q2 = [1.0, 1.0, 1.0]", "q2 = [1.0, 1.0]", "planner.q2"),
        ("kind = \"neural\"", "kind = \"regressor\"", "controller.kind"),
        ("[initial]", "[robot.sensor]\nrate = 500.0\n[initial]", "robot.sensor.rate"),
        ("wheelbase = 0.5 ", "half_axle = 0.3\nwheelbase = 0.5 ", "robot.half_axle"),
        ("q = [0.0, 0.2, 0.1, 0.0]", "q = [0.0, 0.2, 0.1]", "initial.q"),
        ("[initial]", "[robot.sensor]\nq_std = [0.01, 0.0, 0.0]\n[initial]", "robot.sensor"),
        ("kind = \"riccati\"", "kind = \"riccati\"\nchart = \"paths\"", "planner.chart"),
        ("kind = \"riccati\"", "kind = \"riccati\"\nframe = [0.0, 0.0, 0.0]", "planner.frame"),
    ] {
        let e = edit(from, to);
        assert!(e.starts_with(field), "{field}: {e}");
    }
    let unicycle = |text: &str| Scenario::from_toml_str(text).unwrap_err().to_string();
    let e = unicycle("[robot]\nwheelbase = 0.5\n");
    assert!(
        e.starts_with("robot.wheelbase") && e.contains("kind = \"car\""),
        "{e}"
    );
    let e = unicycle("[reference]\nkind = \"lane_change\"\n");
    assert!(e.starts_with("reference.kind") && e.contains("car"), "{e}");
    // the unicycle's builders refuse a car scenario, naming robot.kind
    let s = Scenario::from_toml_str(&car).unwrap();
    let e = s.build().unwrap_err().to_string();
    assert!(e.starts_with("robot.kind"), "{e}");
}

/// Computed torque with the car's true model (M2, C2, B2 from its Lagrangian) cancels the
/// dynamics: on the shipped lane change it tracks at least as well as the neural law with the
/// same gains; believing half the mass and inertia (`model = "nominal"`) it does worse.
/// Measured (largest position error over the last third, boundary layer 0.2): 1.46e-3 m, wrong
/// model 2.41e-3 m, neural 3.35e-3 m.
#[test]
#[cfg(feature = "scenario")]
fn computed_torque_drives_the_car_with_its_model() {
    use nhtrack::metrics::Metrics;
    use nhtrack::scenario::Scenario;
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/car_lane_change.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let tail = |text: &str| {
        let s = Scenario::from_toml_str(text).unwrap();
        Metrics::from_log(&s.run().unwrap(), &[]).unwrap().tail.max
    };
    let neural = tail(&text);
    let model = |m: &str| {
        text.replacen(
            "kind = \"neural\"",
            &format!("kind = \"computed_torque\"\nmodel = \"{m}\""),
            1,
        )
    };
    let exact = tail(&model("true"));
    let wrong = tail(&format!(
        "{}\n[nominal]\nmass = 1.0\ninertia = 0.15\n",
        model("nominal")
    ));
    eprintln!("computed torque {exact:e}, neural {neural:e}, wrong model {wrong:e}");
    assert!(exact <= neural, "{exact:e} vs {neural:e}");
    assert!(wrong > exact, "{wrong:e} vs {exact:e}");
}

/// The car's controller as it runs on a robot: `SampledController<_, _, _, 4>` at 1 kHz around
/// the car's plant (RK4 with the torque held, as a robot's actuators hold it). Its first update
/// is the continuous loop's evaluation bit for bit, and it tracks the lane change as the
/// continuous loop does (measured: 3.54e-4 m against 3.55e-4 m over the last second). The
/// steering channel needs the softer k1 = 2 here: with 5, which the continuous loop tracks
/// with, the held torque drives the steering angle out of the chart at t = 3.7 s.
#[test]
fn the_sampled_controller_drives_the_car() {
    use nalgebra::{Vector2, Vector4};
    use nhtrack::chained::unicycle::HeadingTrig;
    use nhtrack::plant::{CarDynamics, Measurement, PlantState, SinusoidalDisturbance};
    use nhtrack::reference::car::CarReference;
    use nhtrack::reference::ChainedReference;
    use nhtrack::{Plant, SampledController};
    const K1: [f64; 2] = [5.0, 2.0];
    const K2: [f64; 2] = [0.5, 0.2];
    let output = LaneChange::new(1.0, 1.0, 2.0, 4.0).unwrap();
    let mut continuous = car_simulator(output, K1, K2);
    let tracker = continuous.system().tracker.clone();
    let mut controller = SampledController::new(tracker).unwrap();
    let start = continuous.state();
    let first = controller
        .update(
            0.0,
            &Measurement {
                q: start.q,
                v: start.v,
            },
        )
        .unwrap();
    let e = continuous.evaluate().unwrap();
    assert_eq!(first.tau, e.output.tau);
    // the robot: the car's plant, the torque held over each 1 ms period
    let (car, inertia) = common::test_car();
    let plant = CarDynamics::new(car, inertia, SinusoidalDisturbance::zero());
    let rate = |t: f64, x: &PlantState<4>, tau: &Vector2<f64>| {
        let mut dx = PlantState::new(Vector4::zeros(), Vector2::zeros());
        plant.derivative(t, x, HeadingTrig::of(x.q[2]), tau, &mut dx);
        dx
    };
    // x + h k as a state
    let ax = |x: &PlantState<4>, h: f64, k: &PlantState<4>| {
        PlantState::new(x.q + k.q * h, x.v + k.v * h)
    };
    let (h, mut x) = (1e-3, start);
    controller.reset();
    let reference = CarReference::new(car, output, 12.0).unwrap();
    let mut worst = 0.0f64;
    for k in 0..10_000 {
        let t = k as f64 * h;
        let tau = controller
            .update(t, &Measurement { q: x.q, v: x.v })
            .unwrap()
            .tau;
        let k1 = rate(t, &x, &tau);
        let k2 = rate(t + h / 2.0, &ax(&x, h / 2.0, &k1), &tau);
        let k3 = rate(t + h / 2.0, &ax(&x, h / 2.0, &k2), &tau);
        let k4 = rate(t + h, &ax(&x, h, &k3), &tau);
        x = PlantState::new(
            x.q + (k1.q + k2.q * 2.0 + k3.q * 2.0 + k4.q) * (h / 6.0),
            x.v + (k1.v + k2.v * 2.0 + k3.v * 2.0 + k4.v) * (h / 6.0),
        );
        let qd = ChainedReference::sample(&reference, t + h).q;
        if t + h >= 9.0 {
            worst = worst.max((x.q[0] - qd[0]).hypot(x.q[1] - qd[1]));
        }
    }
    let (continuous_error, _) = track(output, K1, K2);
    assert!(worst < 5e-3, "sampled: {worst:e}");
    assert!(
        (worst - continuous_error).abs() < 0.1 * continuous_error,
        "sampled {worst:e}, continuous {continuous_error:e}"
    );
}

/// A lane change or sine road settles (straight after the manoeuvre, periodic), so its reference
/// runs for ever; a manoeuvre shorter than the check grid's step is still checked (its window on
/// a finer grid), so a step in 1 ns is refused, not slipped between two grid points.
#[test]
fn settled_references_run_for_ever_and_short_manoeuvres_are_checked() {
    use nhtrack::reference::car::CarReference;
    use nhtrack::reference::ChainedReference;
    let (car, _) = common::test_car();
    let lane = CarReference::new(
        car,
        LaneChange::new(1.0, 1.0, 2.0, 4.0).unwrap(),
        f64::INFINITY,
    )
    .unwrap();
    assert_eq!(ChainedReference::horizon(&lane), f64::INFINITY);
    let far = ChainedReference::sample(&lane, 1e4);
    assert!(
        (far.q[1] - 1.0).abs() < 1e-12 && far.q[2] == 0.0,
        "{:?}",
        far.q
    );
    let road = CarReference::new(car, SineRoad::new(1.0, 0.5, 8.0).unwrap(), f64::INFINITY);
    assert!(road.is_ok());
    for duration in [1e-9, 1e-4, 5e-4] {
        let e = CarReference::new(
            car,
            LaneChange::new(1.0, 1.0, 2.0, duration).unwrap(),
            f64::INFINITY,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("reference") && (e.contains("theta_d") || e.contains("phi_d")),
            "{duration}: {e}"
        );
    }
}

/// The car's path chart: a circle (which turns past 90 degrees, so the world chart refuses it,
/// pointing at the path chart) is tracked from an offset, with the heading growing past pi;
/// the lane change tracks in either chart; computed torque is refused in the path chart.
/// Measured (largest position error over the last second): circle 5.5e-5 m (20 s), lane change
/// 4.3e-4 m in the path chart and 6.7e-4 m in the world chart (10 s).
#[test]
#[cfg(feature = "scenario")]
fn the_car_follows_a_circle_in_its_path_chart() {
    use nhtrack::scenario::Scenario;
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/car_lane_change.toml");
    let car = std::fs::read_to_string(path).unwrap();
    let lane = "kind = \"lane_change\"\nspeed = 1.0\nwidth = 1.0\nstart = 2.0\nduration = 4.0";
    let circle = car
        .replacen(lane, "kind = \"circle\"\nradius = 3.0\nrate = 0.4", 1)
        .replacen("q = [0.0, 0.2, 0.1, 0.0]", "q = [0.0, -2.8, 0.1, 0.0]", 1);
    let e = Scenario::from_toml_str(&circle).unwrap_err().to_string();
    assert!(
        e.starts_with("reference") && e.contains("theta_d") && e.contains("chart = \"path\""),
        "{e}"
    );
    let in_path = |text: &str| {
        text.replacen(
            "kind = \"riccati\"",
            "kind = \"riccati\"\nchart = \"path\"",
            1,
        )
    };
    let once_round = in_path(&circle).replacen("t_end = 10.0", "t_end = 20.0", 1);
    let scenario = Scenario::from_toml_str(&once_round).unwrap();
    let log = scenario.run().unwrap();
    let end = log.len() - 1;
    assert!(
        log.q[4 * end + 2] > 2.0 * std::f64::consts::PI,
        "the heading went round: {}",
        log.q[4 * end + 2]
    );
    let error = last_second(&log);
    eprintln!("circle in the path chart: {error:e} m over the last second");
    assert!(error < 1e-4, "{error:e}");
    // the reference's heading winds with the circle, as the robot's does: no 2 pi between them
    assert!((log.q[4 * end + 2] - log.q_ref[4 * end + 2]).abs() < 1e-3);
    let m = nhtrack::metrics::Metrics::from_log(&log, &[0.05]).unwrap();
    assert!(m.tail.max < 1e-2, "{:e}", m.tail.max);
    let lane_path = Scenario::from_toml_str(&in_path(&car))
        .unwrap()
        .run()
        .unwrap();
    let error = last_second(&lane_path);
    let world = last_second(&Scenario::from_toml_str(&car).unwrap().run().unwrap());
    eprintln!("lane change: {error:e} m in the path chart, {world:e} m in the world chart");
    // the same tracking in either chart (the planner's error dominates both)
    assert!(
        error < 2.0 * world && world < 2.0 * error,
        "path {error:e}, world {world:e}"
    );
    let e = Scenario::from_toml_str(&in_path(&car).replacen(
        "kind = \"neural\"",
        "kind = \"computed_torque\"",
        1,
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("controller.kind") && e.contains("world"),
        "{e}"
    );
    // a start outside the path chart (turned back on the circle) names initial.q
    let e = Scenario::from_toml_str(&in_path(&circle).replacen(
        "-2.8, 0.1, 0.0]",
        "-2.8, 3.0, 0.0]",
        1,
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("initial.q") && e.contains("heading error"),
        "{e}"
    );
}

/// A reference the car cannot steer names the keys that would soften it, and a grid network
/// over the car's twelve inputs (531441 nodes) is refused before it is built; the network's
/// keys are checked for a controller that does not use them.
#[test]
#[cfg(feature = "scenario")]
fn what_cannot_run_says_which_keys_to_change() {
    use nhtrack::scenario::Scenario;
    let e = Scenario::from_toml_str(
        "[robot]\nkind = \"car\"\n[reference]\nwidth = 3.0\nduration = 0.5\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("reference") && e.contains("phi_d") && e.contains("reference.duration"),
        "{e}"
    );
    let e = Scenario::from_toml_str(
        "[robot]\nkind = \"car\"\n[controller.network]\ninput = \"error\"\nlayout = \"grid\"\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("controller.network.grid_points") && e.contains("531441"),
        "{e}"
    );
    let e = Scenario::from_toml_str(
        "[robot]\nkind = \"car\"\n[controller]\nkind = \"robust\"\n[controller.network]\ninput = \"bogus\"\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("controller.network.input"), "{e}");
}
