//! Every constructor names the offending field.

use nhtrack::{
    Circle, Geometry, Inertia, NeuralGains, PaperSimulator, RbfNetwork, SimConfig,
    SinusoidalDisturbance, Switching,
};

fn message<T: std::fmt::Debug>(r: nhtrack::Result<T>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn physical_parameters() {
    assert!(message(Inertia::new(0.0, 1.0)).starts_with("mass must be > 0"));
    assert!(message(Inertia::new(1.0, -1.0)).starts_with("inertia must be > 0"));
    assert!(message(Inertia::new(f64::NAN, 1.0)).starts_with("mass must be finite"));
    assert!(message(Geometry::new(0.0, 1.0)).starts_with("wheel_radius"));
    assert!(message(Geometry::new(0.1, f64::INFINITY)).starts_with("half_axle must be finite"));
    assert!(message(Circle::new(-2.0, 1.0)).starts_with("radius"));
    assert!(message(Circle::new(2.0, 0.0)).contains("Assumption 3"));
    assert!(message(SinusoidalDisturbance::new(
        [1.0, -1.0],
        [1.0, 1.0],
        [0.0, 0.0]
    ))
    .starts_with("disturbance.amplitude[1]"));
}

#[test]
fn gains_and_network() {
    let mut g = NeuralGains::paper();
    g.k1 = [0.0, 10.0];
    assert!(message(g.validate()).starts_with("k1"));
    let mut g = NeuralGains::paper();
    g.k2 = [10.0, -1.0];
    assert!(message(g.validate()).starts_with("k2"));
    let mut g = NeuralGains::paper();
    g.gamma = f64::NAN;
    assert!(message(g.validate()).starts_with("gamma"));
    assert!(message(Switching::boundary_layer(0.0)).starts_with("boundary"));
    assert!(message(RbfNetwork::diagonal(10, 2, &[], 1.0)).starts_with("centers"));
    assert!(message(RbfNetwork::diagonal(10, 2, &[0.0], 0.0)).starts_with("width"));
    assert!(message(RbfNetwork::diagonal(10, 2, &[f64::NAN], 1.0)).starts_with("centers[0]"));
    assert!(message(RbfNetwork::new(3, 2, vec![0.0; 4], &[1.0])).starts_with("centers"));
}

#[test]
fn simulator_arguments() {
    let mut sim = PaperSimulator::paper().unwrap();
    assert!(message(sim.step(0.0)).starts_with("dt must be > 0"));
    assert!(message(sim.step(f64::NAN)).starts_with("dt must be finite"));
    let mut log = nhtrack::Log::default();
    assert!(message(sim.run_into(1.0, -1e-3, 1, &mut log)).starts_with("dt"));
    assert!(message(sim.run_into(-1.0, 1e-3, 1, &mut log)).starts_with("t_end"));
    assert!(message(sim.run_into(1.0, 1e-3, 0, &mut log)).starts_with("log_every"));
    assert!(
        message(sim.run_into(f64::INFINITY, 1e-3, 1, &mut log)).starts_with("t_end must be finite")
    );
    assert!(message(sim.set_divergence_bound(0.0)).starts_with("divergence_bound"));
    let mut cfg = SimConfig::paper();
    cfg.q0 = [0.0, f64::NAN, 0.0];
    assert!(message(cfg.build()).starts_with("q0[1]"));
    let mut cfg = SimConfig::paper();
    cfg.r2 = 0.0;
    assert!(message(cfg.build()).starts_with("r2"));
}

/// Inside `[reference]` (a section selected by `kind`) serde's messages have no path: a road's
/// segments are read one by one so the message names the one at fault.
#[cfg(feature = "scenario")]
#[test]
fn a_bad_road_segment_is_named_by_its_index() {
    let text = |segments: &str| format!("[reference]\nkind = \"road\"\nsegments = [{segments}]\n");
    for (segments, expected) in [
        (
            "{kind = \"line\", length = 2.0}, {kind = \"arc\", radius = 1.0}",
            "segments[1]: missing field `angle`",
        ),
        ("{kind = \"line\"}", "segments[0]: missing field `length`"),
        (
            "{kind = \"line\", length = 2.0}, {kind = \"line\", length = 1.0, radius = 3.0}",
            "segments[1]: unknown field `radius`",
        ),
    ] {
        let e = nhtrack::scenario::Scenario::from_toml_str(&text(segments))
            .unwrap_err()
            .to_string();
        assert!(e.contains(expected), "{e}");
    }
}
