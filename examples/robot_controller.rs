//! The controller alone, as it runs on a robot: a `SampledController` at 200 Hz, measurement in,
//! torque out, no simulator from the crate.
//!
//! The "robot" below is the user's own code: explicit Euler on the unicycle model (29) at
//! 5 kHz, with a mass and an inertia (m0 = 0.6 kg, I0 = 0.45 kg m^2) that differ from the
//! paper's nominal 0.5 and 0.5 (which the controller never reads anyway). Every 5 ms the robot
//! reports q and v, the controller returns wheel torques, and the robot holds them until the
//! next tick. Prints the tracking error ||q - q_d|| every second for 10 s.
//!
//! cargo run --release --example robot_controller

use nalgebra::{Vector2, Vector3};
use nhtrack::{
    Circle, Geometry, Measurement, NeuralAdaptiveController, Reference, RiccatiPlanner,
    SampledController, Tracker,
};

/// The user's robot: (29) with its true parameters, integrated by explicit Euler.
struct ToyRobot {
    q: Vector3<f64>,
    v: Vector2<f64>,
    mass: f64,
    inertia: f64,
    wheel_radius: f64,
    half_axle: f64,
}

impl ToyRobot {
    fn measure(&self) -> Measurement {
        Measurement {
            q: self.q,
            v: self.v,
        }
    }

    /// One explicit Euler step of (29) under wheel torques `tau`.
    fn step(&mut self, tau: &Vector2<f64>, dt: f64) {
        let (s, c) = self.q[2].sin_cos();
        let force = (tau[0] + tau[1]) / self.wheel_radius;
        let torque = self.half_axle * (tau[0] - tau[1]) / self.wheel_radius;
        let q_dot = Vector3::new(self.v[0] * c, self.v[0] * s, self.v[1]);
        let v_dot = Vector2::new(force / self.mass, torque / self.inertia);
        self.q += q_dot * dt;
        self.v += v_dot * dt;
    }
}

fn main() -> Result<(), nhtrack::Error> {
    let control_rate: f64 = 200.0; // Hz
    let robot_rate = 5000.0; // Hz, the robot's own physics
    let t_end = 10.0;

    // the controller knows the reference, its gains and the wheel geometry R, L; nothing else
    let geometry = Geometry::new(0.1, 1.0)?;
    let tracker = Tracker::new(
        Circle::paper(),
        RiccatiPlanner::<3>::paper()?,
        NeuralAdaptiveController::paper(geometry)?,
    );
    let mut controller = SampledController::new(tracker)?;

    let mut robot = ToyRobot {
        q: Vector3::new(3.0, 0.0, 0.5),
        v: Vector2::zeros(),
        mass: 0.6,
        inertia: 0.45,
        wheel_radius: 0.1,
        half_axle: 1.0,
    };
    let reference = Circle::paper(); // for printing the error only

    let ticks = (t_end * control_rate).round() as u64;
    let substeps = (robot_rate / control_rate).round() as u64;
    let dt = 1.0 / robot_rate;
    let error = |robot: &ToyRobot, t: f64| (robot.q - reference.sample(t).q).norm();

    println!(
        "SampledController at {control_rate} Hz; toy robot (m0 = {}, I0 = {}) by explicit Euler \
         at {robot_rate} Hz\n",
        robot.mass, robot.inertia
    );
    // tau at the tick, and its mean over the past second: with sgn as written the torque
    // chatters from tick to tick (discrete sliding mode) around a mean near zero
    println!(
        "{:>6}  {:>12}  {:>20}  {:>24}",
        "t [s]", "||q - q_d||", "tau(t) [N m]", "mean tau, last 1 s"
    );
    let mut max_tau = 0.0f64;
    let mut tau_sum = Vector2::zeros();
    for k in 0..ticks {
        let t = k as f64 / control_rate;
        // --- the robot's control loop body -------------------------------------------------
        let m = robot.measure();
        let tau = controller.update(t, &m)?.tau; // held until the next tick
                                                 // -------------------------------------------------------------------------------------
        if k % control_rate as u64 == 0 {
            let mean = tau_sum / control_rate;
            println!(
                "{t:>6.1}  {:>12.3e}  ({:>8.3}, {:>8.3})  ({:>10.3e}, {:>10.3e})",
                error(&robot, t),
                tau[0],
                tau[1],
                mean[0],
                mean[1]
            );
            tau_sum = Vector2::zeros();
        }
        tau_sum += tau;
        max_tau = max_tau.max(tau.abs().max());
        for _ in 0..substeps {
            robot.step(&tau, dt);
        }
    }
    let err = error(&robot, t_end);
    println!("{t_end:>6.1}  {err:>12.3e}");
    println!("\n||q - q_d|| at t = {t_end} s: {err:.3e}; max |tau| = {max_tau:.2} N m");
    let w_max = controller
        .weights()
        .iter()
        .fold(0.0f64, |m, w| m.max(w.abs()));
    println!("max |W| at the end: {w_max:.3e}");
    Ok(())
}
