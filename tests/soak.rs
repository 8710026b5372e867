//! Soak: the paper preset over many steps stays finite and bounded. CI runs 1e5 steps
//! (100 s); `NHTRACK_SOAK_STEPS=1000000 cargo test --release --test soak` runs the full 1e6.

use nhtrack::PaperSimulator;

#[test]
fn paper_preset_stays_finite_and_bounded() {
    let steps: u64 = std::env::var("NHTRACK_SOAK_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let mut sim = PaperSimulator::paper().unwrap();
    let mut worst_err = 0.0f64;
    let mut worst_tau = 0.0f64;
    for k in 0..steps {
        let e = sim.step(1e-3).unwrap();
        worst_tau = worst_tau.max(e.output.tau.amax());
        if k > 10_000 {
            let q = sim.state().q;
            let t = sim.time();
            let err = ((q[0] - 2.0 * t.sin()).powi(2) + (q[1] + 2.0 * t.cos()).powi(2)).sqrt();
            worst_err = worst_err.max(err);
        }
    }
    assert!(sim.joint_state().iter().all(|v| v.is_finite()));
    assert!(
        worst_err < 1e-3,
        "position error after t = 10 s reached {worst_err:e}"
    );
    assert!(worst_tau < 100.0, "max |tau| = {worst_tau}");
    assert!(sim.weights().iter().all(|w| w.abs() < 1e-3));
}
