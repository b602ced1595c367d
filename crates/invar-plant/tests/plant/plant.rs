//! Plant acceptance: rapier agrees with the independent model (kinematics, M, q̈), conserves
//! energy, and a resolved-acceleration loop with the exact model holds and tracks.

use invar_model::rac::{RacOptions, RacOutput, resolve};
use invar_model::{Dynamics, Model, ModelOptions};
use invar_plant::{Plant, PlantOptions};
use invar_robot::Robot;
use nalgebra::{DMatrix, Vector3};

fn robot() -> Robot {
    Robot::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/vishard3/vishard3.urdf"
    ))
    .unwrap()
}

/// A frictionless, undamped plant and the matching model.
fn ideal(dt: f64, armature: Vec<f64>) -> (Plant, Model) {
    let robot = robot();
    let plant = Plant::new(
        &robot,
        None,
        &PlantOptions {
            dt,
            damping: Some(vec![0.0; 3]),
            friction: Some(vec![0.0; 3]),
            armature: armature.clone(),
            joint_limits: false,
            ..PlantOptions::default()
        },
    )
    .unwrap();
    let model = Model::new(
        &robot,
        None,
        &ModelOptions {
            armature,
            damping_scale: 0.0,
            ..ModelOptions::default()
        },
    )
    .unwrap();
    (plant, model)
}

const STATES: [([f64; 3], [f64; 3]); 4] = [
    ([0.0, 0.3, -0.8], [0.0, 0.0, 0.0]),
    ([0.7, -0.4, 1.2], [0.3, -0.2, 0.4]),
    ([-1.5, 1.0, -2.0], [-0.5, 0.4, 0.1]),
    ([2.0, 0.2, 0.5], [0.2, 0.5, -0.6]),
];

#[test]
fn kinematics_match_model() {
    let (mut plant, model) = ideal(0.0005, vec![]);
    for (q, qd) in STATES {
        plant.set_state(&q, &qd).unwrap();
        let mut d = Dynamics::default();
        model.evaluate(&q, &qd, &mut d);
        assert!(
            (plant.tool_position() - d.position).norm() < 1e-12,
            "tool {:?} vs model {:?}",
            plant.tool_position(),
            d.position
        );
        let tool = plant.tool_pose();
        assert!((tool.translation.vector - d.position).norm() < 1e-12);
        assert!(tool.rotation.angle_to(&d.body_pose(3).rotation) < 1e-12);
        for b in 0..=3 {
            let (pp, mp) = (plant.body_pose(b), d.body_pose(b));
            assert!((pp.translation.vector - mp.translation.vector).norm() < 1e-12);
            assert!(pp.rotation.angle_to(&mp.rotation) < 1e-12);
        }
    }
}

#[test]
fn mass_matrix_matches_rapier() {
    let armature = vec![0.01, 0.02, 0.005];
    let (mut plant, model) = ideal(0.0005, armature.clone());
    for (q, qd) in STATES {
        plant.set_state(&q, &qd).unwrap();
        plant.set_torques(&[0.0; 3]);
        plant.step();
        let inv = DMatrix::from_row_slice(3, 3, &plant.inverse_augmented_mass().expect("a pipeline step"));
        // rapier's augmented mass is M + armature + dt·damping; damping is zero here.
        let m_rapier = inv.try_inverse().unwrap();
        let mut d = Dynamics::default();
        model.evaluate(&q, &qd, &mut d);
        let scale = d.mass_matrix.amax();
        for i in 0..3 {
            for j in 0..3 {
                let e = (m_rapier[(i, j)] - d.mass_matrix[(i, j)]).abs() / scale;
                assert!(
                    e < 1e-6,
                    "M[{i},{j}]: rapier {} model {} (rel {e:.2e})",
                    m_rapier[(i, j)],
                    d.mass_matrix[(i, j)]
                );
            }
        }
    }
}

