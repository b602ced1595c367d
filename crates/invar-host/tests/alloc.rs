//! Zero heap allocations in the control part of the tick after warm-up, on the shipped
//! trajectory scene: counted in the host (this binary's global allocator) and inside every
//! plugin library (the SDK's counting allocator, read through the ABI).

use invar_host::{RunOptions, Scene, Simulation};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Whether this thread's allocations count: only the simulating test threads' do, so that
    /// the test harness's own (its "running for over 60 seconds" notice on a loaded machine)
    /// cannot be blamed on the tick.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
    /// This thread's allocations while counted: each test its own, so that tests running side
    /// by side (and a plant served by another thread) never count into each other's.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    if COUNTED.with(Cell::get) {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
    }
}

/// This thread's allocations so far.
fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

// SAFETY: forwards every call unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn control_phase_does_not_allocate_after_warm_up() {
    // Fig. 1 (supervised robot) and Fig. 6 (supervised reference, operator, real-coordinate rows).
    for name in ["trajectory_supervision.toml", "haptic_rendering.toml"] {
        check(name, 20_000, 1, 0);
    }
    // The realistic loop: encoder velocity estimate, actuation delay with its prediction, and the
    // measurement on the true state after each of the 10 plant steps per tick (in the plant
    // phase, where only rapier may allocate).
    for name in ["trajectory_realistic.toml", "haptic_realistic.toml"] {
        check(name, 4_000, 10, 0);
    }
    // Whole-arm collision rows (parry3d queries in the plugin's tick and evaluate) and the
    // host's clearance measurement after every step: the first 3 s, ball and box included.
    // With colliders rapier's broad and narrow phases allocate too: 11 per step measured in a
    // debug build, where the chain alone takes 9; the 24 distance queries per step take none.
    check("panda_obstacles.toml", 6_000, 1, 3);
}

/// Against an external plant (served by a thread of this test, whose allocations, rapier's
/// among them, do not count) the whole tick allocates nothing: the command sent and the state
/// received go through fixed buffers.
#[test]
fn a_tick_against_an_external_plant_does_not_allocate() {
    let path = format!(
        "{}/../../scenes/trajectory_supervision.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let socket = std::env::temp_dir().join(format!("invar-alloc-{}.sock", std::process::id()));
    let address = invar_plant_link::EndpointAddress::Unix(socket);
    let mut endpoint = invar_plant_link::Endpoint::bind(&address).unwrap();
    let served = Scene::load(&path).unwrap();
    let server = std::thread::spawn(move || {
        invar_host::serve_plant(&served, &mut endpoint, &Default::default()).map_err(|e| e.to_string())
    });
    COUNTED.with(|c| c.set(true));
    let overrides: Vec<invar_host::Override> = [
        "plant.kind=\"external\"".to_string(),
        format!("plant.address=\"{address}\""),
        "plant.deadline_ms=2000".into(),
        "plant.timeout_s=60".into(),
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let scene = Scene::load_with(&path, &overrides).unwrap();
    let mut sim = Simulation::new(&scene, &RunOptions::default()).unwrap();
    for _ in 0..200 {
        sim.step();
    }
    let before = allocations();
    for _ in 0..10_000 {
        sim.step();
    }
    let allocated = allocations() - before;
    assert_eq!(sim.plant().external().unwrap().missed(), 0);
    drop(sim);
    COUNTED.with(|c| c.set(false));
    server.join().unwrap().unwrap();
    assert_eq!(
        allocated, 0,
        "10 000 ticks against an external plant allocated {allocated} times"
    );
}

/// Runs `ticks` of scene `name` and counts allocations per phase; rapier may allocate its own
/// per step, and `contacts` more per step when the scene has colliders.
fn check(name: &str, ticks: u64, substeps: u64, contacts: u64) {
    COUNTED.with(|c| c.set(true));
    let path = format!("{}/../../scenes/{name}", env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(&path).unwrap();
    let mut sim = Simulation::new(&scene, &RunOptions::default()).unwrap();
    // The plugins' counters are live: creating the instances allocated.
    assert!(sim.plugin_allocations().unwrap() > 0);
    for _ in 0..200 {
        sim.step();
    }
    let (mut host, mut plugins, mut plant, mut measuring) = (0, 0, 0, 0);
    // 10 s of the scene (the first 2 s of the realistic ones): walls, edges and corners are
    // reached.
    for _ in 0..ticks {
        let h0 = allocations();
        let p0 = sim.plugin_allocations().expect("SDK plugins count allocations");
        sim.control_phase();
        host += allocations() - h0;
        plugins += sim.plugin_allocations().unwrap() - p0;
        let r0 = allocations();
        let p0 = sim.plugin_allocations().unwrap();
        sim.plant_phase();
        plant += allocations() - r0;
        measuring += sim.plugin_allocations().unwrap() - p0;
    }
    eprintln!(
        "{name}: allocations over {ticks} ticks: control phase {host} (host) + {plugins} (plugins); plant phase {plant}"
    );
    assert_eq!(host, 0, "{name}: the host's control phase allocated");
    assert_eq!(plugins, 0, "{name}: the plugins allocated in tick");
    // rapier's step allocates internally (8 per step in release, 9 in debug: change tracking,
    // solver vectors, LU factorisations; see ARCHITECTURE.md): recorded, not avoidable through
    // its API; it must at least stay bounded per step.
    // Exactly rapier's own per step and nothing else: the measurement on the true state (host
    // and plugins' evaluate) allocates nothing.
    let per_step = if cfg!(debug_assertions) { 9 } else { 8 } + contacts;
    assert!(
        plant <= ticks * substeps * per_step,
        "{name}: the plant phase allocated {plant} times, more than rapier's {per_step} per step"
    );
    assert_eq!(measuring, 0, "{name}: the plugins allocated in evaluate");
}
