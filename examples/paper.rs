//! The paper's simulation (Section 4): prints |q - q_d| per coordinate at t = 0, 1, 2, 5, 10 s,
//! the times after which ||q - q_d|| stays below 0.1 and 0.01, and max |tau|.
//!
//! cargo run --release --example paper

use nhtrack::PaperSimulator;

fn main() -> Result<(), nhtrack::Error> {
    let (t_end, dt, log_every) = (10.0, 1e-3, 1);
    let mut sim = PaperSimulator::paper()?;
    let mut log = sim.new_log(t_end, dt, log_every)?;
    sim.run_into(t_end, dt, log_every, &mut log)?;

    let n = log.len();
    let err = |k: usize| -> [f64; 3] {
        let mut e = [0.0; 3];
        for (j, ej) in e.iter_mut().enumerate() {
            *ej = log.q[3 * k + j] - log.q_ref[3 * k + j];
        }
        e
    };
    let norm = |e: [f64; 3]| e.iter().map(|x| x * x).sum::<f64>().sqrt();

    println!("nhtrack: paper preset, RK4, dt = {dt} s, t in [0, {t_end}] s\n");
    println!(
        "{:>6}  {:>12} {:>12} {:>12} {:>12}",
        "t [s]", "|x - xd|", "|y - yd|", "|th - thd|", "||q - qd||"
    );
    for target in [0.0, 1.0, 2.0, 5.0, 10.0] {
        let k = log
            .t
            .iter()
            .position(|&t| (t - target).abs() < 0.5 * dt)
            .unwrap_or(n - 1);
        let e = err(k);
        println!(
            "{:>6.1}  {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e}",
            log.t[k],
            e[0].abs(),
            e[1].abs(),
            e[2].abs(),
            norm(e)
        );
    }
    println!();
    for thr in [0.1, 0.01] {
        // the last record above the threshold; the error stays below from the next record on
        match (0..n).rev().find(|&k| norm(err(k)) >= thr) {
            None => println!("||q - qd|| < {thr} from t = 0"),
            Some(k) if k + 1 < n => println!(
                "||q - qd|| stays below {thr} after t = {:.3} s",
                log.t[k + 1]
            ),
            Some(_) => println!("||q - qd|| is not below {thr} at the end of the run"),
        }
    }
    let tau_max = log.tau.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let psi_max = log.psi_max.iter().fold(0.0f64, |m, &x| m.max(x));
    println!("max |tau| = {tau_max:.3} N m");
    println!("largest RBF activation = {psi_max:.3e}");
    Ok(())
}
