//! Scene files written for the tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// Absolute path of the shipped ViSHaRD3 URDF.
pub fn urdf() -> String {
    format!("{}/../../robots/vishard3/vishard3.urdf", env!("CARGO_MANIFEST_DIR"))
}

/// This test's own directory under cargo's `CARGO_TARGET_TMPDIR`, created: per process and
/// per test (the harness runs each test on a thread named after it), so that the tests of the
/// one binary, running in parallel, never share a file.
pub fn scratch_dir() -> PathBuf {
    let test = std::thread::current().name().unwrap_or("main").replace("::", "-");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("invar-host-tests-{}", std::process::id()))
        .join(test);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `body` (after a standard header) to a fresh scene file and returns its path.
pub fn scene(name: &str, body: &str) -> PathBuf {
    let path = scratch_dir().join(format!("{name}.toml"));
    let text = format!(
        "robot = \"{}\"\ndt = 0.0005\nduration = 0.5\ninitial_q = [0.7, 0.8, -1.8]\n[plant]\nfriction = [0.0, 0.0, 0.0]\n{body}",
        urdf()
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// A plugin entry.
pub fn plugin(kind: &str, path: &str, config: &str) -> String {
    format!("\n[[plugins]]\nkind = \"{kind}\"\npath = \"{path}\"\n[plugins.config]\n{config}\n")
}

/// The standard chain: a PD towards a point above the ceiling, a ceiling, the invariance
/// supervisor.
pub fn standard(nominal: &str, constraint: &str, supervisor: &str) -> String {
    let reference = plugin(
        "reference",
        "invar_plugin_spline",
        "waypoints = [[0.0, 0.288, 0.242, 0.374], [0.3, 0.288, 0.242, 0.45]]",
    );
    format!("{reference}{nominal}{constraint}{supervisor}")
}

/// The PD nominal entry.
pub fn pd() -> String {
    plugin("nominal", "invar_plugin_pd", "kp = 200.0")
}

/// A ceiling at 0.40 m from the faulty constraint plugin (behaving unless `faults` says so).
pub fn ceiling(faults: &str) -> String {
    plugin(
        "constraint",
        "invar_plugin_test_faulty_constraint",
        &format!("height = 0.40\n{faults}"),
    )
}

/// The invariance supervisor entry.
pub fn invariance() -> String {
    plugin(
        "supervisor",
        "invar_plugin_invariance",
        "mode = \"sampled\"\ndiscretization = \"semi_implicit_euler\"",
    )
}

/// A report's JSON without its wall-clock fields: what two runs of one scene must share.
pub fn without_timing(r: &invar_host::Report) -> String {
    let mut r = r.clone();
    r.wall_time_s = 0.0;
    r.realtime_factor = 0.0;
    r.tick_us = Default::default();
    r.supervisor_us = Default::default();
    r.to_json()
}

/// A serial arm of `n` revolute joints (3 ≤ n ≤ 7) written for the tests: yaw, shoulder and
/// elbow pitch, then a wrist alternating roll and pitch, links along their local z, masses
/// from 2 kg down. Joint limits ±2.8 rad (the shoulder ±2.0), efforts 300 N·m, 3 rad/s.
/// Returns the URDF's path.
pub fn arm_urdf(n: usize) -> PathBuf {
    assert!((3..=7).contains(&n));
    let axes = ["0 0 1", "0 1 0", "0 1 0", "0 0 1", "0 1 0", "0 0 1", "0 1 0"];
    let offsets = [0.10, 0.10, 0.30, 0.25, 0.10, 0.10, 0.08];
    let mut links = String::from("<link name=\"base\"/>\n");
    let mut joints = String::new();
    let mut parent = "base".to_string();
    for k in 0..n {
        let child = format!("link{k}");
        let len = offsets.get(k + 1).copied().unwrap_or(0.08);
        let mass = 2.0 - 0.25 * k as f64;
        links += &format!(
            "<link name=\"{child}\"><inertial><origin xyz=\"0 0 {c}\"/><mass value=\"{mass}\"/>\
             <inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.004\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n",
            c = len / 2.0
        );
        let limit = if k == 1 { 2.0 } else { 2.8 };
        joints += &format!(
            "<joint name=\"j{k}\" type=\"revolute\"><origin xyz=\"0 0 {o}\"/><parent link=\"{parent}\"/>\
             <child link=\"{child}\"/><axis xyz=\"{a}\"/>\
             <limit lower=\"-{limit}\" upper=\"{limit}\" effort=\"300\" velocity=\"3\"/></joint>\n",
            o = offsets[k],
            a = axes[k]
        );
        parent = child;
    }
    links += "<link name=\"tool\"/>\n";
    joints += &format!(
        "<joint name=\"tool_joint\" type=\"fixed\"><origin xyz=\"0 0 0.08\"/><parent link=\"{parent}\"/><child link=\"tool\"/></joint>\n"
    );
    let path = scratch_dir().join(format!("arm{n}.urdf"));
    std::fs::write(&path, format!("<robot name=\"arm{n}\">\n{links}{joints}</robot>\n")).unwrap();
    path
}
