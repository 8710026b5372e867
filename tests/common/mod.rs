//! Shared helpers for the integration tests.
#![allow(dead_code)]

/// A small deterministic generator (SplitMix64), so tests need no extra crates and are
/// reproducible.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// Largest absolute entry of a - b.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The car of the tests: wheelbase 0.5 m, wheel radius 0.1 m, mass 2 kg, yaw inertia 0.3 kg m^2,
/// steering inertia 0.02 kg m^2.
pub fn test_car() -> (nhtrack::chained::Car, nhtrack::chained::CarInertia) {
    use nhtrack::chained::{Car, CarInertia};
    (
        Car::new(0.5, 0.1).unwrap(),
        CarInertia::new(2.0, 0.3, 0.02).unwrap(),
    )
}

/// The gains of the car's tests: `k1`, `k2` per channel, a boundary layer of 0.05, `gamma`.
pub fn car_gains(k1: [f64; 2], k2: [f64; 2], gamma: f64) -> nhtrack::NeuralGains {
    car_gains_layer(k1, k2, gamma, 0.05)
}

/// As [`car_gains`] with a boundary layer of width `layer`.
pub fn car_gains_layer(k1: [f64; 2], k2: [f64; 2], gamma: f64, layer: f64) -> nhtrack::NeuralGains {
    nhtrack::NeuralGains {
        k1,
        k2,
        gamma,
        leakage: 0.0,
        switching: nhtrack::Switching::boundary_layer(layer).unwrap(),
    }
}

/// [`test_car`] following `output` (12 s horizon) with the Riccati planner (q1 = 1, Q2 = I,
/// r1 = r2 = 0.1) and the robust law ([`car_gains`]), from 0.2 m and 0.1 rad off the
/// reference's start, RK4.
pub fn car_simulator<F: nhtrack::reference::car::FlatOutput>(
    output: F,
    k1: [f64; 2],
    k2: [f64; 2],
) -> nhtrack::Simulator<
    nhtrack::plant::CarDynamics,
    nhtrack::reference::car::CarReference<F>,
    nhtrack::RiccatiPlanner<4>,
    nhtrack::RobustNoNN<nhtrack::chained::Car>,
    4,
> {
    let controller = nhtrack::RobustNoNN::new(test_car().0, car_gains(k1, k2, 1.0)).unwrap();
    car_simulator_with(output, controller)
}

/// As [`car_simulator`] with any controller.
pub fn car_simulator_with<F, C>(
    output: F,
    controller: C,
) -> nhtrack::Simulator<
    nhtrack::plant::CarDynamics,
    nhtrack::reference::car::CarReference<F>,
    nhtrack::RiccatiPlanner<4>,
    C,
    4,
>
where
    F: nhtrack::reference::car::FlatOutput,
    C: nhtrack::AdaptiveController<4>,
{
    use nalgebra::{Vector2, Vector4};
    use nhtrack::plant::{CarDynamics, PlantState, SinusoidalDisturbance};
    use nhtrack::reference::car::CarReference;
    use nhtrack::reference::ChainedReference;
    use nhtrack::{Method, RiccatiPlanner, RiccatiWeights};
    let (car, inertia) = test_car();
    let plant = CarDynamics::new(car, inertia, SinusoidalDisturbance::zero());
    let reference = CarReference::new(car, output, 12.0).unwrap();
    let planner = RiccatiPlanner::<4>::new(RiccatiWeights {
        q1: 1.0,
        r1: 0.1,
        q2: vec![1.0, 1.0, 1.0],
        r2: 0.1,
    })
    .unwrap();
    let start = ChainedReference::sample(&reference, 0.0);
    let q0 = start.q + Vector4::new(0.0, 0.2, 0.1, 0.0);
    let tracker = nhtrack::Tracker::new(reference, planner, controller);
    let initial = PlantState::new(q0, Vector2::new(start.v[0], 0.0));
    nhtrack::Simulator::new(plant, tracker, initial, 0.0, Method::Rk4).unwrap()
}
