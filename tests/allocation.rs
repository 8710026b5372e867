//! After construction, `step` and `run_into` make no heap allocation.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use nhtrack::PaperSimulator;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // only allocations made by the thread under test count (the test harness has its own)
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTING.with(|c| c.get()) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_and_run_into_do_not_allocate() {
    COUNTING.with(|c| c.set(true));
    let mut sim = PaperSimulator::paper().unwrap();
    let mut log = sim.new_log(10.0, 1e-3, 1).unwrap();

    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..10_000 {
        sim.step(1e-3).unwrap();
    }
    let after_steps = ALLOCATIONS.load(Ordering::SeqCst);

    sim.reset();
    let before_run = ALLOCATIONS.load(Ordering::SeqCst);
    sim.run_into(10.0, 1e-3, 1, &mut log).unwrap();
    let after_run = ALLOCATIONS.load(Ordering::SeqCst);

    assert_eq!(after_steps - before, 0, "10,000 steps allocated");
    assert_eq!(
        after_run - before_run,
        0,
        "run_into of 10,000 steps allocated"
    );
    assert_eq!(log.len(), 10_001);
    // the counter works: a fresh log allocates
    let probe = sim.new_log(11.0, 1e-3, 1).unwrap();
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > after_run);
    drop(probe);
}
