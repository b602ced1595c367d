//! The published arms vendored under `robots/example-robot-data` (Franka Panda, UR5, SO-101,
//! and the Talos humanoid from its base through the torso to a gripper):
//! each loads unchanged from its URDF, its collision meshes become convex hulls in the plant,
//! and the plant (rapier) agrees with the model (an independent computation) on every body's
//! pose and on the joint-space inertia.

use invar_model::{Dynamics, Model, ModelOptions};
use invar_plant::{Plant, PlantOptions};
use invar_robot::{ChainSpec, Robot, SerialChain};
use nalgebra::DMatrix;
use sha2::{Digest, Sha256};

/// (URDF under robots/example-robot-data/robots, tool link, SHA-256 of the file as published
/// in example-robot-data 6.0.0; robots/example-robot-data/README.md lists the same).
const ARMS: [(&str, &str, &str); 4] = [
    (
        "panda_description/urdf/panda.urdf",
        "panda_hand",
        "63792d2679f22c4e41cda2c4d9d903644e628970ad0656b9eec8485113941555",
    ),
    (
        "ur_description/urdf/ur5_robot.urdf",
        "tool0",
        "cede880fc2a987ef9dd23bbcda3e0ad1e7b1df8b58d638d100cfbff8ebc806cb",
    ),
    (
        "so_arm_description/urdf/so101.urdf",
        "gripper_frame_link",
        "80dc2c1029838e94687580eab3c1308ce11a0af67fa383362d44564071bf8c34",
    ),
    // Base to the left gripper through the torso: 9 joints, the other 35 movable joints locked.
    (
        "talos_data/robots/talos_full_v2.urdf",
        "gripper_left_base_link",
        "324bbb822227358915ea22d469813834562eb7bd57dd556df90c4c9be5ea3361",
    ),
];

fn path(urdf: &str) -> String {
    format!(
        "{}/../../robots/example-robot-data/robots/{urdf}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn arm(urdf: &str, tool: &str) -> (Robot, SerialChain) {
    let robot = Robot::from_urdf_file(path(urdf)).unwrap();
    let chain = robot
        .chain(&ChainSpec {
            tool: Some(tool.into()),
            ..ChainSpec::default()
        })
        .unwrap();
    (robot, chain)
}

/// Deterministic joint positions within the limits (a fixed linear congruential sequence).
fn states(robot: &Robot, chain: &SerialChain, count: usize) -> Vec<Vec<f64>> {
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| {
            chain
                .joints
                .iter()
                .map(|&j| {
                    let l = &robot.joints[j].limits;
                    let (lo, hi) = (l.lower.max(-3.0), l.upper.min(3.0));
                    lo + (hi - lo) * next()
                })
                .collect()
        })
        .collect()
}

#[test]
fn the_vendored_urdfs_are_the_published_files() {
    for (urdf, _, sha) in ARMS {
        let bytes = std::fs::read(path(urdf)).unwrap();
        let digest: String = Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(digest, sha, "{urdf} differs from the published file");
    }
}

#[test]
fn plant_and_model_agree_on_every_arm() {
    for (urdf, tool, _) in ARMS {
        let (robot, chain) = arm(urdf, tool);
        let n = chain.dof();
        let options = PlantOptions {
            damping: Some(vec![0.0; n]),
            friction: Some(vec![0.0; n]),
            joint_limits: false,
            ..PlantOptions::default()
        };
        // Collision meshes (STL) are read and turned into convex hulls here.
        let mut plant = Plant::from_chain(&robot, &chain, &options).unwrap();
        let model = Model::from_chain(
            &robot,
            &chain,
            &ModelOptions {
                damping_scale: 0.0,
                ..ModelOptions::default()
            },
        )
        .unwrap();
        let (mut worst_pose, mut worst_m) = (0.0f64, 0.0f64);
        for q in states(&robot, &chain, 20) {
            let qd = vec![0.0; n];
            plant.set_state(&q, &qd).unwrap();
            let mut d = Dynamics::default();
            model.evaluate(&q, &qd, &mut d);
            for b in 0..=n {
                let (pp, mp) = (plant.body_pose(b), d.body_pose(b));
                worst_pose = worst_pose
                    .max((pp.translation.vector - mp.translation.vector).norm())
                    .max(pp.rotation.angle_to(&mp.rotation));
            }
            worst_pose = worst_pose.max((plant.tool_position() - d.position).norm());
            plant.set_torques(&vec![0.0; n]);
            plant.step();
            let m_rapier = DMatrix::from_row_slice(n, n, &plant.inverse_augmented_mass().expect("a pipeline step"))
                .try_inverse()
                .unwrap();
            let scale = d.mass_matrix.view((0, 0), (n, n)).amax();
            for i in 0..n {
                for j in 0..n {
                    worst_m = worst_m.max((m_rapier[(i, j)] - d.mass_matrix[(i, j)]).abs() / scale);
                }
            }
        }
        eprintln!("{urdf}: {n} DoF, poses within {worst_pose:.1e}, M within {worst_m:.1e} relative");
        // Measured: poses within 2e-15 m (rad), M within 5e-15 relative, on all four (release; the
        // Talos 8.9e-16 and 3.5e-15 through its torso).
        assert!(worst_pose < 1e-12, "{urdf}: poses differ by {worst_pose}");
        assert!(worst_m < 1e-12, "{urdf}: M differs by {worst_m} relative");
    }
}
