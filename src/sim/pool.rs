//! A bounded, process-wide pool of `f64` buffers for trajectory logs.
//!
//! A fresh 10 s log at dt = 1e-3 is about 2.9 MB: writing it into newly mapped memory costs
//! about 700 page faults. [`crate::sim::log::Log`] draws its columns from this pool and gives them
//! back when it is dropped (in Python: when the last numpy array of a trajectory goes away), so
//! repeated runs reuse memory that is already mapped. Only buffers of at least [`MIN_BYTES`]
//! are kept, at most [`MAX_BYTES`] in all; the rest are freed as usual.

use std::sync::Mutex;

/// Buffers smaller than this are not worth pooling: the allocator reuses them without faults.
pub const MIN_BYTES: usize = 64 << 10;
/// The most memory the pool keeps.
pub const MAX_BYTES: usize = 64 << 20;

static POOL: Mutex<Pool> = Mutex::new(Pool::new(MAX_BYTES));

fn bytes(capacity: usize) -> usize {
    capacity.saturating_mul(std::mem::size_of::<f64>())
}

/// The pool's bookkeeping (one static instance; separate instances for tests).
#[derive(Debug)]
struct Pool {
    buffers: Vec<Vec<f64>>,
    held: usize,
    limit: usize,
}

impl Pool {
    const fn new(limit: usize) -> Self {
        Self {
            buffers: Vec::new(),
            held: 0,
            limit,
        }
    }

    /// The smallest pooled buffer with room for `capacity` numbers that is at most four times
    /// too big, emptied.
    fn take(&mut self, capacity: usize) -> Option<Vec<f64>> {
        let best = self
            .buffers
            .iter()
            .enumerate()
            .filter(|(_, v)| v.capacity() >= capacity && v.capacity() / 4 <= capacity)
            .min_by_key(|(_, v)| v.capacity())
            .map(|(i, _)| i)?;
        let mut v = self.buffers.swap_remove(best);
        self.held -= bytes(v.capacity());
        v.clear();
        Some(v)
    }

    /// Keep `v` (unless it is small or bigger than the whole pool), freeing the oldest buffers
    /// when the pool would exceed its bound: the buffers just given back are the likeliest to
    /// fit the next run.
    fn give(&mut self, v: Vec<f64>) {
        let b = bytes(v.capacity());
        if b < MIN_BYTES || b > self.limit {
            return;
        }
        self.held += b;
        self.buffers.push(v);
        while self.held > self.limit {
            let oldest = self.buffers.remove(0);
            self.held -= bytes(oldest.capacity());
        }
    }
}

/// An empty buffer with room for at least `capacity` numbers, from the pool when one fits.
pub(crate) fn take(capacity: usize) -> Vec<f64> {
    if bytes(capacity) >= MIN_BYTES {
        if let Some(v) = POOL.lock().ok().and_then(|mut p| p.take(capacity)) {
            return v;
        }
    }
    Vec::with_capacity(capacity)
}

/// [`take`], with an error naming `log_every` instead of an abort when the allocator refuses.
pub(crate) fn try_take(capacity: usize) -> crate::error::Result<Vec<f64>> {
    if bytes(capacity) >= MIN_BYTES {
        if let Some(v) = POOL.lock().ok().and_then(|mut p| p.take(capacity)) {
            return Ok(v);
        }
    }
    crate::sim::memory::try_vec("log_every", capacity)
}

/// Hand a buffer back for reuse.
pub(crate) fn give(v: Vec<f64>) {
    if bytes(v.capacity()) >= MIN_BYTES {
        if let Ok(mut p) = POOL.lock() {
            p.give(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A large buffer given back is handed out again (same memory, emptied); small and much too
    /// big ones are not; past the bound the oldest buffers are freed.
    #[test]
    fn large_buffers_are_reused_and_the_pool_is_bounded() {
        let n = 2 * MIN_BYTES / 8;
        let mut pool = Pool::new(4 * bytes(n));
        let mut v = Vec::with_capacity(n);
        v.extend((0..n).map(|i| i as f64));
        let ptr = v.as_ptr();
        pool.give(v);
        assert_eq!(pool.held, bytes(n));
        let w = pool.take(n).expect("the buffer fits");
        assert_eq!(w.as_ptr(), ptr, "the same memory comes back");
        assert!(w.is_empty() && w.capacity() >= n);
        assert_eq!(pool.held, 0);
        pool.give(w);
        assert!(
            pool.take(n / 8).is_none(),
            "eight times too big is not handed out"
        );
        assert!(pool.take(n + 1).is_none(), "too small is not handed out");
        pool.give(Vec::with_capacity(16));
        assert_eq!(pool.buffers.len(), 1, "small buffers are freed");
        for _ in 0..10 {
            pool.give(Vec::with_capacity(n));
        }
        assert_eq!(pool.held, 4 * bytes(n), "the bound holds");
        assert_eq!(pool.buffers.len(), 4);
        let newest = Vec::with_capacity(n);
        let newest_ptr = newest.as_ptr();
        pool.give(newest);
        assert_eq!(pool.held, 4 * bytes(n));
        assert!(
            pool.buffers.iter().any(|b| b.as_ptr() == newest_ptr),
            "the oldest go first"
        );
        pool.give(Vec::with_capacity(5 * n));
        assert_eq!(
            pool.held,
            4 * bytes(n),
            "a buffer bigger than the pool is not kept"
        );
    }
}
