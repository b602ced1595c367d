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

/// The Panda's "ready" pose, the scene's initial_q.
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// The Panda scene's γ (`scenes/panda_workspace.toml`) are reachable the same way: at every
/// sampled configuration (uniform within ±1 rad of the ready pose, inside the joint limits:
/// uniform over all the limits puts 13 in 40 000 in the box and the cone) whose tool centre point lies in the
/// box and whose hand is within the cone, braking at |γ| needs at most 90 % of every joint's
/// URDF effort, gravity included, at rest, for
/// - each box plane: a tool acceleration of |γ| along the plane's inward normal, by the
///   minimum-norm joint acceleration J⁺(−n a);
/// - the cone: an angular acceleration of |γ| / sin(angle) about each horizontal world axis
///   (y = cos θ − dᵀa changes by sin θ per radian of tilt), by J_ω⁺ α;
/// - each joint limit: q̈ = ±|γ| on that joint alone.
#[test]
fn panda_gammas_are_reachable_within_90_percent_of_the_torque_limits() {
    use invar_robot::ChainSpec;
    use nalgebra::{Isometry3, SMatrix};
    let root = env!("CARGO_MANIFEST_DIR");
    let robot = Robot::from_urdf_file(format!(
        "{root}/../../robots/example-robot-data/robots/panda_description/urdf/panda.urdf"
    ))
    .unwrap();
    let chain = robot
        .chain(&ChainSpec {
            tool: Some("panda_hand".into()),
            tool_offset: Isometry3::translation(0.0, 0.0, 0.1034),
            locked: vec![("panda_finger_joint1".into(), 0.03)],
            ..ChainSpec::default()
        })
        .unwrap();
    let model = Model::from_chain(&robot, &chain, &ModelOptions::default()).unwrap();
    let scene = std::fs::read_to_string(format!("{root}/../../scenes/panda_workspace.toml")).unwrap();
    let gamma = |section: &str| -> f64 {
        let at = scene.find(&format!("name = \"{section}\"")).unwrap();
        let line = scene[at..].lines().find(|l| l.starts_with("gamma = ")).unwrap();
        line[8..].trim().parse().unwrap()
    };
    let (g_box, g_cone, g_limits) = (gamma("box").abs(), gamma("cone").abs(), gamma("limits").abs());
    let limits: Vec<_> = chain.joints.iter().map(|&j| robot.joints[j].limits).collect();
    let effort: Vec<f64> = limits.iter().map(|l| 0.9 * l.effort).collect();
    let (angle, n) = (0.3f64, 7);
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut uniform = || {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut d = Dynamics::default();
    let (mut samples, mut reachable) = (0, [f64::INFINITY; 3]); // box, cone, limits
    // The largest a with |a·wᵢ + gᵢ| ≤ effortᵢ for every joint.
    let largest = |w: &SMatrix<f64, 7, 1>, g: &SMatrix<f64, 7, 1>| {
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
    for _ in 0..100_000 {
        let q: Vec<f64> = limits
            .iter()
            .zip(READY)
            .map(|(l, r)| (r + 2.0 * uniform() - 1.0).clamp(l.lower, l.upper))
            .collect();
        model.evaluate(&q, &[0.0; 7], &mut d);
        let p = d.position;
        let tilt = (-d.rotation.column(2).z).clamp(-1.0, 1.0).acos();
        if !(0.25..=0.55).contains(&p.x) || p.y.abs() > 0.2 || !(0.25..=0.65).contains(&p.z) || tilt > angle {
            continue;
        }
        samples += 1;
        let m = d.mass_matrix.fixed_view::<7, 7>(0, 0).into_owned();
        let g = d.gravity.fixed_rows::<7>(0).into_owned();
        let pinv = |j: SMatrix<f64, 3, 7>| j.transpose() * (j * j.transpose()).try_inverse().unwrap();
        let jl = pinv(d.jacobian.fixed_columns::<7>(0).into_owned());
        let ja = pinv(d.angular_jacobian.fixed_columns::<7>(0).into_owned());
        for normal in [Vector3::x(), Vector3::y(), Vector3::z()] {
            for s in [1.0, -1.0] {
                reachable[0] = reachable[0].min(largest(&(m * (jl * (normal * s))), &g));
                if normal.z == 0.0 {
                    let a = largest(&(m * (ja * (normal * s))), &g);
                    reachable[1] = reachable[1].min(a * angle.sin());
                }
            }
        }
        for k in 0..n {
            for s in [1.0, -1.0] {
                reachable[2] = reachable[2].min(largest(&(m.column(k) * s), &g));
            }
        }
    }
    eprintln!(
        "{samples} Panda samples in the box and the cone; largest reachable |γ|: box {:.2} m/s², cone {:.2} 1/s², \
         joint limits {:.2} rad/s²; scene: {g_box}, {g_cone}, {g_limits}",
        reachable[0], reachable[1], reachable[2]
    );
    assert!(samples > 200, "{samples} samples");
    for (what, g, r) in [
        ("box", g_box, reachable[0]),
        ("cone", g_cone, reachable[1]),
        ("limits", g_limits, reachable[2]),
    ] {
        assert!(g <= r, "{what}: |γ| = {g} exceeds the reachable {r:.2}");
    }
}
