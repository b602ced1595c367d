//! The collision set's rows, over 200 consecutive ticks of a scene (0.1 s; the set keeps what
//! one tick's queries found for the next, as in a run):
//!
//! - `scenes/panda_obstacles.toml`, 8 links × 3 obstacles (24 rows): parry3d distances between
//!   the Panda's link hulls and a half-space, a box and a ball, with each active row's Jacobian
//!   terms. Once with the ball near the arm (from t = 1.65 s: pairs within reach, several
//!   active), and once with the same frames lifted 10 m (every pair far: what a pair beyond
//!   reach costs). Goal (#30): ≤ 5 µs per tick with the ball near (3 µs), under 0.1 µs per far
//!   pair.
//! - `scenes/panda_self_collision.toml`, the arm's 36 pairs of its own links, from t = 0.3 s
//!   (the fingers near panda_link2, the rows binding).

use criterion::{Criterion, criterion_group, criterion_main};
use invar_host::{RunOptions, Scene, Simulation};
use invar_plugin_collision::{Collision, Config};
use invar_sdk::abi::{AbiRow, CreateInfo, Frame, MAX_DOF, MAX_ROWS};
use invar_sdk::{Constraint, Context, Supervised};
use std::hint::black_box;

unsafe extern "C" fn no_log(_: *mut std::ffi::c_void, _: u32, _: *const u8, _: usize) {}

/// Scene `name`'s text and path, and 200 consecutive frames from tick `from`.
fn frames(name: &str, from: usize) -> (String, String, Vec<Frame>) {
    let path = format!("{}/../../scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let scene = Scene::load(&path).unwrap();
    let mut sim = Simulation::new(&scene, &RunOptions::default()).unwrap();
    for _ in 0..from {
        sim.step();
    }
    let frames = (0..200)
        .map(|_| {
            sim.step();
            *sim.frame()
        })
        .collect();
    (text, path, frames)
}

/// The set of `config` on the Panda of the scene `text` at `path`.
fn set(text: &str, path: &str, config: Config) -> Collision {
    let info = CreateInfo {
        dt: 0.0005,
        dof: 7,
        inputs: 7,
        supervised: Supervised::Joints as u32,
        row_offset: 0,
        joint_lower: [-3.0; MAX_DOF],
        joint_upper: [3.0; MAX_DOF],
        joint_velocity: [2.0; MAX_DOF],
        joint_effort: [87.0; MAX_DOF],
        joint_prismatic: [0; MAX_DOF],
        log: no_log,
        log_context: std::ptr::null_mut(),
        scene: text.as_ptr(),
        scene_len: text.len(),
        scene_path: path.as_ptr(),
        scene_path_len: path.len(),
    };
    // SAFETY: the scene pointers are `text` and `path`, alive for the call (the set copies
    // what it keeps).
    let ctx = unsafe { Context::new(info) };
    Collision::create(config, &ctx).unwrap()
}

/// Benchmarks `set`'s rows over `frames`, cycling.
fn cycle(c: &mut Criterion, label: &str, set: &Collision, frames: &[Frame]) {
    let n = set.row_names().len();
    let mut rows = [AbiRow::EMPTY; MAX_ROWS];
    let mut active = 0;
    for frame in frames {
        set.rows(frame, &mut rows[..n]).unwrap();
        active += rows[..n].iter().filter(|r| r.a.iter().any(|v| *v != 0.0)).count();
    }
    let per_tick = active as f64 / frames.len() as f64;
    let mut k = 0;
    c.bench_function(
        &format!("collision/{label} ({per_tick:.1} of {n} rows in reach)"),
        |b| {
            b.iter(|| {
                k = (k + 1) % frames.len();
                set.rows(black_box(&frames[k]), black_box(&mut rows[..n])).unwrap()
            })
        },
    );
}

fn bench(c: &mut Criterion) {
    let links = [
        "panda_link3",
        "panda_link4",
        "panda_link5",
        "panda_link6",
        "panda_link7",
        "panda_hand",
        "panda_leftfinger",
        "panda_rightfinger",
    ];
    let config = || Config {
        d_safe: 0.03,
        gamma: -5.0,
        activation: Some(0.25),
        links: Some(links.map(String::from).to_vec()),
        obstacles: None,
        self_collision: None,
    };
    let (text, path, near) = frames("panda_obstacles", 3300);
    // The same ticks with the arm 10 m up: every link far from the table, the box and the ball.
    let far: Vec<Frame> = near
        .iter()
        .map(|f| {
            let mut f = *f;
            for p in f.body_position.iter_mut().chain(f.joint_origin.iter_mut()) {
                p[2] += 10.0;
            }
            f
        })
        .collect();
    for (label, frames) in [("ball near the arm", &near), ("the arm 10 m up", &far)] {
        let set = set(&text, &path, config());
        assert_eq!(set.row_names().len(), 24);
        cycle(c, &format!("8 links x 3 obstacles, {label}"), &set, frames);
    }
    let (text, path, folding) = frames("panda_self_collision", 600);
    let own = Config {
        d_safe: 0.01,
        gamma: -5.0,
        activation: Some(0.1),
        links: None,
        obstacles: None,
        self_collision: Some(true),
    };
    let set = set(&text, &path, own);
    assert_eq!(set.row_names().len(), 36);
    cycle(c, "36 pairs of the arm's own links, folding", &set, &folding);
}

criterion_group!(benches, bench);
criterion_main!(benches);
