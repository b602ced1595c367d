//! The multibody's own step (`PlantOptions::direct_steps`, rapier's pipeline skipped) against
//! rapier's whole pipeline: the same run, bit for bit, on the ViSHaRD3 and the Panda, along
//! motions that drive joints into their stops (where the plant must fall back to the pipeline)
//! and with a force at the tool; and among obstacles, out of rapier's contact reach.

use invar_geometry::{BodyShapes, Obstacle, World};
use invar_plant::{Plant, PlantOptions};
use invar_robot::{ChainSpec, Robot, SerialChain};
use nalgebra::Vector3;
use std::path::Path;

fn vishard3() -> (Robot, SerialChain) {
    let robot = Robot::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/vishard3/vishard3.urdf"
    ))
    .unwrap();
    let chain = robot.serial_chain(None).unwrap();
    (robot, chain)
}

fn panda() -> (Robot, SerialChain) {
    let robot = Robot::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/example-robot-data/robots/panda_description/urdf/panda.urdf"
    ))
    .unwrap();
    let chain = robot
        .chain(&ChainSpec {
            tool: Some("panda_hand".into()),
            ..ChainSpec::default()
        })
        .unwrap();
    (robot, chain)
}

/// What [`compare`] saw of the direct plant.
struct Shares {
    /// Share of its steps taken directly.
    direct: f64,
    /// Direct steps fast enough for rapier's energy guard to run (`dt·max|q̇| ≥ 1e-3`), where
    /// the direct step must form the constraint-only mass the guard may fall back to.
    fast_direct: usize,
}

/// Runs both plants side by side from `q0` at rest under a joint PD of stiffness `gain` towards
/// targets that swing past the stops (`gain` 0: a free swing), and checks every step's state,
/// every body's pose and rapier's constraint-only mass bit for bit.
fn compare(robot: &Robot, chain: &SerialChain, damping: f64, steps: usize, gain: f64, q0: &[f64]) -> Shares {
    let n = chain.dof();
    let options = |direct_steps| PlantOptions {
        friction: Some(vec![0.0; n]),
        damping: Some(vec![damping; n]),
        direct_steps,
        ..PlantOptions::default()
    };
    let mut direct = Plant::from_chain(robot, chain, &options(true)).unwrap();
    let mut pipeline = Plant::from_chain(robot, chain, &options(false)).unwrap();
    let limits: Vec<(f64, f64)> = chain
        .joints
        .iter()
        .map(|&j| (robot.joints[j].limits.lower, robot.joints[j].limits.upper))
        .collect();
    for plant in [&mut direct, &mut pipeline] {
        plant.set_state(q0, &vec![0.0; n]).unwrap();
    }
    let (mut direct_before, mut fast_direct) = (0, 0);
    for step in 0..steps {
        let fast = direct.qd().iter().any(|v| v.abs() * direct.dt() >= 1e-3);
        let t = step as f64 * direct.dt();
        // Joint 1's target swings over 1.2 × its range, so that it reaches its stops and rests
        // on them for a while each period; the others swing within 0.7 of theirs.
        let tau: Vec<f64> = (0..n)
            .map(|k| {
                let (lo, hi) = limits[k];
                let (mid, half) = ((lo + hi) / 2.0, (hi - lo) / 2.0);
                let amplitude = if k == 1 { 1.2 } else { 0.7 };
                let target = mid + amplitude * half * (2.0 * t + k as f64).sin();
                gain * (target - direct.q()[k]) - gain / 20.0 * direct.qd()[k]
            })
            .collect();
        let force = nalgebra::Vector3::new(0.0, 5.0 * (3.0 * t).sin(), 0.0);
        for plant in [&mut direct, &mut pipeline] {
            plant.set_torques(&tau);
            plant.set_tool_force(force);
            plant.step();
        }
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(
            same(direct.q(), pipeline.q()),
            "step {step}: q {:?} vs {:?}",
            direct.q(),
            pipeline.q()
        );
        assert!(same(direct.qd(), pipeline.qd()), "step {step}: q̇ differs");
        assert!(same(direct.qdd(), pipeline.qdd()), "step {step}: q̈ differs");
        for b in 0..=n {
            assert_eq!(
                direct.body_pose(b),
                pipeline.body_pose(b),
                "step {step}: body {b}'s pose"
            );
        }
        assert_eq!(direct.tool_position(), pipeline.tool_position(), "step {step}");
        // The constraint-only mass: left out only by a slow direct step, the pipeline's else.
        let stepped_directly = direct.direct_steps() > direct_before;
        direct_before = direct.direct_steps();
        fast_direct += usize::from(stepped_directly && fast);
        match direct.inverse_augmented_mass() {
            None => assert!(stepped_directly && !fast, "step {step}: no mass"),
            Some(m) => assert_eq!(Some(m), pipeline.inverse_augmented_mass(), "step {step}"),
        }
    }
    assert_eq!(pipeline.direct_steps(), 0);
    eprintln!(
        "direct steps: {} of {steps}, {fast_direct} of them fast",
        direct.direct_steps()
    );
    Shares {
        direct: direct.direct_steps() as f64 / steps as f64,
        fast_direct,
    }
}

