//! `invar plant-server`: the plant of a shipped scene served from a separate process to a host
//! speaking the protocol (here, the test), for a few ticks; a bad address is refused.

use invar_plant_link::{Command, CommandMode, Endpoint, EndpointAddress, Hello, MAX_JOINTS, Message};
use std::process::{Command as Process, Stdio};
use std::time::{Duration, Instant};

#[test]
fn a_separate_plant_server_serves_a_shipped_scene() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/trajectory_supervision.toml");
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
