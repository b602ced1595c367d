//! Model acceptance: RNEA/CRBA agreement, Jacobians against finite differences, g(q) two ways,
//! and M(q) against the independent Σ Jᵀ M J sum, on the shipped ViSHaRD3 and a generic chain.

use invar_model::{Dynamics, MAX_DOF, Model, ModelOptions};
use invar_robot::Robot;
use nalgebra::{SMatrix, Vector3};
use proptest::prelude::*;

fn vishard3() -> Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/vishard3/vishard3.urdf");
    let robot = Robot::from_urdf_file(path).expect("shipped URDF loads");
    let options = ModelOptions {
        armature: vec![0.01, 0.02, 0.03],
        ..ModelOptions::default()
    };
    Model::new(&robot, None, &options).expect("model builds")
}

/// Five joints, one prismatic, tilted origins and full inertia tensors: exercises every branch.
const GENERIC: &str = r#"<robot name="generic">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0.02 0.05" rpy="0.3 0.1 -0.2"/><mass value="1.3"/>
    <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.2 -0.03 0.01" rpy="0 0.4 0"/><mass value="0.9"/>
    <inertia ixx="0.01" ixy="-0.001" ixz="0" iyy="0.015" iyz="0.002" izz="0.012"/></inertial></link>
  <link name="c"><inertial><origin xyz="0.0 0.05 0.1"/><mass value="0.7"/>
    <inertia ixx="0.008" ixy="0" ixz="0.001" iyy="0.006" iyz="0" izz="0.005"/></inertial></link>
  <link name="d"><inertial><origin xyz="0.05 0 0"/><mass value="0.4"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial></link>
  <link name="e"><inertial><origin xyz="0.02 0.01 -0.03"/><mass value="0.3"/>
    <inertia ixx="0.001" ixy="0.0002" ixz="0" iyy="0.0012" iyz="0" izz="0.0009"/></inertial></link>
  <link name="tip"><inertial><mass value="0.2"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
  <joint name="j1" type="revolute"><origin xyz="0 0 0.3" rpy="0.1 0 0.2"/><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <joint name="j2" type="revolute"><origin xyz="0.1 0 0.1" rpy="1.2 -0.3 0.5"/><parent link="a"/><child link="b"/>
    <axis xyz="0.3 -1 0.2"/><limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <joint name="j3" type="prismatic"><origin xyz="0.3 0.05 0" rpy="0 0.2 0"/><parent link="b"/><child link="c"/>
    <axis xyz="1 0.2 0"/><limit lower="-0.2" upper="0.2" effort="50" velocity="1"/></joint>
  <joint name="j4" type="continuous"><origin xyz="0 0.1 0.2" rpy="-0.4 0 0.1"/><parent link="c"/><child link="d"/>
    <axis xyz="0 1 0"/></joint>
  <joint name="j5" type="revolute"><origin xyz="0.1 0 0" rpy="0 0 0.7"/><parent link="d"/><child link="e"/>
    <axis xyz="1 0 1"/><limit lower="-2" upper="2" effort="10" velocity="5"/></joint>
  <joint name="tipj" type="fixed"><origin xyz="0.05 0.02 0.03" rpy="0.2 0.3 0.4"/><parent link="e"/><child link="tip"/></joint>
</robot>"#;

fn generic() -> Model {
    let robot = Robot::from_urdf_str(GENERIC, None).expect("generic URDF loads");
    let options = ModelOptions {
        armature: vec![0.0, 0.01, 0.5, 0.0, 0.02],
        ..ModelOptions::default()
    };
    Model::new(&robot, None, &options).expect("model builds")
}

fn rel_err(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-300)
}

fn state(n: usize) -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>)> {
    (
        proptest::collection::vec(-2.5..2.5f64, n),
        proptest::collection::vec(-3.0..3.0f64, n),
        proptest::collection::vec(-20.0..20.0f64, n),
    )
}

fn check_rnea_crba(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let n = model.dof();
    let mut d = Dynamics::default();
    model.evaluate(q, qd, &mut d);
    let mut tau = [0.0; MAX_DOF];
    model.inverse_dynamics(q, qd, qdd, &mut tau);
    let scale = tau[..n].iter().fold(0.0f64, |m, t| m.max(t.abs())).max(1.0);
    for i in 0..n {
        let mut pred = d.bias[i];
        for j in 0..n {
            pred += d.mass_matrix[(i, j)] * qdd[j];
        }
        assert!(
            rel_err(pred, tau[i], scale) < 1e-10,
            "joint {i}: M q̈ + n = {pred}, RNEA = {}",
            tau[i]
        );
    }
    // Symmetric positive definite.
    let m = d.mass_matrix.view((0, 0), (n, n)).into_owned();
    assert!((m.clone() - m.transpose()).amax() < 1e-14 * m.amax());
    assert!(m.cholesky().is_some(), "M must be positive definite");
}

