//! Fuzz target: arbitrary bytes as a scenario file, then a short simulation. Nothing may
//! panic: every input is either rejected with an error or runs.
//!
//! cargo install cargo-fuzz && cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run scenario

#![no_main]

use libfuzzer_sys::fuzz_target;
use nhtrack::scenario::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(mut s) = Scenario::from_toml_str(text) else { return };
    // keep each run short
    s.simulation.t_end = s.simulation.t_end.clamp(0.0, 0.05);
    if !(s.simulation.dt >= 1e-4) {
        s.simulation.dt = 1e-3;
    }
    let _ = s.run();
    let _ = s.to_toml();
});
