//! The multibody's own step (`PlantOptions::direct_steps`, rapier's pipeline skipped) against
//! rapier's whole pipeline: the same run, bit for bit, on the ViSHaRD3 and the Panda, along
//! motions that drive joints into their stops (where the plant must fall back to the pipeline)
//! and with a force at the tool.

use invar_plant::{Plant, PlantOptions};
use invar_robot::{ChainSpec, Robot, SerialChain};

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

/// Runs both plants side by side under a joint PD towards targets that swing past the stops,
/// and checks every step's state and every body's pose bit for bit. Returns the direct plant's
/// share of direct steps.
fn compare(robot: &Robot, chain: &SerialChain, damping: f64, steps: usize) -> f64 {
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
    for step in 0..steps {
        let t = step as f64 * direct.dt();
        // Joint 1's target swings over 1.2 × its range, so that it reaches its stops and rests
        // on them for a while each period; the others swing within 0.7 of theirs.
        let tau: Vec<f64> = (0..n)
            .map(|k| {
                let (lo, hi) = limits[k];
                let (mid, half) = ((lo + hi) / 2.0, (hi - lo) / 2.0);
                let amplitude = if k == 1 { 1.2 } else { 0.7 };
                let target = mid + amplitude * half * (2.0 * t + k as f64).sin();
                40.0 * (target - direct.q()[k]) - 2.0 * direct.qd()[k]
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
    }
    assert_eq!(pipeline.direct_steps(), 0);
    eprintln!("direct steps: {} of {steps}", direct.direct_steps());
    direct.direct_steps() as f64 / steps as f64
}

#[test]
fn the_direct_step_is_the_pipeline_step_bit_for_bit() {
    let (robot, chain) = vishard3();
    let share = compare(&robot, &chain, 0.05, 6000);
    // Both paths taken: joints rest on their stops for part of each swing.
    assert!(share > 0.3 && share < 0.95, "direct share {share}");
    let (robot, chain) = panda();
    let share = compare(&robot, &chain, 0.0, 3000);
    assert!(share > 0.1 && share < 0.95, "direct share {share}");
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
