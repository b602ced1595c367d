//! `invar_host::serve_plant`: a scene's plant served over the external-plant protocol steps as
//! the same plant built in this process does, bit for bit, and a host that does not match the
//! scene, or says nothing, ends the session with why.

use crate::common::scratch_dir;
use invar_host::{Scene, ServeOptions, Served, serve_plant};
use invar_plant::{Plant, PlantOptions};
use invar_plant_link::{Command, CommandMode, Endpoint, EndpointAddress, Hello, MAX_JOINTS, Message, State, carries};
use invar_robot::{ChainSpec, Robot};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

const Q0: [f64; 3] = [0.7, 0.8, -1.8];

fn vishard3() -> String {
    format!("{}/../../robots/vishard3/vishard3.urdf", env!("CARGO_MANIFEST_DIR"))
}

/// A scene of the ViSHaRD3 with no plugins beyond a nominal (the server runs none of them).
fn scene() -> Scene {
    let path = scratch_dir().join("served.toml");
    std::fs::write(
        &path,
        format!(
            r#"robot = "{}"
dt = 0.0005
duration = 1.0
initial_q = {Q0:?}
[plant]
friction = [0.0, 0.0, 0.0]
[[plugins]]
kind = "nominal"
path = "invar_plugin_pd"
"#,
            vishard3()
        ),
    )
    .unwrap();
    Scene::load(&path).unwrap()
}

/// A socket path short enough for a Unix address (108 bytes), one per call.
fn socket() -> EndpointAddress {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    EndpointAddress::Unix(std::env::temp_dir().join(format!("invar-ps-{}-{n}.sock", std::process::id())))
}

/// Binds `address` and serves `scene` on it in a thread.
fn serve(scene: Scene, address: &EndpointAddress, idle: Duration) -> JoinHandle<Result<Served, String>> {
    let mut endpoint = Endpoint::bind(address).unwrap();
    std::thread::spawn(move || {
        serve_plant(
            &scene,
            &mut endpoint,
            &ServeOptions {
                idle,
                ..ServeOptions::default()
            },
        )
        .map_err(|e| e.to_string())
    })
}

fn hello(joints: usize) -> Message {
    Message::Hello(Hello {
        joints,
        dt: 0.0005,
        mode: CommandMode::Torque,
        tool_force: false,
    })
}

const WAIT: Option<Duration> = Some(Duration::from_secs(10));

/// The scene's plant built here from its values (the URDF's damping, no friction), at Q0.
fn scene_plant() -> Plant {
    let robot = Robot::from_urdf_file(vishard3()).unwrap();
    let chain = robot.chain(&ChainSpec::default()).unwrap();
    let options = PlantOptions {
        dt: 0.0005,
        friction: Some(vec![0.0; 3]),
        ..PlantOptions::default()
    };
    let mut plant = Plant::from_chain(&robot, &chain, &options).unwrap();
    plant.set_state(&Q0, &[0.0; 3]).unwrap();
    plant
}

fn next_state(host: &mut Endpoint) -> State {
    match host.recv(WAIT).unwrap() {
        Some(Message::State(s)) => s,
        m => panic!("a state expected, got {m:?}"),
    }
}

#[test]
fn a_served_plant_steps_as_the_plant_built_in_process() {
    let address = socket();
    let server = serve(scene(), &address, Duration::from_secs(10));
    let mut host = Endpoint::connect(&address).unwrap();
    host.send(&hello(3)).unwrap();
    match host.recv(WAIT).unwrap() {
        Some(Message::Welcome(w)) => {
            assert_eq!((w.joints, w.dt), (3, 0.0005));
            assert_eq!(w.carries, carries::VELOCITY | carries::POSES);
        }
        m => panic!("a welcome expected, got {m:?}"),
    }
    let mut reference = scene_plant();
    let target = [0.2, 1.1, -1.2];
    for tick in 0..400u64 {
        let s = next_state(&mut host);
        assert_eq!(s.seq, tick);
        assert_eq!(s.time, reference.time(), "tick {tick}");
        assert_eq!(&s.q[..3], reference.q(), "tick {tick}");
        assert_eq!(&s.qd.unwrap()[..3], reference.qd(), "tick {tick}");
        for (b, p) in s.poses.unwrap()[..4].iter().enumerate() {
            let pose = reference.body_pose(b);
            let (t, r) = (pose.translation.vector, pose.rotation);
            assert_eq!(*p, [t.x, t.y, t.z, r.w, r.i, r.j, r.k], "tick {tick}, body {b}");
        }
        // A PD on the received state, so that the arm moves through its workspace.
        let mut values = [0.0; MAX_JOINTS];
        let qd = s.qd.unwrap();
        for (k, v) in values.iter_mut().enumerate().take(3) {
            *v = 20.0 * (target[k] - s.q[k]) - 2.0 * qd[k];
        }
        host.send(&Message::Command(Command {
            seq: s.seq,
            time: s.time,
            mode: CommandMode::Torque,
            joints: 3,
            values,
            tool_force: None,
        }))
        .unwrap();
        reference.set_torques(&values[..3]);
        reference.step();
    }
    let last = next_state(&mut host);
    assert_eq!(&last.q[..3], reference.q());
    // The arm went somewhere: the check above compared moving states.
    assert!((last.q[0] - Q0[0]).abs() > 0.1, "{:?}", &last.q[..3]);
    // A stale command (for an earlier state) is dropped, not applied.
    host.send(&Message::Command(Command {
        seq: 3,
        time: 0.0,
        mode: CommandMode::Torque,
        joints: 3,
        values: [0.0; MAX_JOINTS],
        tool_force: None,
    }))
    .unwrap();
    host.send(&Message::Bye { seq: 400 }).unwrap();
    let served = server.join().unwrap().unwrap();
    assert_eq!((served.ticks, served.stale_commands), (400, 1));
    assert_eq!(served.time, reference.time());
}