fn check_gravity(model: &Model, q: &[f64]) {
    let n = model.dof();
    let zeros = [0.0; MAX_DOF];
    let mut d = Dynamics::default();
    model.evaluate(q, &zeros[..n], &mut d);
    let mut tau = [0.0; MAX_DOF];
    model.inverse_dynamics(q, &zeros[..n], &zeros[..n], &mut tau);
    for i in 0..n {
        assert!(
            rel_err(d.gravity[i], tau[i], 1.0) < 1e-12,
            "g[{i}] = {} vs RNEA {}",
            d.gravity[i],
            tau[i]
        );
        assert!(rel_err(d.bias[i], tau[i], 1.0) < 1e-12);
    }
}

fn check_jacobians(model: &Model, q: &[f64], qd: &[f64]) {
    let n = model.dof();
    let mut d = Dynamics::default();
    model.evaluate(q, qd, &mut d);
    let h = 1e-6;
    let mut qp = q.to_vec();
    let jscale = d.jacobian.amax().max(1e-3);
    for k in 0..n {
        qp[k] = q[k] + h;
        let xp = model.tool_position(&qp);
        qp[k] = q[k] - h;
        let xm = model.tool_position(&qp);
        qp[k] = q[k];
        let col = (xp - xm) / (2.0 * h);
        for r in 0..3 {
            assert!(
                rel_err(col[r], d.jacobian[(r, k)], jscale) < 1e-6,
                "J[{r},{k}] = {} vs FD {}",
                d.jacobian[(r, k)],
                col[r]
            );
        }
    }
    // J̇q̇ = d/dt (J(q(t)) q̇) with q(t) = q + t q̇, by central differences in t.
    let jqd = |t: f64| {
        let qt: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + t * b).collect();
        let mut dt = Dynamics::default();
        model.evaluate(&qt, qd, &mut dt);
        dt.velocity
    };
    let h = 1e-5;
    let fd: Vector3<f64> = (jqd(h) - jqd(-h)) / (2.0 * h);
    let scale = fd.amax().max(d.jdot_qdot.amax()).max(1e-2);
    for r in 0..3 {
        assert!(
            rel_err(fd[r], d.jdot_qdot[r], scale) < 1e-6,
            "J̇q̇[{r}] = {} vs FD {}",
            d.jdot_qdot[r],
            fd[r]
        );
    }
    // Tool velocity is J q̇.
    let mut jv = Vector3::zeros();
    for k in 0..n {
        jv += d.jacobian.column(k) * qd[k];
    }
    assert!((jv - d.velocity).amax() < 1e-12 * jv.amax().max(1.0));
}

/// M(q) = Σ_b m_b J_cbᵀ J_cb + J_ωbᵀ I_b J_ωb, built from FK differences of body poses only.
fn check_mass_matrix_independent(model: &Model, q: &[f64]) {
    let n = model.dof();
    let mut d = Dynamics::default();
    let zeros = [0.0; MAX_DOF];
    model.evaluate(q, &zeros[..n], &mut d);
    let mut m = SMatrix::<f64, MAX_DOF, MAX_DOF>::zeros();
    for b in 0..n {
        // Centre of mass and angular Jacobians of body b by differentiation of the body pose.
        let mut jc = SMatrix::<f64, 3, MAX_DOF>::zeros();
        let mut jw = SMatrix::<f64, 3, MAX_DOF>::zeros();
        let pose0 = d.body_pose(b + 1);
        let (mass, com_local, inertia_local) = body_props(model, b);
        let h = 1e-7;
        for k in 0..n {
            let mut qp = q.to_vec();
            qp[k] += h;
            let mut dp = Dynamics::default();
            model.evaluate(&qp, &zeros[..n], &mut dp);
            let pose1 = dp.body_pose(b + 1);
            let c0 = pose0 * nalgebra::Point3::from(com_local);
            let c1 = pose1 * nalgebra::Point3::from(com_local);
            jc.set_column(k, &((c1 - c0) / h));
            let dr = pose1.rotation * pose0.rotation.inverse();
            jw.set_column(k, &(dr.scaled_axis() / h));
        }
        let r = pose0.rotation.to_rotation_matrix();
        let iw = r.matrix() * inertia_local * r.matrix().transpose();
        m += jc.transpose() * jc * mass + jw.transpose() * iw * jw;
    }
    for k in 0..n {
        m[(k, k)] += model.armature()[k];
    }
    let scale = d.mass_matrix.amax();
    for i in 0..n {
        for j in 0..n {
            assert!(
                rel_err(m[(i, j)], d.mass_matrix[(i, j)], scale) < 1e-5,
                "M[{i},{j}] CRBA {} vs Σ JᵀMJ {}",
                d.mass_matrix[(i, j)],
                m[(i, j)]
            );
        }
    }
}