/// Largest relative q̈ error of rapier against M⁻¹(τ − n) over the moving test states.
fn acceleration_error(dt: f64, states: &[([f64; 3], [f64; 3])]) -> f64 {
    let (mut plant, model) = ideal(dt, vec![]);
    let mut worst: f64 = 0.0;
    for &(q, qd) in states {
        let tau = [1.5, -2.0, 0.7];
        plant.set_state(&q, &qd).unwrap();
        plant.set_torques(&tau);
        plant.step();
        let mut d = Dynamics::default();
        model.evaluate(&q, &qd, &mut d);
        let m = d.mass_matrix.fixed_view::<3, 3>(0, 0).into_owned();
        let rhs = Vector3::new(tau[0] - d.bias[0], tau[1] - d.bias[1], tau[2] - d.bias[2]);
        let qdd = m.lu().solve(&rhs).unwrap();
        let scale = qdd.amax();
        for k in 0..3 {
            worst = worst.max((plant.qdd()[k] - qdd[k]).abs() / scale);
        }
    }
    worst
}

#[test]
fn acceleration_matches_forward_dynamics() {
    // At rest rapier's q̈ is M⁻¹(τ − n) to rounding, at the working rate.
    let rest: Vec<_> = STATES.iter().map(|&(q, _)| (q, [0.0; 3])).collect();
    let at_rest = acceleration_error(0.0005, &rest);
    assert!(at_rest < 1e-9, "q̈ error at rest {at_rest}");
    // Moving, rapier treats Coriolis and gyroscopic terms semi-implicitly (dt·C in its augmented
    // mass), so its one-step q̈ differs by O(dt·|q̇|): 7e-4 at 2 kHz for |q̇| ≤ 0.6 rad/s.
    let coarse = acceleration_error(0.0005, &STATES);
    let fine = acceleration_error(0.00005, &STATES);
    eprintln!(
        "q̈ relative error: {at_rest:.1e} at rest; moving {coarse:.2e} at dt = 0.5 ms, {fine:.2e} at dt = 0.05 ms"
    );
    assert!(fine < 1e-4, "q̈ error {fine} at dt = 0.05 ms");
    assert!(coarse < 1e-3, "q̈ error {coarse} at dt = 0.5 ms");
    // First order in dt: the discrepancy is the integrator's, not a model error.
    let ratio = coarse / fine;
    assert!((8.0..12.0).contains(&ratio), "error ratio {ratio} for a 10× smaller dt");
}

fn energy(plant: &Plant, model: &Model, robot: &Robot) -> f64 {
    let mut d = Dynamics::default();
    model.evaluate(plant.q(), plant.qd(), &mut d);
    let qd = Vector3::from_column_slice(plant.qd());
    let m = d.mass_matrix.fixed_view::<3, 3>(0, 0).into_owned();
    let kinetic = 0.5 * qd.dot(&(m * qd));
    let chain = robot.serial_chain(None).unwrap();
    let g = Vector3::new(0.0, 0.0, -9.81);
    let potential: f64 = (1..=3)
        .map(|b| {
            let i = chain.body_inertial(robot, b, |_| 1.0).unwrap();
            let c = plant.body_pose(b) * nalgebra::Point3::from(i.com);
            -i.mass * g.dot(&c.coords)
        })
        .sum();
    kinetic + potential
}

#[test]
fn free_swing_conserves_energy() {
    let robot = robot();
    let (mut plant, model) = ideal(0.0005, vec![]);
    plant.set_state(&[0.3, 0.9, -0.4], &[0.0; 3]).unwrap();
    let e0 = energy(&plant, &model, &robot);
    let mut drift: f64 = 0.0;
    let mut swing: f64 = 0.0;
    for _ in 0..10_000 {
        plant.step();
        drift = drift.max((energy(&plant, &model, &robot) - e0).abs());
        swing = swing.max(plant.qd().iter().map(|v| v.abs()).fold(0.0, f64::max));
    }
    // The arm must really swing (several rad/s) for the figure to mean anything.
    assert!(swing > 3.0, "peak joint speed {swing}");
    // Documented figure (crates/invar-plant/README.md): max |ΔE| over 5 s at 2 kHz, 1 iteration.
    eprintln!("energy drift over 5 s: {drift:.3e} J (E0 = {e0:.3} J)");
    assert!(drift < 0.3, "energy drift {drift} J");
}

