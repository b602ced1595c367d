//! `invar plant-server`: the plant of a shipped scene served from a separate process to a host
//! speaking the protocol (the test itself, then `invar run` against it); a bad address is
//! refused. A scene run against the server gives the in-process run's report; a server that
//! stops answering is named in the report, and the host brakes.

use crate::common::scratch_dir;
use invar_plant_link::{Command, CommandMode, Endpoint, EndpointAddress, Hello, MAX_JOINTS, Message};
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, Stdio};
use std::time::{Duration, Instant};

/// A shipped scene's path.
fn shipped(name: &str) -> String {
    format!("{}/../../scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"))
}

/// `invar plant-server SCENE --listen unix:SOCKET EXTRA…` in its own process, once it listens.
fn serve(scene: &str, socket: &Path, extra: &[&str]) -> Child {
    let _ = std::fs::remove_file(socket);
    let listen = format!("unix:{}", socket.display());
    let mut child = Process::new(env!("CARGO_BIN_EXE_invar"))
        .args(["plant-server", scene, "--listen", &listen, "--idle", "60"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !socket.exists() {
        if child.try_wait().unwrap().is_some() {
            let out = child.wait_with_output().unwrap();
            panic!("the server exited: {}", String::from_utf8_lossy(&out.stderr));
        }
        assert!(start.elapsed() < Duration::from_secs(60), "the server never listened");
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

/// A socket path of this process and `name`, short enough for a Unix socket (108 bytes).
fn socket_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("invar-{}-{name}.sock", std::process::id()))
}

/// `invar run SCENE --report … ARGS…`: its report as JSON (the run must succeed).
fn run(scene: &str, report: &Path, args: &[&str]) -> serde_json::Value {
    let out = Process::new(env!("CARGO_BIN_EXE_invar"))
        .args(["run", scene, "--quiet", "--no-record", "--report"])
        .arg(report)
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap()
}

/// The `--set`s that run a scene against the plant at `socket`, with a deadline (ms) and a
/// timeout (s).
fn external(socket: &Path, deadline_ms: f64, timeout_s: f64) -> Vec<String> {
    [
        "plant.kind=\"external\"".to_string(),
        format!("plant.address=\"unix:{}\"", socket.display()),
        format!("plant.deadline_ms={deadline_ms}"),
        format!("plant.timeout_s={timeout_s}"),
    ]
    .into_iter()
    .flat_map(|s| ["--set".to_string(), s])
    .collect()
}

/// A report's fields that hold for any run of the same loop: all but the timings, the
/// overrides, the loop's label (which says the plant is external) and the session.
fn results(mut r: serde_json::Value) -> serde_json::Value {
    let m = r.as_object_mut().unwrap();
    for k in [
        "wall_time_s",
        "realtime_factor",
        "tick_us",
        "supervisor_us",
        "overrides",
        "fidelity",
        "plant",
    ] {
        assert!(m.remove(k).is_some(), "no `{k}` in the report");
    }
    r
}

#[test]
fn shipped_scenes_against_a_separate_plant_server_report_as_in_process() {
    let dir = scratch_dir();
    // Fig. 1 on the ViSHaRD3, the Panda on its joints, and Fig. 6 with the operator's force
    // carried by the commands.
    for name in ["trajectory_supervision", "panda_workspace", "haptic_rendering"] {
        let scene = shipped(name);
        let socket = socket_path(name);
        let server = serve(&scene, &socket, &[]);
        // A deadline and a timeout no loaded machine reaches: the test is of the results.
        let set = external(&socket, 2000.0, 60.0);
        let set: Vec<&str> = set.iter().map(String::as_str).collect();
        let outside = run(&scene, &dir.join(format!("{name}-external.json")), &set);
        let served = server.wait_with_output().unwrap();
        assert!(served.status.success(), "{}", String::from_utf8_lossy(&served.stderr));
        let inside = run(&scene, &dir.join(format!("{name}.json")), &[]);
        let session = &outside["plant"];
        assert_eq!(session["missed_states"], 0, "{session}");
        assert_eq!(session["states"], inside["ticks"].as_u64().unwrap() + 1, "{session}");
        assert!(
            session["ended"].is_null() && session["braked_from_tick"].is_null(),
            "{session}"
        );
        assert!(inside["plant"].is_null());
        assert!(inside["ticks"].as_u64().unwrap() >= 20_000);
        assert!(inside["faults"].as_array().unwrap().is_empty());
        assert_eq!(results(inside), results(outside), "{name}: the reports differ");
    }
}

#[test]
fn a_plant_server_that_stops_answering_is_named_and_the_arm_braked() {
    let dir = scratch_dir();
    let scene = shipped("trajectory_supervision");
    // Silent through states 4000 to 4199 (100 ms of the plant's time, stepped under the last
    // torques held), then answering again.
    let socket = socket_path("silent");
    let server = serve(&scene, &socket, &["--silent", "4000:200"]);
    // A deadline no stall of a loaded machine reaches three times in a row before the silence
    // (which the sequence numbers count, whatever the deadline).
    let set = external(&socket, 300.0, 60.0);
    let set: Vec<&str> = set.iter().map(String::as_str).collect();
    let r = run(&scene, &dir.join("silent.json"), &set);
    let served = server.wait_with_output().unwrap();
    assert!(String::from_utf8_lossy(&served.stdout).contains("200 states not sent"));
    let session = &r["plant"];
    assert_eq!(session["missed_states"], 200, "{session}");
    assert_eq!(session["braked_from_tick"], 3999, "{session}");
    let faults = r["faults"].as_array().unwrap();
    assert_eq!(faults.len(), 1, "{faults:?}");
    assert_eq!(faults[0]["plugin"], "plant");
    let message = faults[0]["message"].as_str().unwrap();
    assert!(
        message.contains("200 missed") && message.contains("brakes the arm"),
        "{message}"
    );
    // The plant's time is the run's: the host answered 200 states fewer.
    assert_eq!(r["ticks"], 30_000 - 200);
    // Braked within the rows: nothing violated through the silence (the plant held the last
    // torques for 100 ms) and the braking after it.
    assert!(
        r["max_violation_m"].as_f64().unwrap() < 1e-6,
        "{}",
        r["max_violation_m"]
    );

    // Silent for good: the run ends at the timeout (2 s), saying so.
    let socket = socket_path("gone");
    let mut server = serve(&scene, &socket, &["--silent", "4000:100000000"]);
    let set = external(&socket, 300.0, 2.0);
    let set: Vec<&str> = set.iter().map(String::as_str).collect();
    let r = run(&scene, &dir.join("gone.json"), &set);
    let _ = server.kill();
    let _ = server.wait();
    assert_eq!(r["ticks"], 3999);
    let ended = r["plant"]["ended"].as_str().unwrap();
    assert!(
        ended.contains("no state for") && ended.contains("after state 3999"),
        "{ended}"
    );
    let faults = r["faults"].as_array().unwrap();
    assert!(
        faults
            .iter()
            .any(|f| f["plugin"] == "plant" && f["message"].as_str().unwrap().contains("the run ends at tick 3999")),
        "{faults:?}"
    );
}

#[test]
fn a_separate_plant_server_serves_a_shipped_scene() {
    let scene = shipped("trajectory_supervision");
    let scene = scene.as_str();
    let path = std::env::temp_dir().join(format!("invar-cli-ps-{}.sock", std::process::id()));
    let _ = std::fs::remove_file(&path);
    let listen = format!("unix:{}", path.display());
    let child = Process::new(env!("CARGO_BIN_EXE_invar"))
        .args(["plant-server", scene, "--listen", &listen, "--idle", "20"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The server binds its socket once it has built the plant.
    let start = Instant::now();
    while !path.exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "the server never listened");
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut host = Endpoint::connect(&EndpointAddress::Unix(path.clone())).unwrap();
    host.send(&Message::Hello(Hello {
        joints: 3,
        dt: 0.0005,
        mode: CommandMode::Torque,
        tool_force: false,
    }))
    .unwrap();
    let wait = Some(Duration::from_secs(20));
    assert!(matches!(host.recv(wait).unwrap(), Some(Message::Welcome(w)) if w.joints == 3));
    let mut q0 = None;
    for tick in 0..50u64 {
        let Some(Message::State(s)) = host.recv(wait).unwrap() else {
            panic!("no state {tick}")
        };
        assert_eq!(s.seq, tick);
        // The scene's initial state first: its initial_q.
        q0.get_or_insert(s.q);
        host.send(&Message::Command(Command {
            seq: s.seq,
            time: s.time,
            mode: CommandMode::Torque,
            joints: 3,
            values: [0.0; MAX_JOINTS],
            tool_force: None,
        }))
        .unwrap();
    }
    assert_eq!(&q0.unwrap()[..3], &[0.7, 0.8, -1.8]);
    host.send(&Message::Bye { seq: 49 }).unwrap();
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("served 50 ticks to t = 0.025000 s"), "{stdout}");
}

#[test]
fn a_bad_listen_address_is_refused_with_what_is_expected() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/trajectory_supervision.toml");
    let out = Process::new(env!("CARGO_BIN_EXE_invar"))
        .args(["plant-server", scene, "--listen", "tcp:1.2.3.4:5"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("`unix:PATH` or `udp:HOST:PORT` expected"), "{err}");
}
