//! Host benchmarks: the whole tick of the shipped trajectory scene (headless, no recording),
//! and the cost of calling a plugin through the loaded C ABI against calling it statically.

use criterion::{Criterion, criterion_group, criterion_main};
use invar_host::{Instance, RunOptions, Scene, Simulation, default_plugin_dirs, library_file_name, load_declaration};
use invar_sdk::abi::{CreateInfo, Frame, MAX_DOF, RowSlot};
use invar_sdk::{Context, Plugin};
use std::hint::black_box;
use std::time::{Duration, Instant};

unsafe extern "C" fn no_log(_: *mut std::ffi::c_void, _: u32, _: *const u8, _: usize) {}

fn info() -> CreateInfo {
    CreateInfo {
        dt: 0.0005,
        dof: 3,
        inputs: 3,
        supervised: invar_sdk::Supervised::Tool as u32,
        row_offset: 0,
        joint_lower: [-1.0; MAX_DOF],
        joint_upper: [1.0; MAX_DOF],
        joint_velocity: [8.0; MAX_DOF],
        joint_effort: [11.0; MAX_DOF],
        joint_prismatic: [0; MAX_DOF],
        log: no_log,
        log_context: std::ptr::null_mut(),
        scene: std::ptr::null(),
        scene_len: 0,
        scene_path: std::ptr::null(),
        scene_path_len: 0,
    }
}

fn bench(c: &mut Criterion) {
    let path = format!(
        "{}/../../scenes/trajectory_supervision.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let scene = Scene::load(&path).unwrap();
    let mut sim = Simulation::new(
        &scene,
        &RunOptions {
            duration: Some(1e5),
            ..Default::default()
        },
    )
    .unwrap();
    c.bench_function("host/tick trajectory_supervision (headless)", |b| b.iter(|| sim.step()));
    // The two halves of the same tick, each timed alone while the other runs untimed.
    c.bench_function("host/control phase trajectory_supervision", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                let t = Instant::now();
                black_box(sim.control_phase());
                total += t.elapsed();
                sim.plant_phase();
            }
            total
        })
    });
    c.bench_function("host/plant phase trajectory_supervision", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                sim.control_phase();
                let t = Instant::now();
                black_box(sim.plant_phase());
                total += t.elapsed();
            }
            total
        })
    });

    let mut frame = Frame::new(3, 3, invar_sdk::Supervised::Tool, 0.0005);
    frame.reference_position[..3].copy_from_slice(&[0.3, 0.2, 0.4]);
    frame.state_position[..3].copy_from_slice(&[0.29, 0.21, 0.41]);
    // The pd plugin, loaded from its library through the ABI.
    let lib = default_plugin_dirs()
        .into_iter()
        .map(|d| d.join(library_file_name("invar_plugin_pd")))
        .find(|p| p.is_file())
        .expect("pd plugin built");
    let decl = load_declaration(&lib).unwrap();
    let mut dynamic = Instance::create(decl, "pd", "kp = 200.0", info(), 0).unwrap();
    c.bench_function("host/pd plugin tick, dynamic (C ABI)", |b| {
        b.iter(|| dynamic.tick(black_box(&mut frame)).unwrap())
    });
    // The same plugin linked statically and called as a Rust trait object would be.
    // SAFETY: the info's scene pointers are null.
    let ctx = unsafe { Context::new(info()) };
    let mut stat =
        invar_sdk::NominalPlugin::<invar_plugin_pd::Pd>::create(invar_plugin_pd::Config { kp: 200.0, kd: None }, &ctx)
            .unwrap();
    let slot = RowSlot { offset: 0, count: 0 };
    c.bench_function("host/pd plugin tick, static", |b| {
        b.iter(|| stat.tick(black_box(&mut frame), slot, &ctx).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
