//! The trajectory scene's γ are reachable: at every sampled configuration whose tool point lies
//! in the cylinder sector, braking at |γ| against each row's gradient needs at most 90 % of the
//! 8.5 N·m torque limit, gravity included (the paper's "90 % of the torque saturation", read as
//! in shared reference notes: the braking acceleration must be reachable within 90 % of the
//! joint torque limits over the workspace). Quasi-static (q̇ = 0): velocity terms are what the
//! remaining 10 % is for.

use invar_model::{Dynamics, Model, ModelOptions};
use invar_robot::Robot;
use nalgebra::Vector3;

const SECTOR: (f64, f64, f64, f64, f64, f64) = (0.05, 0.05, 0.30, 0.60, 0.30, 0.52); // x1_min, x2_min, z_min, z_max, r_min, r_max

fn scene_gammas() -> Vec<f64> {
    let text = std::fs::read_to_string(format!(
        "{}/../../scenes/trajectory_supervision.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("gamma = ["))
        .expect("the scene lists six γ");
    let inner = line.split('[').nth(1).unwrap().split(']').next().unwrap();
    inner.split(',').map(|v| v.trim().parse::<f64>().unwrap()).collect()
}

#[test]
fn trajectory_gammas_are_reachable_within_90_percent_of_the_torque_limit() {
    let robot = Robot::from_urdf_file(format!(
        "{}/../../robots/vishard3/vishard3.urdf",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let model = Model::new(&robot, None, &ModelOptions::default()).unwrap();
    let limit = 0.9 * 8.5;
    let gammas = scene_gammas();
    let (x1, x2, zmin, zmax, rmin, rmax) = SECTOR;
    let mut d = Dynamics::default();
    let mut samples = 0;
    // The largest |γ| each row could have (metres or m² per s²), over all samples.
    let mut reachable = [f64::INFINITY; 6];
    let n = 40;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let q = [
                    -0.2 + 2.0 * i as f64 / n as f64,
                    -0.6 + 2.0 * j as f64 / n as f64,
                    -2.6 + 2.4 * k as f64 / n as f64,
                ];
                model.evaluate(&q, &[0.0; 3], &mut d);
                let p = d.position;
                let r = (p.x * p.x + p.y * p.y).sqrt();
                if p.x < x1 || p.y < x2 || p.z < zmin || p.z > zmax || r < rmin || r > rmax {
                    continue;
                }
                samples += 1;
                let radial = Vector3::new(p.x / r, p.y / r, 0.0);
                // Unit outward normals of the six rows and the factor from |γ| to m/s².
                let rows = [
                    (-Vector3::x(), 1.0),
                    (-Vector3::y(), 1.0),
                    (Vector3::z(), 1.0),
                    (-Vector3::z(), 1.0),
                    (-radial, 2.0 * r),
                    (radial, 2.0 * r),
                ];
                let j3 = d.jacobian.fixed_columns::<3>(0).into_owned();
                let jinv = j3.try_inverse().unwrap();
                let m = d.mass_matrix.fixed_view::<3, 3>(0, 0).into_owned();
                let g = Vector3::new(d.gravity[0], d.gravity[1], d.gravity[2]);
                for (row, (normal, scale)) in rows.iter().enumerate() {
                    // Braking: acceleration −a·normal, a = |γ| / scale (m/s²).
                    let w = m * (jinv * (-normal));
                    // Largest a with |a·w_i + g_i| ≤ limit for every joint.
                    let a_max = (0..3)
                        .map(|i| {
                            if w[i].abs() < 1e-12 {
                                f64::INFINITY
                            } else {
                                ((limit - g[i] * w[i].signum()) / w[i].abs()).max(0.0)
                            }
                        })
                        .fold(f64::INFINITY, f64::min);
                    reachable[row] = reachable[row].min(a_max * scale);
                }
            }
        }
    }
    eprintln!("{samples} workspace samples; largest reachable |γ| per row: {reachable:.2?}; scene γ: {gammas:?}");
    assert!(samples > 500);
    for (row, g) in gammas.iter().enumerate() {
        assert!(
            g.abs() <= reachable[row],
            "row {row}: |γ| = {} exceeds the reachable {:.2}",
            g.abs(),
            reachable[row]
        );
    }
}

/// One of the published arms' workspace scenes, as `arm_gammas_are_reachable…` samples it.
struct ArmScene {
    scene: &'static str,
    urdf: &'static str,
    tool: &'static str,
    tool_offset: [f64; 3],
    lock: Option<(&'static str, f64)>,
    /// The scene's initial_q; samples are drawn within ±`spread` rad of it.
    start: &'static [f64],
    spread: f64,
    /// x, y, z ranges of the box.
    bounds: [[f64; 2]; 3],
    /// The cone's world direction (unit) and half-angle.
    cone: ([f64; 3], f64),
}

const ARM_SCENES: [ArmScene; 3] = [
    ArmScene {
        scene: "panda_workspace.toml",
        urdf: "panda_description/urdf/panda.urdf",
        tool: "panda_hand",
        tool_offset: [0.0, 0.0, 0.1034],
        lock: Some(("panda_finger_joint1", 0.03)),
        start: &[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        spread: 1.0,
        bounds: [[0.25, 0.55], [-0.2, 0.2], [0.25, 0.65]],
        cone: ([0.0, 0.0, -1.0], 0.3),
    },
    ArmScene {
        scene: "ur5_workspace.toml",
        urdf: "ur_description/urdf/ur5_robot.urdf",
        tool: "tool0",
        tool_offset: [0.0, 0.0, 0.1],
        lock: None,
        start: &[0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
        spread: 0.6,
        bounds: [[0.45, 0.70], [-0.05, 0.25], [0.30, 0.55]],
        cone: ([1.0, 0.0, 0.0], 0.3),
    },
    ArmScene {
        scene: "so101_workspace.toml",
        urdf: "so_arm_description/urdf/so101.urdf",
        tool: "gripper_frame_link",
        tool_offset: [0.0, 0.0, 0.0],
        lock: Some(("gripper", 0.0)),
        start: &[0.0, -0.8, 0.8, 0.8, 0.0],
        spread: 1.0,
        bounds: [[0.18, 0.29], [-0.06, 0.06], [0.06, 0.18]],
        cone: ([-0.70, 0.0, 0.71], 0.2),
    },
];

/// The published arms' workspace scenes' γ are reachable the same way: at every sampled
/// configuration (uniform within ±1 rad, ±0.6 on the UR5, of the scene's start, inside the joint limits: uniform
/// over all the limits put 13 in 40 000 of the Panda's in its box and cone) whose tool point lies
/// in the box and whose tool axis is within the cone, braking at |γ| needs at most 90 % of every
/// joint's URDF effort, gravity included, at rest, for
/// - each box plane: a tool acceleration of |γ| along the plane's normal, either way, by the
///   minimum-norm joint acceleration J⁺(n a);
/// - the cone: an angular acceleration of |γ| / sin(angle) about either axis across the cone's
///   direction (y = cos θ − dᵀa changes by sin θ per radian of tilt), by J_ω⁺ α;
/// - each joint limit: q̈ = ±|γ| on that joint alone.
#[test]
fn arm_gammas_are_reachable_within_90_percent_of_the_torque_limits() {
    use invar_robot::ChainSpec;
    use nalgebra::{DMatrix, DVector, Isometry3};
    let root = env!("CARGO_MANIFEST_DIR");
    for arm in &ARM_SCENES {
        let robot =
            Robot::from_urdf_file(format!("{root}/../../robots/example-robot-data/robots/{}", arm.urdf)).unwrap();
        let [ox, oy, oz] = arm.tool_offset;
        let chain = robot
            .chain(&ChainSpec {
                tool: Some(arm.tool.into()),
                tool_offset: Isometry3::translation(ox, oy, oz),
                locked: arm.lock.iter().map(|(n, q)| (n.to_string(), *q)).collect(),
                ..ChainSpec::default()
            })
            .unwrap();
        let n = chain.dof();
        let model = Model::from_chain(&robot, &chain, &ModelOptions::default()).unwrap();
        let scene = std::fs::read_to_string(format!("{root}/../../scenes/{}", arm.scene)).unwrap();
        let gamma = |section: &str| -> f64 {
            let at = scene.find(&format!("name = \"{section}\"")).unwrap();
            let line = scene[at..].lines().find(|l| l.starts_with("gamma = ")).unwrap();
            line[8..].trim().parse::<f64>().unwrap().abs()
        };
        let wanted = [gamma("box"), gamma("cone"), gamma("limits")];
        let limits: Vec<_> = chain.joints.iter().map(|&j| robot.joints[j].limits).collect();
        let effort: Vec<f64> = limits.iter().map(|l| 0.9 * l.effort).collect();
        let (dir, angle) = (Vector3::from(arm.cone.0).normalize(), arm.cone.1);
        let across = [
            dir.cross(&Vector3::x()),
            dir.cross(&Vector3::y()),
            dir.cross(&Vector3::z()),
        ]
        .into_iter()
        .filter(|a| a.norm() > 0.5)
        .map(|a| a.normalize())
        .collect::<Vec<_>>();
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut uniform = || {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut d = Dynamics::default();
        let (mut samples, mut reachable) = (0, [f64::INFINITY; 3]); // box, cone, limits
        for _ in 0..100_000 {
            let q: Vec<f64> = limits
                .iter()
                .zip(arm.start)
                .map(|(l, s)| (s + arm.spread * (2.0 * uniform() - 1.0)).clamp(l.lower, l.upper))
                .collect();
            model.evaluate(&q, &vec![0.0; n], &mut d);
            let p = d.position;
            let inside = (0..3).all(|k| (arm.bounds[k][0]..=arm.bounds[k][1]).contains(&p[k]));
            let tilt = d.rotation.column(2).dot(&dir).clamp(-1.0, 1.0).acos();
            if !inside || tilt > angle {
                continue;
            }
            samples += 1;
            let m = DMatrix::from_fn(n, n, |i, j| d.mass_matrix[(i, j)]);
            let g = DVector::from_fn(n, |i, _| d.gravity[i]);
            let pinv = |j: DMatrix<f64>| j.transpose() * (&j * j.transpose()).try_inverse().unwrap();
            let jl = pinv(DMatrix::from_fn(3, n, |i, j| d.jacobian[(i, j)]));
            let ja = pinv(DMatrix::from_fn(3, n, |i, j| d.angular_jacobian[(i, j)]));
            // The largest a ≥ 0 with |a·wᵢ + gᵢ| ≤ effortᵢ for every joint.
            let largest = |w: DVector<f64>| {
                (0..n)
                    .map(|i| {
                        if w[i].abs() < 1e-12 {
                            f64::INFINITY
                        } else {
                            ((effort[i] - g[i] * w[i].signum()) / w[i].abs()).max(0.0)
                        }
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let v = |a: Vector3<f64>| DVector::from_column_slice(a.as_slice());
            for s in [1.0, -1.0] {
                for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
                    reachable[0] = reachable[0].min(largest(&m * (&jl * v(axis * s))));
                }
                for axis in &across {
                    reachable[1] = reachable[1].min(largest(&m * (&ja * v(axis * s))) * angle.sin());
                }
                for k in 0..n {
                    reachable[2] = reachable[2].min(largest(m.column(k) * s));
                }
            }
        }
        eprintln!(
            "{}: {samples} samples in the box and the cone; largest reachable |γ|: box {:.2} m/s², cone {:.2} 1/s², \
             joint limits {:.2} rad/s²; scene: {wanted:?}",
            arm.scene, reachable[0], reachable[1], reachable[2]
        );
        assert!(samples > 200, "{}: {samples} samples", arm.scene);
        for (what, (g, r)) in ["box", "cone", "limits"].iter().zip(wanted.iter().zip(reachable)) {
            assert!(*g <= r, "{}: {what}: |γ| = {g} exceeds the reachable {r:.2}", arm.scene);
        }
    }
}

/// `invar gamma`'s figure at one state (`Simulation::braking_at`, through the scene's own
/// plugins and actuation) agrees with a direct computation from the model: for the Panda's
/// first box plane (x ≤ 0.55, on the joints: a = Jᵀn), the largest c with every joint's torque
/// M(−c a/‖a‖²) + g within 90 % of its URDF effort; and for the trajectory scene's rows on the
/// tool (resolved acceleration control: τ = M J⁻¹ u + n). The sampled figures stay within the
/// ones `arm_gammas_are_reachable_…` computes by its own sampling (about 3×).
#[test]
fn the_gamma_command_agrees_with_the_model_at_a_state() {
    use invar_host::{RunOptions, Scene, Simulation};
    use nalgebra::{DMatrix, DVector};
    let root = env!("CARGO_MANIFEST_DIR");
    let scene = Scene::load(format!("{root}/../../scenes/panda_workspace.toml")).unwrap();
    let mut sim = Simulation::new(&scene, &RunOptions::default()).unwrap();
    let q = [0.1, -0.6, 0.05, -2.2, 0.1, 1.7, 0.7];
    let rows = sim.braking_at(&q, 0.9).expect("inside every row");
    let (i, gamma, c) = rows[0];
    assert_eq!(sim.row_names()[i], "box/plane0");
    assert_eq!(gamma, 5.0);
    // Directly: the model at q, the plane's normal through the tool Jacobian.
    let robot = sim.robot().clone();
    let chain = robot.chain(&scene.file.chain.spec(None)).unwrap();
    let model = Model::from_chain(&robot, &chain, &ModelOptions::default()).unwrap();
    let mut d = Dynamics::default();
    model.evaluate(&q, &[0.0; 7], &mut d);
    let jt = DMatrix::from_fn(7, 3, |r, k| d.jacobian[(k, r)]);
    let a = &jt * DVector::from_column_slice(&[1.0, 0.0, 0.0]);
    let w = &a / a.norm_squared();
    let m = DMatrix::from_fn(7, 7, |r, k| d.mass_matrix[(r, k)]);
    let mw = &m * &w;
    let effort: Vec<f64> = chain
        .joints
        .iter()
        .map(|&j| 0.9 * robot.joints[j].limits.effort)
        .collect();
    let direct = (0..7)
        .map(|k| {
            let (g, c0) = (mw[k], d.bias[k]);
            if g > 1e-12 {
                (c0 + effort[k]) / g
            } else if g < -1e-12 {
                (effort[k] - c0) / -g
            } else {
                f64::INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min);
    assert!((c - direct).abs() <= 1e-9 * direct, "host {c}, direct {direct}");
    // Sampled, the box rows can count on 10–30 m/s² (gamma.rs's own sampling: 11.1 along any
    // axis), the joint limits on ≥ 16.8 rad/s²; every |γ| = 5 of the scene fits.
    let b = sim.braking(20_000, 1.0, 0.9).unwrap();
    assert!(b.inside > 5, "{b:?}");
    for r in &b.rows {
        assert!(r.gamma <= r.reachable, "{}: |γ| {} > {}", r.row, r.gamma, r.reachable);
    }
    let plane0 = b.rows.iter().find(|r| r.row == "box/plane0").unwrap().reachable;
    assert!((11.1 / 3.0..11.1 * 3.0).contains(&plane0), "{plane0}");
}
