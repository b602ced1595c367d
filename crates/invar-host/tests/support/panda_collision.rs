//! The `collision` set built in process on a shipped Panda scene, and frames of that scene's
//! run to evaluate it on: shared by `tests/collision_state.rs` and `benches/collision.rs`
//! (each includes this file as a module).

use invar_host::{RunOptions, Scene, Simulation};
use invar_plugin_collision::{Collision, Config};
use invar_sdk::abi::{CreateInfo, Frame, MAX_DOF};
use invar_sdk::{Constraint, Context, Supervised};

unsafe extern "C" fn no_log(_: *mut std::ffi::c_void, _: u32, _: *const u8, _: usize) {}

/// The shipped scene `name`'s text and path, and `count` consecutive frames of its run from
/// tick `from`.
pub fn frames(name: &str, from: usize, count: usize) -> (String, String, Vec<Frame>) {
    let path = format!("{}/../../scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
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
pub fn set(text: &str, path: &str, config: Config) -> Collision {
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

/// The config of rows for `panda_self_collision`'s self pairs only: d_safe 0.01 m, reach 0.11 m.
pub fn own_links() -> Config {
    Config {
        d_safe: 0.01,
        gamma: -5.0,
        activation: Some(0.1),
        links: None,
        obstacles: None,
        self_collision: Some(true),
    }
}
