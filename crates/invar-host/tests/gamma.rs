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
