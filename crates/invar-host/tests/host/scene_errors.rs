//! Bad scene files: every error names file, line and column.

use crate::common::*;
use invar_host::{RunOptions, Scene, Simulation};

/// The error of the standard scene with `text` appended.
fn error(name: &str, text: &str) -> String {
    let path = scene(name, "");
    let full = format!("{}{text}", std::fs::read_to_string(&path).unwrap());
    std::fs::write(&path, &full).unwrap();
    failure(name, &path)
}

/// The error of loading and building the scene at `path`, which must fail.
fn failure(name: &str, path: &std::path::Path) -> String {
    match Scene::load(path).and_then(|s| Simulation::new(&s, &RunOptions::default()).map(|_| ())) {
        Ok(()) => panic!("{name} should fail"),
        Err(e) => e.to_string(),
    }
}

fn at_line(e: &str, line: usize) -> bool {
    e.contains(&format!(".toml:{line}:"))
}

#[test]
fn unknown_key_names_its_line() {
    // Header is 6 lines; the typo is on line 7.
    let e = error("unknown-key", "duraton = 3.0\n");
    assert!(e.contains("unknown field `duraton`") && at_line(&e, 7), "{e}");
}

#[test]
fn wrong_type_names_its_line() {
    let e = error("wrong-type", &format!("{}\n[control]\nsupervised = 3\n", invariance()));
    assert!(at_line(&e, 16) && e.contains("| supervised = 3"), "{e}");
}

#[test]
fn missing_plugin_file_names_the_path_entry() {
    let e = error("missing-plugin", &plugin("supervisor", "no_such_plugin", ""));
    assert!(
        e.contains("library not found") && e.contains("libno_such_plugin"),
        "{e}"
    );
    assert!(at_line(&e, 10), "{e}");
}

#[test]
fn wiring_gap_is_an_error() {
    // A PD controller reads the reference, but no reference plugin is in the scene.
    let e = error("wiring-gap", &format!("{}{}", pd(), invariance()));
    assert!(
        e.contains("reads reference") && e.contains("no earlier phase writes it"),
        "{e}"
    );
    assert!(at_line(&e, 10), "{e}");
}

#[test]
fn kind_mismatch_and_missing_supervisor() {
    let e = error("kind-mismatch", &plugin("nominal", "invar_plugin_invariance", ""));
    assert!(
        e.contains("kind `nominal`") && e.contains("declares `supervisor`"),
        "{e}"
    );
    let e = error(
        "no-supervisor",
        &pd()
            .replace("invar_plugin_pd", "invar_plugin_test_faulty_nominal")
            .replace("kp = 200.0", ""),
    );
    assert!(e.contains("no supervisor"), "{e}");
}

#[test]
fn bad_plugin_config_names_plugin_and_key() {
    let e = error(
        "bad-config",
        &format!(
            "{}{}",
            plugin("nominal", "invar_plugin_test_faulty_nominal", "falt = \"nan\""),
            invariance()
        ),
    );
    assert!(
        e.contains("test-faulty-nominal") && e.contains("key 'falt': unknown field `falt`"),
        "{e}"
    );
    assert!(e.contains(".toml:12:8:"), "points at the key's line and value: {e}");
    // A wrong type names the key and points at its value; so does an element of an array.
    let e = error(
        "bad-type",
        &format!(
            "{}{}",
            plugin("nominal", "invar_plugin_pd", "kp = \"200\""),
            invariance()
        ),
    );
    assert!(
        e.contains(".toml:12:6:") && e.contains("plugin 'pd': key 'kp': invalid type: string \"200\", expected f64"),
        "{e}"
    );
    let e = error(
        "bad-length",
        &format!(
            "{}{}{}",
            plugin(
                "reference",
                "invar_plugin_spline",
                "waypoints = [[0.0, 0.288, 0.242, 0.374],\n  [0.3, 0.288, 0.45]]"
            ),
            pd(),
            invariance()
        ),
    );
    assert!(
        e.contains(".toml:13:3:") && e.contains("key 'waypoints[1]': invalid length 3"),
        "{e}"
    );
}

