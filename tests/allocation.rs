//! After construction, `step` and `run_into` make no heap allocation.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::Ordering;

use nhtrack::PaperSimulator;

struct Counting;

thread_local! {
    // only allocations made by the thread under test count (the test harness and the other
    // tests, on their own threads, have theirs)
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: no panic while thread-locals are being torn down
    let _ = COUNTING.try_with(|c| {
        if c.get() {
            let _ = COUNT.try_with(|n| n.set(n.get() + 1));
        }
    });
}

/// Allocations counted on this thread so far.
struct Allocations;

impl Allocations {
    fn load(&self, _: Ordering) -> usize {
        COUNT.with(|n| n.get())
    }
}

static ALLOCATIONS: Allocations = Allocations;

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

/// The path chart (its first projection searches the path) and the sampled-data controller
/// allocate nothing either once built.
#[cfg(feature = "scenario")]
#[test]
fn path_chart_and_controller_updates_do_not_allocate() {
    use nalgebra::{Vector2, Vector3};
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/lane_change.toml"
    ))
    .unwrap();
    let s = nhtrack::scenario::Scenario::from_toml_str(&text).unwrap();
    COUNTING.with(|c| c.set(true));
    let mut sim = s.build().unwrap();
    let mut log = sim.new_log(5.0, 1e-3, 10).unwrap();
    let mut ctrl = s.build_controller().unwrap();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    sim.run_into(5.0, 1e-3, 10, &mut log).unwrap();
    for k in 0..1000 {
        let m = nhtrack::Measurement {
            q: Vector3::new(0.002 * k as f64, -0.3, 0.1),
            v: Vector2::new(2.0, 0.0),
        };
        ctrl.update(k as f64 * 1e-3, &m).unwrap();
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(false));
    assert_eq!(
        after - before,
        0,
        "the path chart or the controller allocated"
    );
    assert_eq!(log.len(), 501);
}

mod common;

/// The car (n = 4, the generic simulator) steps and runs without touching the heap too.
#[test]
fn the_car_does_not_allocate() {
    let lane = nhtrack::reference::car::LaneChange::new(1.0, 1.0, 2.0, 4.0).unwrap();
    COUNTING.with(|c| c.set(true));
    let mut sim = common::car_simulator(lane, [5.0; 2], [0.5; 2]);
    let mut log = sim.new_log(3.0, 1e-3, 1).unwrap();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for _ in 0..1000 {
        sim.step(1e-3).unwrap();
    }
    sim.reset();
    sim.run_into(3.0, 1e-3, 1, &mut log).unwrap();
    assert_eq!(
        ALLOCATIONS.load(Ordering::SeqCst) - before,
        0,
        "the car allocated"
    );
    assert_eq!(log.len(), 3001);
}

/// The car in its path chart (the shipped circle) and in sampled mode, and the car's plant on
/// its own, run without touching the heap once built.
#[cfg(feature = "scenario")]
#[test]
fn the_cars_path_chart_sampled_loop_and_plant_do_not_allocate() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/car_circle.toml"
    ))
    .unwrap();
    let s = nhtrack::scenario::Scenario::from_toml_str(&text).unwrap();
    COUNTING.with(|c| c.set(true));
    let mut sim = s.build_car().unwrap();
    let mut log = sim.new_log(2.0, 1e-3, 10).unwrap();
    let mut sampled = s.build_car_sampled().unwrap();
    let mut sampled_log = sampled.new_log(2.0, 10).unwrap();
    let mut plant = s.build_car_plant().unwrap();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    sim.run_into(2.0, 1e-3, 10, &mut log).unwrap();
    sampled.run_into(2.0, 10, &mut sampled_log).unwrap();
    for _ in 0..1000 {
        plant
            .step(&nalgebra::Vector2::new(0.5, 0.01), 1e-3, 1)
            .unwrap();
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(false));
    assert_eq!(after - before, 0, "the car allocated");
    assert_eq!((log.len(), sampled_log.len()), (201, 201));
}