fn closed_loop(
    target: impl Fn(f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>),
    seconds: f64,
    q0: [f64; 3],
) -> Vec<f64> {
    let robot = robot();
    let plant_options = PlantOptions {
        friction: Some(vec![0.0; 3]),
        ..PlantOptions::default()
    };
    let mut plant = Plant::new(&robot, None, &plant_options).unwrap();
    let model = Model::new(&robot, None, &ModelOptions::default()).unwrap();
    plant.set_state(&q0, &[0.0; 3]).unwrap();
    let options = RacOptions {
        torque_limits: [11.0; invar_model::MAX_DOF],
        ..RacOptions::default()
    };
    let (kp, kd) = (200.0, 2.0 * 200f64.sqrt());
    let mut d = Dynamics::default();
    let mut out = RacOutput::default();
    let mut errors = Vec::new();
    let steps = (seconds / plant.dt()).round() as usize;
    for i in 0..steps {
        let t = i as f64 * plant.dt();
        model.evaluate(plant.q(), plant.qd(), &mut d);
        let (xd, vd, ad) = target(t);
        errors.push((xd - d.position).norm());
        let u = (xd - d.position) * kp + (vd - d.velocity) * kd + ad;
        resolve(&model, &d, plant.qd(), &u, None, &options, &mut out);
        assert!(!out.saturated && !out.singular);
        plant.set_torques(&out.tau[..3]);
        plant.step();
    }
    errors
}

#[test]
fn resolved_acceleration_holds_pose_under_gravity() {
    let q0 = [0.4, 0.5, -1.1];
    let robot = robot();
    let model = Model::new(&robot, None, &ModelOptions::default()).unwrap();
    // Hold a point 2 cm from the start so the loop has to work.
    let hold = model.tool_position(&q0) + Vector3::new(0.01, -0.01, 0.015);
    let errors = closed_loop(|_| (hold, Vector3::zeros(), Vector3::zeros()), 3.0, q0);
    let steady = errors[errors.len() - 200..].iter().cloned().fold(0.0, f64::max);
    eprintln!("steady-state hold error: {steady:.3e} m");
    // Documented (README): 7e-15 m, rounding; bounded at 1e-13 m so that any bias fails.
    assert!(steady <= 1e-13, "steady-state error {steady} m");
}

#[test]
fn resolved_acceleration_tracks_circle() {
    let q0 = [0.4, 0.5, -1.1];
    let robot = robot();
    let model = Model::new(&robot, None, &ModelOptions::default()).unwrap();
    let centre = model.tool_position(&q0) - Vector3::new(0.05, 0.0, 0.0);
    let w = 2.0 * std::f64::consts::PI * 0.5;
    let r = 0.05;
    let circle = move |t: f64| {
        let (s, c) = (w * t).sin_cos();
        (
            centre + Vector3::new(r * c, r * s, 0.0),
            Vector3::new(-r * w * s, r * w * c, 0.0),
            Vector3::new(-r * w * w * c, -r * w * w * s, 0.0),
        )
    };
    let errors = closed_loop(circle, 4.0, q0);
    // RMS after the first second (the start is on the circle, at rest: a short transient).
    let tail = &errors[2000..];
    let rms = (tail.iter().map(|e| e * e).sum::<f64>() / tail.len() as f64).sqrt();
    eprintln!("circle tracking RMS error: {rms:.3e} m");
    // Documented (README): 1.6e-5 m; within 3×.
    assert!(rms <= 4.8e-5, "RMS {rms} m");
}

