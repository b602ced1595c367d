//! The `invar robot` commands, run as a user would.

use crate::common::invar;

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

const PANDA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../robots/example-robot-data/robots/panda_description/urdf/panda.urdf"
);

#[test]
fn a_published_arm_inspects_with_its_chain_and_warnings_and_fails_when_unusable() {
    // Two leaves as deep as each other (the fingers): not usable until the tool is named.
    let (ok, _, err) = invar(&["robot", "inspect", PANDA]);
    assert!(!ok && err.contains("ambiguous") && err.contains("--tool"), "{err}");
    let (ok, out, err) = invar(&["robot", "inspect", PANDA, "--tool", "panda_hand"]);
    assert!(ok, "{err}");
    for line in [
        "serial chain: 7 DoF, tool frame `panda_hand`",
        "locked off the chain: `panda_finger_joint1` at 0",
        "locked off the chain: `panda_finger_joint2` at 0",
        // Located at the joint's element in the URDF.
        "panda.urdf:197: the tool point lies on the axis of the last joint `panda_joint7`",
    ] {
        assert!(out.contains(line), "missing `{line}` in:\n{out}");
    }
}

#[test]
fn dynamics_needs_no_visual_mesh() {
    // The Panda's COLLADA visuals are not vendored; its dynamics are still there.
    let (ok, out, err) = invar(&[
        "robot",
        "dynamics",
        PANDA,
        "--tool",
        "panda_hand",
        "--q",
        "0,-0.785,0,-2.356,0,1.571,0.785",
    ]);
    assert!(ok && out.contains("panda_hand"), "{err}\n{out}");
}
