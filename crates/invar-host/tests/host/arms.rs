//! The published arms (robots/example-robot-data) run as scenes from their URDFs unchanged:
//! the chain named in `[chain]` (fingers and jaw locked), a tool offset, collision meshes as
//! convex hulls, joint-space supervision of the joint limits while a joint-space PD pulls one
//! joint past its limit.

use crate::common::{arm_urdf, scratch_dir};
use invar_host::{RunOptions, run_scene};

/// URDF, tool link, tool offset, initial q, the joint pulled past its upper limit, its target,
/// the bound on the rows' largest violation (rad: about 3× the measured figure).
type Arm = (
    &'static str,
    &'static str,
    &'static str,
    &'static [f64],
    usize,
    f64,
    f64,
);

const ARMS: [Arm; 4] = [
    (
        "panda_description/urdf/panda.urdf",
        "panda_hand",
        "[0.0, 0.0, 0.1034]",
        &[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        0,
        3.5,
        5e-13,
    ),
    (
        "ur_description/urdf/ur5_robot.urdf",
        "tool0",
        "[0.0, 0.0, 0.1]",
        &[0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
        2,
        3.6,
        5e-13,
    ),
    (
        "so_arm_description/urdf/so101.urdf",
        "gripper_frame_link",
        "[0.0, 0.0, 0.0]",
        &[0.0, 0.0, 0.0, 0.0, 0.0],
        0,
        2.4,
        5e-13,
    ),
    // The Talos from its base through the torso (2 joints) and the left arm (7) to the left
    // gripper: 9 joints, the legs, head, right arm and grippers locked.
    (
        "talos_data/robots/talos_full_v2.urdf",
        "gripper_left_base_link",
        "[0.0, 0.0, -0.1]",
        &[0.0, 0.0, 0.0, 0.3, 0.0, -0.5, 0.0, 0.0, 0.0],
        0,
        1.8,
        TALOS_BOUND,
    ),
];

/// The Talos's rows: measured 6.3e-11 rad, within 3×. Its URDF damps every joint with
/// 1 N·m·s/rad (the Panda's 0.003), which the plant integrates implicitly within the step and
/// the computed torque compensates as D q̇ at the tick's start; with the damping off in both the
/// violation is 0 (`--set plant.damping=[0,…] --set model.damping_scale=0`).
const TALOS_BOUND: f64 = 2e-10;

#[test]
fn each_published_arm_runs_supervised_on_its_joints() {
    let robots = format!("{}/../../robots/example-robot-data/robots", env!("CARGO_MANIFEST_DIR"));
    for (urdf, tool, offset, q0, joint, target, bound) in ARMS {
        supervised_on_its_joints(&format!("{robots}/{urdf}"), tool, offset, q0, joint, target, bound);
    }
}

/// A serial chain of `n` revolute joints, alternating about z and y, 0.1 m links of 1 kg each:
/// a URDF of the chain's capacity and beyond.
fn long_chain_urdf(n: usize) -> String {
    let mut out = String::from("<robot name=\"chain\">\n  <link name=\"l0\"/>\n");
    for k in 1..=n {
        let axis = if k % 2 == 1 { "0 0 1" } else { "0 1 0" };
        out.push_str(&format!(
            r#"  <link name="l{k}">
    <inertial><origin xyz="0 0 0.05"/><mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0005"/></inertial>
  </link>
  <joint name="j{k}" type="revolute">
    <parent link="l{p}"/><child link="l{k}"/><origin xyz="0 0 0.1"/><axis xyz="{axis}"/>
    <limit lower="-1.5" upper="1.5" effort="500" velocity="5"/>
  </joint>
"#,
            p = k - 1
        ));
    }
    out.push_str("</robot>\n");
    out
}

#[test]
fn a_chain_of_sixteen_joints_runs_supervised_and_seventeen_are_refused() {
    let dir = scratch_dir();
    let path = dir.join("chain16.urdf");
    std::fs::write(&path, long_chain_urdf(16)).unwrap();
    let q0 = [0.2; 16];
    // Measured: 4.1e-13 rad; within 3×.
    supervised_on_its_joints(path.to_str().unwrap(), "l16", "[0.0, 0.0, 0.0]", &q0, 3, 2.2, 1.5e-12);
    // One joint more than the capacity: a located error, not a panic.
    let path = dir.join("chain17.urdf");
    std::fs::write(&path, long_chain_urdf(17)).unwrap();
    let robot = invar_robot::Robot::from_urdf_file(&path).unwrap();
    let e = robot.chain(&invar_robot::ChainSpec::default()).unwrap_err().to_string();
    assert!(e.contains("17 movable joints") && e.contains("at most 16"), "{e}");
}

/// Runs the arm at `urdf` for 1.5 s with joint-space supervision of its joint limits while a
/// joint PD pulls `joint` to `target`, past its upper limit; checks the limit holds, the rows
/// within `bound` (rad).
fn supervised_on_its_joints(urdf: &str, tool: &str, offset: &str, q0: &[f64], joint: usize, target: f64, bound: f64) {
    let mut goal = q0.to_vec();
    goal[joint] = target;
    let fmt = |v: &[f64]| format!("{v:?}");
    let text = format!(
        r#"robot = "{urdf}"
dt = 0.0005
duration = 1.5
initial_q = {q0}
[chain]
tool = "{tool}"
tool_offset = {offset}
[plant]
friction = {zeros}
[control]
supervised = "joints"
[[plugins]]
kind = "nominal"
path = "invar_plugin_joint_pd"
[plugins.config]
kp = 25.0
target = {goal}
[[plugins]]
kind = "constraint"
path = "invar_plugin_joint_limits"
[plugins.config]
gamma = -20.0
margin = 0.05
[[plugins]]
kind = "supervisor"
path = "invar_plugin_invariance"
[plugins.config]
mode = "sampled"
discretization = "semi_implicit_euler"
"#,
        q0 = fmt(q0),
        zeros = fmt(&vec![0.0; q0.len()]),
        goal = fmt(&goal),
    );
    let path = scratch_dir().join(format!("arm-{}.toml", q0.len()));
    std::fs::write(&path, text).unwrap();
    let r = run_scene(&path, &RunOptions::default()).unwrap_or_else(|e| panic!("{urdf}: {e}"));
    eprintln!("{urdf}: {}", r.summary().lines().nth(3).unwrap_or(""));
    assert!(r.faults.is_empty(), "{urdf}: {:?}", r.faults);
    // The pulled joint's upper-limit row binds and holds (joint-space supervision is exact
    // on q̈ = u with the exact model and unsaturated computed torque).
    let name = format!("/q{joint}_upper");
    let upper = r.constraints.iter().find(|c| c.name.ends_with(&name)).unwrap();
    assert!(upper.active_ticks > 100, "{urdf}: {} never bound", upper.name);
    // Measured: 1.6e-13 rad (Panda) and below; the Talos's see TALOS_BOUND.
    assert!(
        r.max_violation_rows_rad <= bound,
        "{urdf}: {} rad",
        r.max_violation_rows_rad
    );
    // The host's own measurement against the URDF (no plugin involved) agrees: the pulled
    // joint stops the row's margin (0.05 rad) short of its limit, and no joint passes one.
    let ex = r.joint_limits[joint].max_position_excess.unwrap();
    assert!((ex + 0.05).abs() < 1e-9, "{urdf}: joint {joint} margin {ex}");
    assert_eq!(r.max_joint_excess_rad, 0.0, "{urdf}: {:?}", r.joint_limits);
}

/// A shipped arm scene: its name, documented figures (box m, cone and joints rad) and its
/// passthrough companion's (m, rad), all from `invar run` (README).
type ArmScene = (&'static str, f64, f64, f64, f64);

const SCENES: [ArmScene; 3] = [
    ("panda", 1.0e-10, 2.9e-10, 8.0e-2, 0.28),
    ("ur5", 2.0e-11, 3.7e-10, 8.0e-2, 0.54),
    ("so101", 1.4e-10, 5.3e-11, 3.0e-2, 0.24),
];

#[test]
fn each_arm_scene_keeps_its_box_cone_and_limits_and_its_companion_does_not() {
    let scenes = format!("{}/../../scenes", env!("CARGO_MANIFEST_DIR"));
    for (arm, box_m, cone_rad, open_m, open_rad) in SCENES {
        let r = run_scene(format!("{scenes}/{arm}_workspace.toml"), &RunOptions::default()).unwrap();
        eprintln!("{}", r.summary());
        assert!(r.faults.is_empty(), "{arm}: {:?}", r.faults);
        // Within 3× of the documented figures (the issue's bound is 1e-6), no saturation.
        assert!(r.max_violation_m <= 3.0 * box_m, "{arm}: box {} m", r.max_violation_m);
        assert!(
            r.max_violation_rad <= 3.0 * cone_rad,
            "{arm}: cone and joints {} rad",
            r.max_violation_rad
        );
        assert_eq!(r.saturated_ticks, 0, "{arm}");
        // The box's front, side and floor planes and the cone all bind; joint speeds stay within
        // their URDF limits (the velocity rows' y = |q̇| − limit stays negative).
        for name in ["box/plane0", "box/plane2", "box/plane5", "cone/cone"] {
            let c = r.constraints.iter().find(|c| c.name == name).unwrap();
            assert!(c.active_ticks > 300, "{arm}: {name} bound for {} ticks", c.active_ticks);
        }
        for c in r.constraints.iter().filter(|c| c.name.contains("_velocity_")) {
            assert!(c.max_y < 0.0, "{arm}: {}: {}", c.name, c.max_y);
        }
        // Unsupervised, within 3× of its documented figures (the issue asks for at least 1 cm).
        let p = run_scene(format!("{scenes}/{arm}_passthrough.toml"), &RunOptions::default()).unwrap();
        assert!(
            p.max_violation_m > open_m / 3.0 && p.max_violation_m < open_m * 3.0 && p.max_violation_m >= 1e-2,
            "{arm}: {} m",
            p.max_violation_m
        );
        assert!(
            p.max_violation_rad > open_rad / 3.0,
            "{arm}: {} rad",
            p.max_violation_rad
        );
    }
}

#[test]
fn the_pandas_redundancy_does_not_drift_over_ten_closed_loops() {
    // The TCP around a closed 4 s loop (20 cm × 15 cm in a tilted plane) ten times, tracked by
    // the operational-space controller with its null-space posture on the ready pose, under the
    // joint position and velocity limits. Without the posture the spare joint only gets velocity
    // damping and wanders (the issue measured 0.64 rad over ten loops).
    let robots = format!("{}/../../robots/example-robot-data/robots", env!("CARGO_MANIFEST_DIR"));
    let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let corners = [
        [0.307, 0.0, 0.487],
        [0.45, 0.08, 0.45],
        [0.45, -0.07, 0.40],
        [0.33, -0.07, 0.52],
    ];
    let mut waypoints = Vec::new();
    for lap in 0..10 {
        for (k, c) in corners.iter().enumerate() {
            let t = 4.0 * lap as f64 + k as f64;
            waypoints.push(format!("[{t}, {}, {}, {}]", c[0], c[1], c[2]));
        }
    }
    waypoints.push(format!(
        "[40.0, {}, {}, {}]",
        corners[0][0], corners[0][1], corners[0][2]
    ));
    let text = format!(
        r#"robot = "{robots}/panda_description/urdf/panda.urdf"
dt = 0.0005
duration = 40.0
initial_q = {ready:?}
[chain]
tool = "panda_hand"
tool_offset = [0.0, 0.0, 0.1034]
[plant]
friction = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
[control]
supervised = "joints"
[[plugins]]
kind = "reference"
path = "invar_plugin_spline"
[plugins.config]
waypoints = [{}]
[[plugins]]
kind = "nominal"
path = "invar_plugin_operational_space"
[plugins.config]
kp = 100.0
posture = {ready:?}
posture_kp = 25.0
[[plugins]]
name = "limits"
kind = "constraint"
path = "invar_plugin_joint_limits"
[plugins.config]
gamma = -5.0
margin = 0.05
[[plugins]]
kind = "supervisor"
path = "invar_plugin_invariance"
[plugins.config]
mode = "sampled"
discretization = "semi_implicit_euler"
"#,
        waypoints.join(", ")
    );
    let path = scratch_dir().join("panda-loops.toml");
    std::fs::write(&path, text).unwrap();
    let scene = invar_host::Scene::load(&path).unwrap();
    let mut sim = invar_host::Simulation::new(&scene, &RunOptions::default()).unwrap();
    let per_loop = (4.0 / sim.dt()).round() as u64;
    let mut starts = vec![sim.plant().q().to_vec()];
    for k in 1..=sim.total_ticks() {
        sim.step();
        if k % per_loop == 0 {
            starts.push(sim.plant().q().to_vec());
        }
    }
    let report = sim.report(0.0);
    let drift: Vec<f64> = starts
        .windows(2)
        .map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max))
        .collect();
    let worst = drift.iter().copied().fold(0.0, f64::max);
    let shown: Vec<String> = drift.iter().map(|d| format!("{d:.1e}")).collect();
    eprintln!(
        "Panda: joint drift per loop [{}]; tracking RMSE {:?}",
        shown.join(", "),
        report.tracking_rmse_m
    );
    assert_eq!(drift.len(), 10);
    // Measured: 1.2e-3 rad in the first loop (from rest into the loop), 7.4e-4 in the last (the
    // clamped spline's end), below 1e-5 between; asserted within 3× (the issue's bound: 0.01).
    assert!(worst <= 3.6e-3, "drift {worst} rad in a loop");
    assert!(report.faults.is_empty(), "{:?}", report.faults);
    // No joint reaches a limit: no limit row ever binds.
    for c in report.constraints.iter() {
        assert_eq!(c.active_ticks, 0, "{} bound", c.name);
    }
}

#[test]
fn a_continuous_joint_has_no_position_rows_and_the_finite_rows_hold() {
    // The 3-joint test arm with its base joint continuous; a PD pulls that joint to 4 rad (past
    // where a ±2.8 rad limit would be) and the elbow past its 2.8 rad limit.
    let text = std::fs::read_to_string(arm_urdf(3)).unwrap().replacen(
        "name=\"j0\" type=\"revolute\"",
        "name=\"j0\" type=\"continuous\"",
        1,
    );
    let urdf = scratch_dir().join("arm3-continuous.urdf");
    std::fs::write(&urdf, text).unwrap();
    let scene = format!(
        r#"robot = "{}"
dt = 0.0005
duration = 3.0
initial_q = [0.0, 0.3, 0.5]
[plant]
friction = [0.0, 0.0, 0.0]
[control]
supervised = "joints"
[[plugins]]
kind = "nominal"
path = "invar_plugin_joint_pd"
[plugins.config]
kp = 25.0
target = [4.0, 0.3, 3.5]
[[plugins]]
kind = "constraint"
path = "invar_plugin_joint_limits"
[plugins.config]
gamma = -20.0
margin = 0.05
[[plugins]]
kind = "supervisor"
path = "invar_plugin_invariance"
[plugins.config]
mode = "sampled"
discretization = "semi_implicit_euler"
"#,
        urdf.display()
    );
    let path = scratch_dir().join("continuous.toml");
    std::fs::write(&path, scene).unwrap();
    let r = run_scene(&path, &RunOptions::default()).unwrap();
    assert!(r.faults.is_empty(), "{:?}", r.faults);
    // Two velocity rows for the continuous joint, four for each other.
    let names: Vec<&str> = r.constraints.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names.len(), 2 + 4 + 4, "{names:?}");
    assert!(
        !names
            .iter()
            .any(|n| n.ends_with("/q0_upper") || n.ends_with("/q0_lower")),
        "{names:?}"
    );
    // The continuous joint went on past 2.8 rad; the host reports no position limit for it.
    assert_eq!(r.joint_limits[0].max_position_excess, None);
    // Every finite row holds: the elbow's upper row binds.
    let elbow = r.constraints.iter().find(|c| c.name.ends_with("/q2_upper")).unwrap();
    assert!(elbow.active_ticks > 100, "{elbow:?}");
    // Measured 1.4e-9 rad (the elbow's row while the joints also run at their speed limit);
    // within 3×.
    assert!(r.max_violation_rows_rad <= 4.3e-9, "{}", r.headline());
    assert_eq!(r.max_joint_excess_rad, 0.0, "{:?}", r.joint_limits);
}