#[test]
fn the_direct_step_is_the_pipeline_step_bit_for_bit() {
    let (robot, chain) = vishard3();
    let s = compare(&robot, &chain, 0.05, 6000, 40.0, &[0.0; 3]);
    // Both paths taken: joints rest on their stops for part of each swing.
    assert!(s.direct > 0.3 && s.direct < 0.95, "direct share {}", s.direct);
    assert!(s.fast_direct > 100, "fast direct steps {}", s.fast_direct);
    let (robot, chain) = panda();
    let s = compare(&robot, &chain, 0.0, 3000, 40.0, &[0.0; 7]);
    assert!(s.direct > 0.1 && s.direct < 0.95, "direct share {}", s.direct);
}

/// The free swing of the plant's energy test (`tests/plant/plant.rs`), undamped and fast (several
/// rad/s), where rapier's energy guard re-solves some steps with the constraint-only mass.
#[test]
fn a_free_swing_is_the_pipeline_swing_bit_for_bit() {
    let (robot, chain) = vishard3();
    let s = compare(&robot, &chain, 0.0, 10_000, 0.0, &[0.3, 0.9, -0.4]);
    // Both kinds of direct step: fast (the mass formed) and slow (left out). Measured 7633 and
    // 622 of 10 000.
    let slow_direct = (s.direct * 10_000.0).round() as usize - s.fast_direct;
    assert!(s.fast_direct > 1000, "fast direct steps {}", s.fast_direct);
    assert!(slow_direct > 200, "slow direct steps {slow_direct}");
}

#[test]
fn friction_and_several_solver_iterations_keep_the_pipeline() {
    let (robot, chain) = vishard3();
    for options in [
        PlantOptions::default(),
        PlantOptions {
            friction: Some(vec![0.0; 3]),
            solver_iterations: 2,
            ..PlantOptions::default()
        },
    ] {
        let mut plant = Plant::from_chain(&robot, &chain, &options).unwrap();
        plant.set_state(&[0.3, 0.5, -1.0], &[0.0; 3]).unwrap();
        for _ in 0..10 {
            plant.step();
        }
        assert_eq!(plant.direct_steps(), 0);
    }
}

/// The obstacles of `scenes/panda_obstacles.toml` (the table, the box, the ball crossing at
/// 0.5 m/s), the ball's path starting at `ball`.
fn scene_obstacles(ball: [f64; 3]) -> Vec<Obstacle> {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/panda_obstacles.toml"
    ));
    let mut obstacles = World::from_scene(&std::fs::read_to_string(path).unwrap(), path)
        .unwrap()
        .obstacles;
    let moving = obstacles.iter_mut().find(|o| o.name == "ball").unwrap();
    moving.pose.translation.vector = Vector3::from(ball);
    obstacles
}

