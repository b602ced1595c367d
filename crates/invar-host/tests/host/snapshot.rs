//! Snapshots: restoring one makes the following ticks repeat bit for bit — plant, host and
//! every plugin's state (the supervisor's warm start, the F/T sensor's noise generator).

use crate::common::without_timing;
use invar_host::{RunOptions, Scene, Simulation};

fn scene(name: &str) -> Scene {
    Scene::load(format!("{}/../../scenes/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// Everything a tick leaves behind that a user could look at, as bits.
fn trace(sim: &mut Simulation, ticks: usize) -> Vec<Vec<u64>> {
    (0..ticks)
        .map(|_| {
            sim.step();
            let f = sim.frame();
            let mut v: Vec<u64> = f.q[..3]
                .iter()
                .chain(&f.qd[..3])
                .chain(&f.tool_position)
                .chain(&f.state_position)
                .chain(&f.state_velocity)
                .chain(&f.u_nominal)
                .chain(&f.u_corrected)
                .chain(&f.measured_force)
                .chain(&f.operator_force)
                .chain(sim.torques())
                .map(|x| x.to_bits())
                .collect();
            v.push(f.supervisor.binding);
            v.push(f.supervisor.phi_max.to_bits());
            v
        })
        .collect()
}

fn replays(name: &str, before: usize, after: usize) {
    let mut sim = Simulation::new(&scene(name), &RunOptions::default()).unwrap();
    trace(&mut sim, before);
    let snap = sim.snapshot().unwrap();
    assert_eq!(snap.tick(), before as u64);
    let first = trace(&mut sim, after);
    let first_report = without_timing(&sim.report(0.0));
    sim.restore(&snap).unwrap();
    let second = trace(&mut sim, after);
    let second_report = without_timing(&sim.report(0.0));
    let diverged = first.iter().zip(&second).position(|(a, b)| a != b);
    assert_eq!(
        diverged,
        None,
        "{name}: the replay diverges at tick {:?}",
        diverged.map(|k| k + before)
    );
    assert_eq!(first_report, second_report, "{name}: the report differs");
    // The stretch is not trivial: the arm moved and (supervised scenes) a row bound.
    assert_ne!(first[0], first[after - 1]);
    assert!(
        name.contains("passthrough") || first.iter().any(|t| t[t.len() - 2] != 0),
        "{name}: no row bound after the snapshot"
    );
}

#[test]
fn a_restored_trajectory_run_repeats_bit_for_bit() {
    // From 1.5 s (before IC1) to 4 s: through the outer-radius phase, warm starts in play.
    replays("trajectory_supervision.toml", 3000, 5000);
}

#[test]
fn a_restored_haptic_run_with_sensor_noise_repeats_bit_for_bit() {
    // F/T noise: the sensor's generator is part of the snapshot.
    replays("haptic_model_error.toml", 3000, 5000);
}

#[test]
fn a_plugin_that_cannot_save_its_state_is_named() {
    // The test plugins keep the SDK's default: no snapshots.
    let dir = crate::common::scratch_dir();
    let robots = format!("{}/../../robots", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(format!(
        "{}/../../scenes/trajectory_supervision.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("../robots", &robots)
    .replace(
        "path = \"invar_plugin_pd\"",
        "path = \"invar_plugin_test_faulty_nominal\"",
    )
    .replace("kp = 200.0 ", "from_tick = 0 ");
    let path = dir.join("faulty.toml");
    std::fs::write(&path, text).unwrap();
    let mut sim = Simulation::new(&Scene::load(&path).unwrap(), &RunOptions::default()).unwrap();
    sim.step();
    let e = sim.snapshot().err().expect("no snapshot").to_string();
    assert!(
        e.contains("plugin 'pd'") && e.contains("does not support snapshots"),
        "{e}"
    );
}

#[test]
fn the_other_shipped_scenes_replay_from_a_snapshot_too() {
    // Unsupervised, friction and encoders, the CBF baseline, the exact-model haptic scene, and
    // the realistic loops (velocity estimator, torques in flight, true-state statistics).
    for name in [
        "trajectory_passthrough.toml",
        "trajectory_model_error.toml",
        "trajectory_cbf.toml",
        "haptic_rendering.toml",
        "trajectory_realistic.toml",
        "haptic_realistic.toml",
    ] {
        replays(name, 3000, 3000);
    }
}
