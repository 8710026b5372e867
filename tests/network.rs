//! The RBF network (9)-(10) and the control law (22)-(23) against direct restatements.

mod common;

use common::{max_abs_diff, Rng};
use nhtrack::control::rbf::PAPER_CENTERS;
use nhtrack::{AdaptiveController, PaperSimulator, RbfNetwork};

#[test]
fn activations_output_and_rate_match_the_formulas() {
    let mut rng = Rng::new(5);
    let (dim, nodes) = (4, 7);
    let centers: Vec<f64> = (0..dim * nodes).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let widths: Vec<f64> = (0..nodes).map(|_| rng.uniform(0.5, 2.0)).collect();
    let net = RbfNetwork::new(dim, 2, centers.clone(), &widths).unwrap();
    let x: Vec<f64> = (0..dim).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let mut psi = vec![0.0; nodes];
    let max = net.activations(&x, &mut psi).unwrap();
    let expect: Vec<f64> = (0..nodes)
        .map(|i| {
            let d2: f64 = (0..dim)
                .map(|j| (x[j] - centers[i * dim + j]).powi(2))
                .sum();
            (-d2 / widths[i].powi(2)).exp()
        })
        .collect();
    assert!(max_abs_diff(&psi, &expect) < 1e-13);
    assert!((max - expect.iter().cloned().fold(0.0, f64::max)).abs() < 1e-13);
    let w: Vec<f64> = (0..2 * nodes).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let mut y = [0.0; 2];
    net.output(&psi, &w, &mut y).unwrap();
    for j in 0..2 {
        let e: f64 = (0..nodes).map(|i| w[2 * i + j] * psi[i]).sum();
        assert!((y[j] - e).abs() < 1e-14);
    }
    let ue = [0.3, -0.7];
    let mut wd = vec![0.0; 2 * nodes];
    nhtrack::control::neural::weight_rate(&psi, &ue, 0.1, 0.0, &w, &mut wd).unwrap();
    for i in 0..nodes {
        for j in 0..2 {
            assert!((wd[2 * i + j] + 0.1 * psi[i] * ue[j]).abs() < 1e-15);
        }
    }
    assert!(net.activations(&x[..3], &mut psi).is_err());
    assert!(net.output(&psi, &w[..3], &mut y).is_err());
}

#[test]
fn paper_network_layout() {
    let net = RbfNetwork::paper(10).unwrap();
    assert_eq!((net.nodes(), net.dim(), net.outputs()), (9, 10, 2));
    for (i, c) in PAPER_CENTERS.iter().enumerate() {
        assert!(net.centers()[10 * i..10 * (i + 1)].iter().all(|x| x == c));
    }
    assert!(net.inv_width_sq().iter().all(|&s| s == 1.0));
}

/// (22) restated from the signals for the paper controller at the initial state.
#[test]
fn torque_restates_22() {
    let mut sim = PaperSimulator::paper().unwrap();
    for _ in 0..300 {
        sim.step(1e-3).unwrap();
    }
    let w = sim.weights().to_vec();
    let e = sim.evaluate().unwrap();
    let s = e.signals;
    let ctrl = &sim.system().tracker.controller;
    let psi = ctrl.last_activations();
    let nn: Vec<f64> = (0..2)
        .map(|j| (0..9).map(|i| w[2 * i + j] * psi[i]).sum())
        .collect();
    let ue = s.u - s.plan.u_star;
    let sgn = |x: f64| {
        if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        }
    };
    let f = [
        nn[0] - 10.0 * ue[0] - 10.0 * sgn(ue[0]) - 2.0 * s.plan.cross[0],
        nn[1] - 10.0 * ue[1] - 10.0 * sgn(ue[1]) - 2.0 * s.plan.cross[1],
    ];
    let (r, l, x2) = (0.1, 1.0, s.x[1]);
    let b2 = nalgebra::Matrix2::new(x2 + l, x2 - l, 1.0, 1.0) / r;
    let tau = b2.try_inverse().unwrap() * nalgebra::Vector2::new(f[0], f[1]);
    assert!(
        (tau - e.output.tau).amax() < 1e-10 * tau.amax(),
        "{tau} vs {}",
        e.output.tau
    );
    assert_eq!(ctrl.weight_len(), 18);
}

#[test]
fn tensor_grid_layout() {
    let net = RbfNetwork::grid(2, 2, 3, -1.0, 1.0, 0.5).unwrap();
    assert_eq!(net.nodes(), 9);
    let c = net.centers();
    let mut seen: Vec<(i32, i32)> = c
        .chunks(2)
        .map(|p| ((p[0] * 10.0) as i32, (p[1] * 10.0) as i32))
        .collect();
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), 9);
    assert!(c.iter().all(|&v| v == -1.0 || v == 0.0 || v == 1.0));
    assert!(RbfNetwork::grid(10, 2, 5, -1.0, 1.0, 1.0).is_err()); // 5^10 nodes
    assert!(RbfNetwork::grid(2, 2, 0, -1.0, 1.0, 1.0).is_err());
    // activations of a grid network equal the direct formula
    let x = [0.3, -0.4];
    let mut psi = vec![0.0; 9];
    net.activations(&x, &mut psi).unwrap();
    for (i, p) in psi.iter().enumerate() {
        let d2 = (x[0] - c[2 * i]).powi(2) + (x[1] - c[2 * i + 1]).powi(2);
        assert!((p - (-d2 / 0.25).exp()).abs() < 1e-14);
    }
}
