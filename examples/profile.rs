//! A fixed workload for profilers: the paper preset for `T` seconds (default 10) at dt = 1e-3
//! into a preallocated log, printing the final state so nothing is optimised away.
//!
//! valgrind --tool=callgrind target/release/examples/profile 10
//! perf record -g target/release/examples/profile 100

fn main() -> Result<(), nhtrack::Error> {
    let t_end: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let mut sim = nhtrack::PaperSimulator::paper()?;
    let mut log = sim.new_log(t_end, 1e-3, 1)?;
    sim.run_into(t_end, 1e-3, 1, &mut log)?;
    println!("{:?} after {} records", sim.state().q, log.len());
    Ok(())
}
