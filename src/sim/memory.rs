//! The memory a run may hold: a budget checked before a run or a batch starts, and fallible
//! allocation of logs, so that running out of memory is an error naming the setting to change,
//! never an abort of the process.
//!
//! The default budget is half of the memory the system reports available when it is first
//! asked (Linux: `MemAvailable` in /proc/meminfo; elsewhere, or unreadable: 4 GiB);
//! [`set_budget`] replaces it.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// 0: not yet read.
static BUDGET: AtomicU64 = AtomicU64::new(0);

/// The fallback budget when the system does not say what is available.
const FALLBACK: u64 = 4 << 30;

fn available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// The budget in bytes.
pub fn budget() -> u64 {
    match BUDGET.load(Ordering::Relaxed) {
        0 => {
            let b = available().map_or(FALLBACK, |a| (a / 2).max(1 << 20));
            BUDGET.store(b, Ordering::Relaxed);
            b
        }
        b => b,
    }
}

/// Replace the budget (bytes, > 0); 0 goes back to the default.
pub fn set_budget(bytes: u64) {
    BUDGET.store(bytes, Ordering::Relaxed);
}

/// Refuse `needed` bytes beyond the budget, naming `field` as what to change.
///
/// # Errors
///
/// [`Error::Memory`] naming `field`.
pub fn check(field: &str, needed: f64, what: &str) -> Result<()> {
    let budget = budget();
    if needed > budget as f64 {
        return Err(Error::Memory {
            field: field.into(),
            reason: format!(
                "{what} would need {} but the memory budget is {} (half the available memory by \
                 default; nhtrack.set_memory_budget changes it)",
                human(needed),
                human(budget as f64)
            ),
        });
    }
    Ok(())
}

/// Bytes as "3.2 GiB".
pub fn human(bytes: f64) -> String {
    const GIB: f64 = (1u64 << 30) as f64;
    const MIB: f64 = (1u64 << 20) as f64;
    if bytes >= GIB {
        format!("{:.1} GiB", bytes / GIB)
    } else {
        format!("{:.1} MiB", bytes / MIB)
    }
}

/// A vector with room for `capacity` numbers, or an error naming `field` if the allocator
/// refuses.
///
/// # Errors
///
/// [`Error::Memory`] naming `field`.
pub fn try_vec(field: &str, capacity: usize) -> Result<Vec<f64>> {
    let mut v = Vec::new();
    v.try_reserve_exact(capacity).map_err(|_| Error::Memory {
        field: field.into(),
        reason: format!(
            "the allocator refused {} for a log column",
            human(capacity as f64 * 8.0)
        ),
    })?;
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_refuses_and_names_the_setting() {
        assert!(budget() >= 1 << 20);
        let e = check("simulation.log_every", 1e30, "the log").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("simulation.log_every: the log would need"),
            "{e}"
        );
        assert!(check("x", 1.0, "a byte").is_ok());
        // a request the allocator cannot meet is an error, not an abort
        assert!(try_vec("log", usize::MAX / 16).is_err());
    }
}