/// What [`among_obstacles`] saw.
#[derive(Debug)]
struct Contacts {
    /// Steps the direct plant took directly.
    direct: u64,
    /// Steps in contact (a penetration reported), the deepest penetration (m).
    contact_steps: usize,
    deepest: f64,
}

/// The Panda among `obstacles` for `steps` steps, its joints driven by a PD from "ready"
/// towards `target` (reached in 2 s) and held there, once with direct steps and once through
/// the pipeline only: every step's joint state and body poses compared bit for bit.
fn among_obstacles(obstacles: &[Obstacle], target: [f64; 7], steps: usize) -> Contacts {
    let (robot, chain) = panda();
    let shapes = BodyShapes::new(&robot, &chain).unwrap();
    let n = chain.dof();
    let options = |direct_steps| PlantOptions {
        friction: Some(vec![0.0; n]),
        direct_steps,
        ..PlantOptions::default()
    };
    let mut direct = Plant::from_chain(&robot, &chain, &options(true)).unwrap();
    let mut pipeline = Plant::from_chain(&robot, &chain, &options(false)).unwrap();
    let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    for plant in [&mut direct, &mut pipeline] {
        plant.add_obstacles(&shapes, obstacles);
        plant.set_state(&ready, &[0.0; 7]).unwrap();
    }
    let (mut contact_steps, mut deepest) = (0, 0.0f64);
    for step in 0..steps {
        let s = (step as f64 * direct.dt() / 2.0).min(1.0);
        for plant in [&mut direct, &mut pipeline] {
            let tau: Vec<f64> = (0..n)
                .map(|k| 200.0 * (ready[k] + s * (target[k] - ready[k]) - plant.q()[k]) - 20.0 * plant.qd()[k])
                .collect();
            plant.set_torques(&tau);
            plant.step();
        }
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same(direct.q(), pipeline.q()), "step {step}: q differs");
        assert!(same(direct.qd(), pipeline.qd()), "step {step}: q̇ differs");
        for b in 0..=n {
            assert_eq!(direct.body_pose(b), pipeline.body_pose(b), "step {step}: body {b}");
        }
        assert_eq!(direct.penetration(), pipeline.penetration(), "step {step}");
        if let Some(d) = pipeline.penetration() {
            contact_steps += 1;
            deepest = deepest.max(d);
        }
    }
    assert_eq!(pipeline.direct_steps(), 0);
    let seen = Contacts {
        direct: direct.direct_steps(),
        contact_steps,
        deepest,
    };
    eprintln!("{seen:?} of {steps} steps");
    seen
}

/// Out of rapier's contact reach the plant steps the multibody alone, and the run is the
/// pipeline's bit for bit, contacts included: the hand pressed onto the box, and the ball
/// swept through the resting arm (a moving obstacle set where it is when the pipeline takes
/// over again).
#[test]
fn among_obstacles_the_direct_steps_leave_the_run_bit_for_bit_the_same() {
    // Measured: 3067 direct steps of 8000; 4560 steps in contact, 3.37e-4 m deep.
    let pressed = among_obstacles(
        &scene_obstacles([0.42, -0.90, 0.62]),
        [0.0, 0.35, 0.0, -1.75, 0.0, 2.1, 0.785],
        8000,
    );
    assert!(pressed.direct > 1000, "{pressed:?}");
    assert!(pressed.contact_steps > 1000 && pressed.deepest > 1e-4, "{pressed:?}");
    let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let struck = among_obstacles(&scene_obstacles([0.30, -0.90, 0.48]), ready, 6000);
    assert!(struck.direct > 1000, "{struck:?}");
    assert!(struck.contact_steps > 10, "{struck:?}");
}