#[test]
fn bad_options_are_errors() {
    let robot = robot();
    let bad = |o: PlantOptions| {
        Plant::new(&robot, None, &o)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    assert!(
        bad(PlantOptions {
            dt: 0.0,
            ..PlantOptions::default()
        })
        .contains("dt")
    );
    assert!(
        bad(PlantOptions {
            damping: Some(vec![0.1]),
            ..PlantOptions::default()
        })
        .contains("damping")
    );
    assert!(
        bad(PlantOptions {
            armature: vec![0.1, -1.0, 0.0],
            ..PlantOptions::default()
        })
        .contains("armature")
    );
    let mut plant = Plant::new(&robot, None, &PlantOptions::default()).unwrap();
    assert!(plant.set_state(&[0.0, f64::NAN, 0.0], &[0.0; 3]).is_err());
    assert!(plant.set_state(&[0.0; 2], &[0.0; 3]).is_err());
}

#[test]
fn a_restored_state_replays_bit_for_bit() {
    // The URDF's damping, friction and joint limits: everything the solver does.
    let mut plant = Plant::new(&robot(), None, &PlantOptions::default()).unwrap();
    plant.set_state(&[0.7, 0.8, -1.8], &[0.3, -0.2, 0.5]).unwrap();
    let torque = |k: usize| [(k as f64 * 0.01).sin() * 3.0, 2.0, -(k as f64 * 0.013).cos()];
    for k in 0..500 {
        plant.set_torques(&torque(k));
        plant.step();
    }
    let saved = plant.state();
    let run = |plant: &mut Plant| {
        let mut out = Vec::new();
        for k in 500..1500 {
            plant.set_torques(&torque(k));
            plant.step();
            out.push((plant.q().to_vec(), plant.qd().to_vec(), plant.tool_position()));
        }
        out
    };
    let first = run(&mut plant);
    plant.restore(&saved).unwrap();
    assert_eq!(plant.state(), saved);
    let second = run(&mut plant);
    assert!(first == second, "the replay differs");
    // And the run moved: the comparison is not between constants.
    assert!(first[0].0 != first[999].0);
}

/// The torque of the swing below at time `s`.
fn swing_torque(s: f64) -> [f64; 3] {
    [3.0 * (7.0 * s).sin(), 6.0 + 2.0 * (11.0 * s).cos(), -1.5]
}

fn swing_plant(k: usize) -> Plant {
    let mut plant = Plant::new(
        &robot(),
        None,
        &PlantOptions {
            dt: 0.0005 / k as f64,
            friction: Some(vec![0.0; 3]),
            joint_limits: false,
            ..PlantOptions::default()
        },
    )
    .unwrap();
    plant.set_state(&[0.7, 0.8, -1.8], &[0.0; 3]).unwrap();
    plant
}

/// Why the realistic scenes step rapier 10 times per tick. rapier integrates to first order, so
/// the error of one 0.5 ms tick (from the same state, under the same held torque) against 200
/// substeps falls as 1/k. Along 0.4 s of a fast swing from rest (tool speeds up to 1.6 m/s),
/// worst tool-position error of one tick (release build): k = 1: 1.6e-5 m, k = 10: 1.5e-6 m,
/// k = 40: 3.1e-7 m. With k = 1 rapier's own error per tick is as large as the encoder
/// quantisation at the tool (1.6e-5 m) and of the order of the violations the realistic scenes
/// measure; with k = 10 it is a tenth of both, at 4.4 µs per substep.
#[test]
fn substeps_converge_at_first_order() {
    let (dt, ticks) = (0.0005, 800);
    let mut reference = swing_plant(200);
    let mut plants: Vec<(usize, Plant, f64)> = [1, 10, 40].iter().map(|&k| (k, swing_plant(k), 0.0)).collect();
    for t in 0..ticks {
        let tau = swing_torque(t as f64 * dt);
        let start = reference.state();
        reference.set_torques(&tau);
        for _ in 0..200 {
            reference.step();
        }
        for (k, p, worst) in plants.iter_mut() {
            p.restore(&start).unwrap();
            p.set_torques(&tau);
            for _ in 0..*k {
                p.step();
            }
            *worst = worst.max((p.tool_position() - reference.tool_position()).norm());
        }
    }
    let e: Vec<f64> = plants.iter().map(|p| p.2).collect();
    eprintln!(
        "one-tick tool error vs 200 substeps: k=1 {:.2e} m, k=10 {:.2e} m, k=40 {:.2e} m",
        e[0], e[1], e[2]
    );
    // First order: ten times the substeps, about a tenth of the error; and the documented figure
    // for k = 10 within 3×.
    assert!(e[1] < e[0] / 5.0 && e[1] > e[0] / 20.0, "k=1 {}, k=10 {}", e[0], e[1]);
    assert!(e[2] < e[1] / 2.5, "k=10 {}, k=40 {}", e[1], e[2]);
    assert!(e[1] < 3.0 * 1.5e-6 && e[1] > 1.5e-6 / 3.0, "k=10: {}", e[1]);
}