#[test]
fn bad_values_are_errors() {
    let path = scene("bad-q", &invariance());
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("initial_q = [0.7, 0.8, -1.8]", "initial_q = [0.7, 0.8]");
    std::fs::write(&path, text).unwrap();
    let e = Scene::load(&path)
        .and_then(|s| Simulation::new(&s, &RunOptions::default()).map(|_| ()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("initial_q has 2 values") && at_line(&e, 4), "{e}");
}

#[test]
fn missing_ghost_scene_names_its_line() {
    let shipped = format!(
        "{}/../../scenes/trajectory_supervision.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let robots = format!("{}/../../robots", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(shipped)
        .unwrap()
        .replace("../robots", &robots)
        .replace(
            "ghost = \"trajectory_passthrough.toml\"",
            "ghost = \"no_such_scene.toml\"",
        );
    let line = 1 + text.lines().position(|l| l.starts_with("ghost =")).unwrap();
    let path = scene("missing-ghost", "");
    std::fs::write(&path, text).unwrap();
    // A headless run does not need the ghost; a check (and a recording) does.
    assert!(Simulation::new(&Scene::load(&path).unwrap(), &RunOptions::default()).is_ok());
    let e = invar_host::check_scene(&path, &RunOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ghost scene no_such_scene.toml not found") && at_line(&e, line),
        "{e}"
    );
}

/// The standard header with `from` replaced by `to`, then `appended`: the error message.
fn edited(name: &str, from: &str, to: &str, appended: &str) -> String {
    let path = scene(name, "");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(from), "{from}");
    std::fs::write(&path, format!("{}{appended}", text.replacen(from, to, 1))).unwrap();
    match Scene::load(&path).and_then(|s| Simulation::new(&s, &RunOptions::default()).map(|_| ())) {
        Ok(()) => panic!("{name} should fail"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn out_of_range_values_are_refused_at_their_value() {
    // (replace, with, append, message part, line:column). The header: robot (1), dt (2),
    // duration (3), initial_q (4), [plant] (5), friction (6); appended text starts on line 7.
    let cases = [
        (
            "dt = 0.0005",
            "dt = 1.8e19",
            "",
            "expected a tick length in (0, 1] s",
            "2:6",
        ),
        ("dt = 0.0005", "dt = nan", "", "expected a tick length", "2:6"),
        (
            "dt = 0.0005",
            "dt = 1e-300",
            "",
            "ticks is beyond the limit of 1e9 ticks",
            "3:12",
        ),
        (
            "duration = 0.5",
            "duration = 0.0001",
            "",
            "shorter than one tick",
            "3:12",
        ),
        (
            "[plant]",
            "initial_qd = [0.0, 1e308, 0.0]\n[plant]",
            "",
            "initial_qd.1 = ",
            "5:20",
        ),
        ("", "", "solver_iterations = 1000\n", "an integer in [1, 64]", "7:21"),
        ("", "", "[control]\ninner_kp = nan\n", "control.inner_kp = NaN", "8:12"),
        ("", "", "[control]\ninner_kd = -3.0\n", "control.inner_kd = -3", "8:12"),
        (
            "",
            "",
            "[sensors]\nencoder_counts_per_rev = 0.0\n",
            "counts in [1, 1e12]",
            "8:26",
        ),
        (
            "",
            "",
            "[sensors]\nforce_noise_std = 1e308\n",
            "sensors.force_noise_std",
            "8:19",
        ),
        (
            "",
            "",
            "[sensors]\nforce_bias = [0.0, nan, 0.0]\n",
            "sensors.force_bias.1",
            "8:20",
        ),
        ("", "", "[model]\nmass_scale = 0.0\n", "a factor in (0, 1000]", "8:14"),
        (
            "",
            "",
            "[control]\nreference_mass = inf\n",
            "a mass in (0, 1e6] kg",
            "8:18",
        ),
        (
            "",
            "",
            "[limits]\nacceleration = -1.0\n",
            "limits.acceleration = -1",
            "8:16",
        ),
        ("", "", "[limits]\nforce = 0.0\n", "a positive, finite bound", "8:9"),
        ("", "", "[limits]\nrow = 1e308\n", "bound of at most 1e12", "8:7"),
        ("", "", "substeps = 0\n", "an integer in [1, 1000]", "7:12"),
        ("", "", "[control]\ndelay_ticks = 65\n", "an integer in [0, 64]", "8:15"),
        (
            "",
            "",
            "[sensors]\nvelocity_cutoff_hz = 2000.0\n",
            "Hz (half the tick rate)",
            "8:22",
        ),
        (
            "",
            "",
            "[sensors]\nvelocity = \"guess\"\n",
            "unknown variant `guess`",
            "8:12",
        ),
        (
            "",
            "",
            "[sensors]\nvelocity = \"observer\"\n",
            "velocity = \"observer\" needs [sensors] encoder_counts_per_rev",
            "8:12",
        ),
        (
            "",
            "",
            "[sensors]\nobserver_accel_error = 0.0\n",
            "a standard deviation in (0, 1e6] rad/s²",
            "8:24",
        ),
        (
            "",
            "",
            "[control]\nsupervised = \"reference\"\ndelay_ticks = 1\npredict_delay = true\n",
            "predict_delay works on supervised = \"tool\" only",
            "10:17",
        ),
    ];
    for (from, to, appended, what, at) in cases {
        let e = edited("range", from, to, appended);
        assert!(
            e.contains(what) && e.contains(&format!(".toml:{at}:")),
            "{to}{appended}: {e}"
        );
    }
}

#[test]
fn a_duration_override_is_checked_too() {
    let path = scene("override", &invariance());
    let scene = Scene::load(&path).unwrap();
    let options = RunOptions {
        duration: Some(1e300),
        ..Default::default()
    };
    let e = Simulation::new(&scene, &options).err().unwrap().to_string();
    assert!(e.contains("beyond the limit") && e.contains("duration override"), "{e}");
}

#[test]
fn a_scene_that_is_not_utf8_names_the_first_bad_byte() {
    let path = scene("latin1", "");
    let mut bytes = std::fs::read(&path).unwrap();
    bytes.extend_from_slice(b"name = \"caf\xe9\"\n");
    std::fs::write(&path, bytes).unwrap();
    let e = Scene::load(&path).unwrap_err().to_string();
    assert!(e.contains("not UTF-8") && at_line(&e, 7) && e.contains(":7:12:"), "{e}");
}

#[test]
fn torque_rate_limits_need_one_positive_value_per_joint() {
    // A top-level key: on line 1, before the header's tables.
    let load = |name: &str, key: &str| {
        let path = scene(name, "");
        let text = format!("{key}\n{}", std::fs::read_to_string(&path).unwrap());
        std::fs::write(&path, text).unwrap();
        failure(name, &path)
    };
    let e = load("rate-count", "torque_rate_limits = [1000.0, 1000.0]");
    assert!(
        e.contains("torque_rate_limits needs 3 positive values") && at_line(&e, 1),
        "{e}"
    );
    let e = load("rate-sign", "torque_rate_limits = [1000.0, -1.0, 1000.0]");
    assert!(e.contains("positive, finite torque rates") && at_line(&e, 1), "{e}");
}

#[test]
fn a_runs_own_plugin_directories_add_to_the_lookup() {
    // An empty directory of the run's own: the shipped plugins are still found by the default
    // lookup after it (the directories add to it, they do not replace it).
    let own = scratch_dir().join("own-plugins");
    std::fs::create_dir_all(&own).unwrap();
    let path = scene("own-plugin-dirs", &standard(&pd(), &ceiling(""), &invariance()));
    let options = RunOptions {
        plugin_dirs: vec![own],
        ..Default::default()
    };
    let scene = Scene::load(&path).unwrap();
    assert!(Simulation::new(&scene, &options).is_ok());
}
