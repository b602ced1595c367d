//! The `invar robot` commands, run as a user would.

mod common;

use common::invar;

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/vishard3/vishard3.urdf");

#[test]
fn inspect_lists_joints_and_masses() {
    let (ok, out, err) = invar(&["robot", "inspect", URDF]);
    assert!(ok, "{err}");
    for word in ["base_yaw", "shoulder", "elbow", "ft_mount", "tool", "3 DoF", "11.00"] {
        assert!(out.contains(word), "missing {word} in:\n{out}");
    }
}

#[test]
fn dynamics_json_matches_the_model() {
    let (ok, out, err) = invar(&[
        "robot",
        "dynamics",
        URDF,
        "--q",
        "0.2,0.4,-1.0",
        "--qd",
        "0.1,-0.3,0.5",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["tool_frame"], "tool");
    let robot = invar_robot::Robot::from_urdf_file(URDF).unwrap();
    let model = invar_model::Model::new(&robot, None, &Default::default()).unwrap();
    let mut d = invar_model::Dynamics::default();
    model.evaluate(&[0.2, 0.4, -1.0], &[0.1, -0.3, 0.5], &mut d);
    // serde_json's default float parsing may be off by one ulp.
    let same = |json: &serde_json::Value, x: f64| {
        let y = json.as_f64().unwrap();
        assert!((x - y).abs() <= 1e-14 * x.abs().max(1e-3), "{y} vs {x}");
    };
    for k in 0..3 {
        same(&v["position"][k], d.position[k]);
        same(&v["jdot_qdot"][k], d.jdot_qdot[k]);
        same(&v["bias"][k], d.bias[k]);
        same(&v["gravity"][k], d.gravity[k]);
        for j in 0..3 {
            same(&v["jacobian"][k][j], d.jacobian[(k, j)]);
            same(&v["mass_matrix"][k][j], d.mass_matrix[(k, j)]);
        }
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let (ok, _, err) = invar(&["robot", "dynamics", URDF, "--q", "0,1"]);
    assert!(
        !ok && err.contains("--q has 2 values") && err.contains("shoulder"),
        "{err}"
    );
    let (ok, _, err) = invar(&["robot", "inspect", "/no/such.urdf"]);
    assert!(!ok && err.contains("/no/such.urdf"), "{err}");
}