/// Mass, centre of mass and inertia of body `b + 1`, merged from the URDF links by the chain.
fn body_props(model: &Model, b: usize) -> (f64, Vector3<f64>, nalgebra::Matrix3<f64>) {
    let robot = if model.dof() == 3 {
        Robot::from_urdf_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/vishard3/vishard3.urdf"
        ))
        .unwrap()
    } else {
        Robot::from_urdf_str(GENERIC, None).unwrap()
    };
    let chain = robot.serial_chain(None).unwrap();
    let i = chain.body_inertial(&robot, b + 1, |_| 1.0).unwrap();
    (i.mass, i.com, i.inertia)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1_4A7A), ..ProptestConfig::default() })]

    #[test]
    fn vishard3_rnea_matches_crba((q, qd, qdd) in state(3)) {
        check_rnea_crba(&vishard3(), &q, &qd, &qdd);
    }

    #[test]
    fn generic_rnea_matches_crba((q, qd, qdd) in state(5)) {
        check_rnea_crba(&generic(), &q, &qd, &qdd);
    }

    #[test]
    fn vishard3_gravity_two_ways((q, _, _) in state(3)) {
        check_gravity(&vishard3(), &q);
    }

    #[test]
    fn generic_gravity_two_ways((q, _, _) in state(5)) {
        check_gravity(&generic(), &q);
    }

    #[test]
    fn vishard3_jacobians_match_finite_differences((q, qd, _) in state(3)) {
        check_jacobians(&vishard3(), &q, &qd);
    }

    #[test]
    fn generic_jacobians_match_finite_differences((q, qd, _) in state(5)) {
        check_jacobians(&generic(), &q, &qd);
    }
}

#[test]
fn mass_matrix_matches_independent_sum() {
    for q in [[0.0, 0.3, -0.8], [1.0, -0.5, 1.7], [-2.0, 1.2, 0.1]] {
        check_mass_matrix_independent(&vishard3(), &q);
    }
    for q in [[0.0, 0.3, 0.1, -0.8, 0.2], [1.0, -0.5, -0.15, 1.7, -1.0]] {
        check_mass_matrix_independent(&generic(), &q);
    }
}

#[test]
fn perturbed_model_scales_mass() {
    let robot = Robot::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/vishard3/vishard3.urdf"
    ))
    .unwrap();
    let exact = Model::new(&robot, None, &ModelOptions::default()).unwrap();
    let heavy = Model::new(
        &robot,
        None,
        &ModelOptions {
            mass_scale: 1.1,
            ..ModelOptions::default()
        },
    )
    .unwrap();
    let q = [0.2, 0.4, -1.0];
    let (mut a, mut b) = (Dynamics::default(), Dynamics::default());
    exact.evaluate(&q, &[0.0; 3], &mut a);
    heavy.evaluate(&q, &[0.0; 3], &mut b);
    // Scaling every mass and inertia scales M and g by the same factor.
    for i in 0..3 {
        assert!(rel_err(b.gravity[i], 1.1 * a.gravity[i], 1.0) < 1e-12);
        for j in 0..3 {
            assert!(rel_err(b.mass_matrix[(i, j)], 1.1 * a.mass_matrix[(i, j)], 1.0) < 1e-12);
        }
    }
    let bad = Model::new(
        &robot,
        None,
        &ModelOptions {
            link_mass_scale: vec![("nope".into(), 1.0)],
            ..ModelOptions::default()
        },
    );
    assert!(bad.unwrap_err().to_string().contains("nope"));
}

/// The chain's own forward kinematics (`SerialChain::body_poses`, the host's poses for an
/// external plant that sends none) agrees with the model's, a separate computation (rotation
/// matrices by Rodrigues), on the generic chain with its prismatic and tilted joints.
#[test]
fn chain_body_poses_match_the_model() {
    let robot = Robot::from_urdf_str(GENERIC, None).expect("generic URDF loads");
    let chain = robot.serial_chain(None).expect("a chain");
    let model = Model::from_chain(&robot, &chain, &ModelOptions::default()).expect("model builds");
    let mut d = Dynamics::default();
    let mut poses = [nalgebra::Isometry3::identity(); MAX_DOF + 1];
    let mut worst = 0.0f64;
    for i in 0..50 {
        let t = i as f64 * 0.37;
        let q = [
            t.sin() * 2.5,
            (1.3 * t).cos() * 2.0,
            0.15 * (0.7 * t).sin(),
            4.0 * t.cos(),
            1.5 * (2.1 * t).sin(),
        ];
        model.evaluate(&q, &[0.0; 5], &mut d);
        chain.body_poses(&robot, &q, &mut poses);
        for (b, pose) in poses.iter().enumerate().take(6) {
            let m = d.body_pose(b);
            worst = worst.max((pose.translation.vector - m.translation.vector).norm());
            worst = worst.max(pose.rotation.angle_to(&m.rotation));
        }
    }
    assert!(worst < 1e-13, "poses differ by {worst:e}");
}
