//! The collision set keeps state from tick to tick (each query's GJK start, each combination's
//! distance floor, the poses its shapes' motion is measured from). Its rows along a run agree
//! with the same set's rows computed from no state at every tick (every floor unknown, every
//! query cold): the same pairs in reach, the same distances. Its own test binary: the plugin
//! linked as a library brings its allocation counter.

use invar_host::{RunOptions, Scene, Simulation};
use invar_plugin_collision::{Collision, Config};
use invar_sdk::abi::{AbiRow, CreateInfo, Frame, MAX_DOF, MAX_ROWS};
use invar_sdk::{Constraint, Context, Supervised};

unsafe extern "C" fn no_log(_: *mut std::ffi::c_void, _: u32, _: *const u8, _: usize) {}

/// The shipped scene `name`'s path.
fn shipped(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.toml"))
}

/// `count` consecutive frames of the shipped scene `name` from tick `from`, with its text and
/// path.
fn frames(name: &str, from: usize, count: usize) -> (String, String, Vec<Frame>) {
    let path = shipped(name).to_string_lossy().into_owned();
    let text = std::fs::read_to_string(&path).unwrap();
    let scene = Scene::load(&path).unwrap();
    let mut sim = Simulation::new(&scene, &RunOptions::default()).unwrap();
    for _ in 0..from {
        sim.step();
    }
    let frames = (0..count)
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

/// Runs `config`'s set over `frames` twice, with its state and from none at each tick;
/// returns the row-ticks in reach.
fn agree(text: &str, path: &str, frames: &[Frame], config: impl Fn() -> Config, reach: f64) -> usize {
    let (kept, mut cold) = (set(text, path, config()), set(text, path, config()));
    let mut none = Vec::new();
    cold.save_state(&mut none).unwrap();
    let n = kept.row_names().len();
    let (mut a, mut b) = ([AbiRow::EMPTY; MAX_ROWS], [AbiRow::EMPTY; MAX_ROWS]);
    let mut in_reach = 0;
    for (t, f) in frames.iter().enumerate() {
        kept.rows(f, &mut a[..n]).unwrap();
        cold.load_state(&none).unwrap();
        cold.rows(f, &mut b[..n]).unwrap();
        for (r, (x, y)) in a[..n].iter().zip(&b[..n]).enumerate() {
            let active = |row: &AbiRow| row.a.iter().any(|v| *v != 0.0);
            let name = &kept.row_names()[r];
            // y = d_safe − d; at the edge of reach GJK's tolerance may fall either side.
            let d = -y.y[0];
            if active(x) != active(y) && (d + reach).abs() > 1e-8 {
                panic!(
                    "tick {t}, {name}: in reach {} with state, {} without",
                    active(x),
                    active(y)
                );
            }
            if active(x) && active(y) {
                assert!(
                    (x.y[0] - y.y[0]).abs() < 1e-9,
                    "tick {t}, {name}: {} against {}",
                    x.y[0],
                    y.y[0]
                );
                in_reach += 1;
            }
        }
    }
    in_reach
}

#[test]
fn rows_with_the_kept_state_agree_with_rows_from_none() {
    // The ball passing the arm (1.4–1.9 s): pairs come into reach and leave it.
    let (text, path, near) = frames("panda_obstacles", 2800, 1000);
    let config = || Config {
        d_safe: 0.03,
        gamma: -5.0,
        activation: Some(0.25),
        links: None,
        obstacles: None,
        self_collision: None,
    };
    let in_reach = agree(&text, &path, &near, config, 0.28);
    assert!(in_reach > 5000, "only {in_reach} row-ticks in reach");
    // The arm folding onto itself.
    let (text, path, folding) = frames("panda_self_collision", 400, 600);
    let own = || Config {
        d_safe: 0.01,
        gamma: -5.0,
        activation: Some(0.1),
        links: None,
        obstacles: None,
        self_collision: Some(true),
    };
    let in_reach = agree(&text, &path, &folding, own, 0.11);
    assert!(in_reach > 3000, "only {in_reach} row-ticks in reach");
}
