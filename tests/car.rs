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