#[test]
fn a_host_that_does_not_match_the_scene_is_told_and_named() {
    for (m, why) in [
        (hello(2), "the host has 2 joints, the scene's chain 3"),
        (
            Message::Hello(Hello {
                joints: 3,
                dt: 0.001,
                mode: CommandMode::Torque,
                tool_force: false,
            }),
            "the host ticks every 0.001 s, the scene every 0.0005 s",
        ),
        (
            Message::Hello(Hello {
                joints: 3,
                dt: 0.0005,
                mode: CommandMode::Position,
                tool_force: false,
            }),
            "Position commands: plant-server takes torques",
        ),
        (Message::Bye { seq: 0 }, "a Hello expected first, got a Bye"),
    ] {
        let address = socket();
        let server = serve(scene(), &address, Duration::from_secs(10));
        let mut host = Endpoint::connect(&address).unwrap();
        host.send(&m).unwrap();
        let e = server.join().unwrap().unwrap_err();
        assert!(e.contains(why) && e.contains("plant link unix:"), "{e}");
        if matches!(m, Message::Hello(_)) {
            // Told before the server ended.
            assert_eq!(host.recv(WAIT).unwrap(), Some(Message::Bye { seq: 0 }));
        }
    }
}

#[test]
fn a_silent_host_ends_the_session_with_what_was_awaited() {
    let address = socket();
    let server = serve(scene(), &address, Duration::from_millis(100));
    let e = server.join().unwrap().unwrap_err();
    assert!(e.contains("no Hello from the host within 100ms"), "{e}");
    // Silent after the first state.
    let address = socket();
    let server = serve(scene(), &address, Duration::from_millis(100));
    let mut host = Endpoint::connect(&address).unwrap();
    host.send(&hello(3)).unwrap();
    assert!(matches!(host.recv(WAIT).unwrap(), Some(Message::Welcome(_))));
    assert_eq!(next_state(&mut host).seq, 0);
    let e = server.join().unwrap().unwrap_err();
    assert!(e.contains("no command for state 0 within 100ms"), "{e}");
}

#[test]
fn a_command_s_force_on_the_tool_moves_the_plant_as_in_process() {
    let address = socket();
    let server = serve(scene(), &address, Duration::from_secs(10));
    let mut host = Endpoint::connect(&address).unwrap();
    host.send(&Message::Hello(Hello {
        joints: 3,
        dt: 0.0005,
        mode: CommandMode::Torque,
        tool_force: true,
    }))
    .unwrap();
    assert!(matches!(host.recv(WAIT).unwrap(), Some(Message::Welcome(_))));
    let (mut reference, mut still) = (scene_plant(), scene_plant());
    for tick in 0..200u64 {
        let s = next_state(&mut host);
        assert_eq!(&s.q[..3], reference.q(), "tick {tick}");
        // An operator's push, turning as it goes.
        let t = tick as f64 * 0.0005;
        let force = [20.0 * (10.0 * t).cos(), 5.0, -20.0 * (10.0 * t).sin()];
        host.send(&Message::Command(Command {
            seq: s.seq,
            time: s.time,
            mode: CommandMode::Torque,
            joints: 3,
            values: [0.0; MAX_JOINTS],
            tool_force: Some(force),
        }))
        .unwrap();
        reference.set_tool_force(nalgebra::Vector3::from(force));
        reference.step();
        still.step();
    }
    let last = next_state(&mut host);
    assert_eq!(&last.q[..3], reference.q());
    // The push moved the arm: unpushed, it would be elsewhere.
    let apart = (0..3)
        .map(|k| (reference.q()[k] - still.q()[k]).abs())
        .fold(0.0, f64::max);
    assert!(apart > 1e-3, "{apart}");
    host.send(&Message::Bye { seq: 200 }).unwrap();
    server.join().unwrap().unwrap();
}

#[test]
fn a_paced_plant_steps_on_its_own_clock_and_holds_the_last_command() {
    let address = socket();
    let mut endpoint = Endpoint::bind(&address).unwrap();
    let options = ServeOptions {
        idle: Duration::from_secs(10),
        paced: true,
        ..ServeOptions::default()
    };
    let scene = scene();
    let server = std::thread::spawn(move || serve_plant(&scene, &mut endpoint, &options).map_err(|e| e.to_string()));
    let mut host = Endpoint::connect(&address).unwrap();
    // Before the Hello: the plant's clock starts after it, with its first state.
    let start = std::time::Instant::now();
    host.send(&hello(3)).unwrap();
    assert!(matches!(host.recv(WAIT).unwrap(), Some(Message::Welcome(_))));
    // Every state arrives, numbered in order, though only the even ones are answered: the
    // plant does not wait for a command.
    for tick in 0..=200u64 {
        let s = next_state(&mut host);
        assert_eq!(s.seq, tick);
        if tick % 2 == 0 {
            host.send(&Message::Command(Command {
                seq: s.seq,
                time: s.time,
                mode: CommandMode::Torque,
                joints: 3,
                values: [0.1; MAX_JOINTS],
                tool_force: None,
            }))
            .unwrap();
        }
    }
    // State 200 leaves 200 steps of 0.5 ms after the plant's clock started: never sooner.
    assert!(start.elapsed() >= Duration::from_millis(100), "{:?}", start.elapsed());
    host.send(&Message::Bye { seq: 200 }).unwrap();
    let served = server.join().unwrap().unwrap();
    // The 100 odd states had no command by their step (the last one held); an even one's may
    // have come late on a loaded machine.
    assert!(served.late_commands >= 100, "{served:?}");
    assert_eq!(served.ticks + served.late_commands, 200, "{served:?}");
}
