//! `[plant] kind = "external"`: a scene run against a plant served in a thread of this process
//! (`invar_host::serve_plant`; the separate process is `invar-cli`'s `plant_server_cli.rs`).
//! After missed states the host brakes the arm to rest; poses a plant does not send come from
//! the URDF and give the in-process clearance; a plant that does not match the scene, or is
//! not there, is refused with why, as are keys and options an external plant cannot take.

use crate::common::scratch_dir;
use invar_host::{Override, RunOptions, Scene, ServeOptions, Served, Simulation, serve_plant};
use invar_plant_link::{Endpoint, EndpointAddress, Message, Welcome, carries};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenes/{name}.toml"))
}

/// A socket address short enough for a Unix address (108 bytes), one per call.
fn socket() -> EndpointAddress {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    EndpointAddress::Unix(std::env::temp_dir().join(format!("invar-ep-{}-{n}.sock", std::process::id())))
}

/// Binds `address` and serves `scene`'s plant on it in a thread.
fn serve(scene: &Path, address: &EndpointAddress, silent: Option<(u64, u64)>) -> JoinHandle<Result<Served, String>> {
    let scene = Scene::load(scene).unwrap();
    let mut endpoint = Endpoint::bind(address).unwrap();
    let options = ServeOptions {
        idle: Duration::from_secs(60),
        silent,
        ..ServeOptions::default()
    };
    std::thread::spawn(move || serve_plant(&scene, &mut endpoint, &options).map_err(|e| e.to_string()))
}

/// `scene` with the overrides that run it against the plant at `address`, and `more`.
fn against(scene: &Path, address: &EndpointAddress, more: &[&str]) -> Result<Scene, invar_host::HostError> {
    let mut sets = vec![
        "plant.kind=\"external\"".to_string(),
        format!("plant.address=\"{address}\""),
    ];
    sets.extend(more.iter().map(|s| s.to_string()));
    let overrides: Vec<Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
    Scene::load_with(scene, &overrides)
}

fn options() -> RunOptions {
    RunOptions::default()
}

/// The tool's speed after every tick of a run of `scene`.
fn speeds(sim: Simulation) -> (Vec<f64>, invar_host::Report) {
    let mut v = Vec::new();
    let report = sim.run_observed(
        |_, _| {},
        |s| {
            let t = s.frame().tool_velocity;
            v.push((t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt());
        },
    );
    (v, report)
}

#[test]
fn after_missed_states_the_host_brakes_the_arm_to_rest() {
    let path = shipped("trajectory_supervision");
    // In process: the arm still moves a second after tick 4000.
    let (free, _) = speeds(Simulation::new(&Scene::load(&path).unwrap(), &options()).unwrap());
    // Against a plant that sends no state for states 4000 to 4199 (stepping them under the
    // last torques held), three misses allowed; the sequence numbers count the 200 whatever
    // the deadline, set where no stall of a loaded machine reaches it three times in a row.
    let address = socket();
    let server = serve(&path, &address, Some((4000, 200)));
    let scene = against(&path, &address, &["plant.deadline_ms=300", "plant.timeout_s=60"]).unwrap();
    let (braked, report) = speeds(Simulation::new(&scene, &options()).unwrap());
    let served = server.join().unwrap().unwrap();
    assert_eq!(served.silent_states, 200);
    let session = report.plant.as_ref().unwrap();
    assert_eq!((session.missed_states, session.braked_from_tick), (200, Some(3999)));
    assert_eq!(report.faults.len(), 1);
    assert_eq!(report.faults[0].plugin, "plant");
    // Up to the silence the two runs are one (the same plant, the same torques).
    assert_eq!(free[..3999], braked[..3999]);
    // Braking at −ẋ/0.1 s from the first state after it: a second later (tick 3999 + 2000,
    // ten time constants) the tool is at rest to about e⁻¹⁰ (4.5e-5) of its speed before the
    // silence (measured 5.8e-5), while the free run is still moving; and it stays at rest.
    let (at_brake, later) = (braked[3999], braked[3999 + 2000]);
    assert!(at_brake > 1e-2, "{at_brake}");
    assert!(
        later < 2e-4 * at_brake,
        "{later} m/s a second after braking from {at_brake} m/s"
    );
    assert!(free[3999 + 200 + 2000] > 0.1 * at_brake, "{}", free[3999 + 200 + 2000]);
    assert!(braked.last().unwrap() < &1e-6, "{:?}", braked.last());
    // Within the rows all the while.
    assert!(report.max_violation_m < 1e-6, "{}", report.max_violation_m);
}

/// A plant between the host and `server` that passes everything on but the poses: the host
/// then takes every body's pose from the URDF at the plant's q.
fn strip_poses(front: EndpointAddress, server: EndpointAddress) -> JoinHandle<()> {
    let mut host = Endpoint::bind(&front).unwrap();
    std::thread::spawn(move || {
        let wait = Some(Duration::from_secs(60));
        let mut plant = Endpoint::connect(&server).unwrap();
        loop {
            match host.recv(wait).unwrap() {
                Some(m @ Message::Bye { .. }) => {
                    plant.send(&m).unwrap();
                    return;
                }
                Some(m) => plant.send(&m).unwrap(),
                None => return,
            }
            let answer = match plant.recv(wait).unwrap() {
                Some(Message::Welcome(w)) => Message::Welcome(Welcome {
                    carries: w.carries & !carries::POSES,
                    ..w
                }),
                Some(Message::State(mut s)) => {
                    s.poses = None;
                    Message::State(s)
                }
                Some(m) => m,
                None => return,
            };
            host.send(&answer).unwrap();
            // The first state follows the Welcome unasked.
            if let Message::Welcome(_) = answer {
                let Some(Message::State(mut s)) = plant.recv(wait).unwrap() else {
                    panic!("no first state")
                };
                s.poses = None;
                host.send(&Message::State(s)).unwrap();
            }
        }
    })
}

#[test]
fn poses_the_plant_does_not_send_come_from_the_urdf_and_give_the_same_clearance() {
    let path = shipped("panda_obstacles");
    let inside = invar_host::run_scene(&path, &options()).unwrap();
    let (front, back) = (socket(), socket());
    let server = serve(&path, &back, None);
    let proxy = strip_poses(front.clone(), back);
    let scene = against(&path, &front, &["plant.deadline_ms=2000", "plant.timeout_s=60"]).unwrap();
    let outside = Simulation::new(&scene, &options()).unwrap().run(|_, _| {});
    proxy.join().unwrap();
    server.join().unwrap().unwrap();
    assert_eq!(outside.plant.as_ref().unwrap().carries, ["velocity"]);
    // The same motion (q and q̇ pass unchanged): the rows agree to the bit.
    assert_eq!(inside.constraints, outside.constraints);
    assert_eq!(inside.joint_limits, outside.joint_limits);
    // The clearance on the URDF's poses: the same pairs and minima to rounding.
    assert_eq!(inside.clearance.len(), outside.clearance.len());
    assert!(!inside.clearance.is_empty());
    for (a, b) in inside.clearance.iter().zip(&outside.clearance) {
        assert_eq!((&a.link, &a.obstacle), (&b.link, &b.obstacle));
        assert!((a.min_distance_m - b.min_distance_m).abs() < 1e-12, "{a:?} {b:?}");
    }
    let (a, b) = (inside.min_clearance_m.unwrap(), outside.min_clearance_m.unwrap());
    assert!((a - b).abs() < 1e-12, "{a} {b}");
    // rapier's contacts are the in-process plant's alone.
    assert_eq!(outside.contact_steps, 0);
    assert!(outside.max_penetration_m.is_none());
}

/// A plant that answers a Hello with `welcome` (and then nothing).
fn fake_plant(address: &EndpointAddress, welcome: Welcome) -> JoinHandle<()> {
    let mut plant = Endpoint::bind(address).unwrap();
    std::thread::spawn(move || {
        if let Ok(Some(Message::Hello(_))) = plant.recv(Some(Duration::from_secs(60))) {
            let _ = plant.send(&Message::Welcome(welcome));
            let _ = plant.recv(Some(Duration::from_secs(5)));
        }
    })
}

fn refusal(scene: &Scene) -> String {
    match Simulation::new(scene, &options()) {
        Ok(_) => panic!("the scene ran"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_plant_that_does_not_match_the_scene_is_refused_with_why() {
    let path = shipped("trajectory_supervision");
    let good = Welcome {
        joints: 3,
        dt: 0.0005,
        carries: carries::VELOCITY,
    };
    for (welcome, why) in [
        (
            Welcome { joints: 2, ..good },
            "the plant has 2 joints, the scene's chain 3",
        ),
        (
            Welcome { dt: 0.001, ..good },
            "the plant steps 0.001 s between states, the scene ticks every 0.0005 s",
        ),
        (Welcome { carries: 0, ..good }, "carry no joint velocities"),
    ] {
        let address = socket();
        let plant = fake_plant(&address, welcome);
        let message = refusal(&against(&path, &address, &["plant.timeout_s=10"]).unwrap());
        plant.join().unwrap();
        assert!(message.contains(why), "{message}");
        assert!(message.contains(&address.to_string()), "{message}");
    }
    // Nobody there.
    let address = socket();
    let message = refusal(&against(&path, &address, &[]).unwrap());
    assert!(message.contains("connecting to"), "{message}");
}

#[test]
fn what_an_external_plant_cannot_take_is_refused_with_why() {
    let address = socket();
    // --realtime paces the in-process plant only.
    let scene = against(&shipped("trajectory_supervision"), &address, &[]).unwrap();
    let realtime = RunOptions {
        realtime: true,
        ..options()
    };
    let message = Simulation::new(&scene, &realtime).err().unwrap().to_string();
    assert!(message.contains("--realtime"), "{message}");

    let dir = scratch_dir();
    let path = dir.join("external.toml");
    let write = |plant: &str| {
        std::fs::write(
            &path,
            format!(
                "robot = \"{}\"\ndt = 0.0005\nduration = 1.0\ninitial_q = [0.7, 0.8, -1.8]\n[plant]\n{plant}\n",
                crate::common::urdf()
            ),
        )
        .unwrap();
        Scene::load(&path).err().map(|e| e.to_string()).unwrap_or_default()
    };
    let missing = write("kind = \"external\"");
    assert!(
        missing.contains("needs plant.address") && missing.contains(":6:"),
        "{missing}"
    );
    let bad = write("kind = \"external\"\naddress = \"tcp:1.2.3.4:5\"");
    assert!(
        bad.contains("plant.address") && bad.contains("`unix:PATH` or `udp:HOST:PORT`") && bad.contains(":7:"),
        "{bad}"
    );
    // The external keys are range-checked whatever the kind (with rapier they are not used,
    // so that `--set plant.kind="rapier"` alone runs a scene written for an external plant).
    let stray = write("deadline_ms = -5.0");
    assert!(stray.contains("plant.deadline_ms") && stray.contains(":6:"), "{stray}");
    assert_eq!(write("address = \"unix:/tmp/x\"\ndeadline_ms = 5.0"), "");
    let zero = write("kind = \"external\"\naddress = \"unix:/tmp/x\"\nmax_missed = 0");
    assert!(zero.contains("plant.max_missed") && zero.contains(":8:"), "{zero}");
}

/// An ideal position- or velocity-controlled arm of `n` joints from `q0`: it reaches each
/// commanded position (or moves at each commanded velocity) exactly by its next state.
fn ideal_motion_plant(address: &EndpointAddress, q0: [f64; 3], dt: f64) -> JoinHandle<u64> {
    use invar_plant_link::{CommandMode, MAX_JOINTS, State};
    let mut plant = Endpoint::bind(address).unwrap();
    std::thread::spawn(move || {
        let wait = Some(Duration::from_secs(60));
        let Some(Message::Hello(hello)) = plant.recv(wait).unwrap() else {
            panic!("no Hello")
        };
        let n = hello.joints;
        plant
            .send(&Message::Welcome(Welcome {
                joints: n,
                dt,
                carries: carries::VELOCITY,
            }))
            .unwrap();
        let mut s = State {
            seq: 0,
            time: 0.0,
            joints: n,
            q: [0.0; MAX_JOINTS],
            qd: Some([0.0; MAX_JOINTS]),
            effort: None,
            force: None,
            poses: None,
        };
        s.q[..3].copy_from_slice(&q0);
        plant.send(&Message::State(s)).unwrap();
        loop {
            match plant.recv(wait).unwrap() {
                Some(Message::Command(c)) => {
                    assert_eq!((c.mode, c.seq), (hello.mode, s.seq));
                    let qd = s.qd.as_mut().unwrap();
                    for k in 0..n {
                        let (q, v) = match c.mode {
                            CommandMode::Position => (c.values[k], (c.values[k] - s.q[k]) / dt),
                            _ => (s.q[k] + c.values[k] * dt, c.values[k]),
                        };
                        s.q[k] = q;
                        qd[k] = v;
                    }
                    s.seq += 1;
                    s.time = s.seq as f64 * dt;
                    plant.send(&Message::State(s)).unwrap();
                }
                Some(Message::Bye { .. }) => return s.seq,
                m => panic!("{m:?}"),
            }
        }
    })
}

#[test]
fn an_arm_that_takes_positions_or_velocities_is_supervised_through_the_model() {
    for command in ["position", "velocity"] {
        let mode = format!("plant.command=\"{command}\"");
        let run = |name: &str| {
            let address = socket();
            let plant = ideal_motion_plant(&address, [0.7, 0.8, -1.8], 0.0005);
            let scene = against(
                &shipped(name),
                &address,
                &[&mode, "plant.deadline_ms=2000", "plant.timeout_s=60"],
            )
            .unwrap();
            let report = Simulation::new(&scene, &options()).unwrap().run(|_, _| {});
            assert_eq!(plant.join().unwrap(), 30_000);
            report
        };
        let supervised = run("trajectory_supervision");
        let free = run("trajectory_passthrough");
        assert_eq!(supervised.plant.as_ref().unwrap().command, command);
        assert!(
            supervised
                .fidelity
                .modelled
                .iter()
                .any(|m| m.starts_with(&format!("{command} commands"))),
            "{:?}",
            supervised.fidelity
        );
        // The arm follows the integrated command exactly, as the model predicts: the sector holds
        // as in process (measured 1.63e-9 m in both modes), where the unsupervised run leaves it
        // by 6 cm.
        assert!(
            supervised.max_violation_m < 5e-9,
            "{command}: {}",
            supervised.max_violation_m
        );
        assert!(free.max_violation_m > 0.05, "{command}: {}", free.max_violation_m);
        assert!(supervised.faults.is_empty(), "{:?}", supervised.faults);
    }
}

#[test]
fn a_plant_that_says_bye_ends_the_run_once_however_often_it_is_stepped() {
    use invar_plant_link::{MAX_JOINTS, State};
    let address = socket();
    let mut plant = Endpoint::bind(&address).unwrap();
    let server = std::thread::spawn(move || {
        let wait = Some(Duration::from_secs(60));
        assert!(matches!(plant.recv(wait).unwrap(), Some(Message::Hello(_))));
        let welcome = Welcome {
            joints: 3,
            dt: 0.0005,
            carries: carries::VELOCITY,
        };
        plant.send(&Message::Welcome(welcome)).unwrap();
        let mut s = State {
            seq: 0,
            time: 0.0,
            joints: 3,
            q: [0.0; MAX_JOINTS],
            qd: Some([0.0; MAX_JOINTS]),
            effort: None,
            force: None,
            poses: None,
        };
        s.q[..3].copy_from_slice(&[0.7, 0.8, -1.8]);
        plant.send(&Message::State(s)).unwrap();
        assert!(matches!(plant.recv(wait).unwrap(), Some(Message::Command(_))));
        plant.send(&Message::Bye { seq: 0 }).unwrap();
    });
    let scene = against(
        &shipped("trajectory_supervision"),
        &address,
        &["plant.deadline_ms=2000", "plant.timeout_s=60"],
    )
    .unwrap();
    let mut sim = Simulation::new(&scene, &options()).unwrap();
    for _ in 0..5 {
        sim.step();
    }
    server.join().unwrap();
    let report = sim.report(0.0);
    assert_eq!(report.faults.len(), 1, "{:?}", report.faults);
    let m = &report.faults[0].message;
    assert!(
        m.contains("ended the session (Bye) after state 0") && m.contains("the run ends at tick 0"),
        "{m}"
    );
    assert_eq!(report.ticks, 0);
}

#[test]
fn position_and_velocity_commands_are_held_within_the_urdf_s_limits() {
    // A joint PD driving the shoulder past its upper limit (1.4 rad) with gains that ask for
    // more than its 8 rad/s, unsupervised: what an arm that takes positions or velocities gets
    // is held at the URDF's range and speed.
    let path = scratch_dir().join("beyond.toml");
    std::fs::write(
        &path,
        format!(
            r#"robot = "{}"
dt = 0.0005
duration = 1.0
initial_q = [0.7, 0.8, -1.8]
[plant]
friction = [0.0, 0.0, 0.0]
[control]
supervised = "joints"
[[plugins]]
kind = "nominal"
path = "invar_plugin_joint_pd"
[plugins.config]
kp = 4000.0
target = [0.7, 2.0, -1.8]
[[plugins]]
kind = "supervisor"
path = "invar_plugin_passthrough"
"#,
            crate::common::urdf()
        ),
    )
    .unwrap();
    for command in ["position", "velocity"] {
        let address = socket();
        let plant = ideal_motion_plant(&address, [0.7, 0.8, -1.8], 0.0005);
        let mode = format!("plant.command=\"{command}\"");
        let scene = against(
            &path,
            &address,
            &[&mode, "plant.deadline_ms=2000", "plant.timeout_s=60"],
        )
        .unwrap();
        let report = Simulation::new(&scene, &options()).unwrap().run(|_, _| {});
        assert_eq!(plant.join().unwrap(), 2000);
        let session = report.plant.as_ref().unwrap();
        assert!(session.clamped_commands > 100, "{command}: {session:?}");
        // The shoulder reaches its limit and stops there; no joint beyond its speed.
        let shoulder = report.joint_limits.iter().find(|j| j.joint == "shoulder").unwrap();
        assert_eq!(shoulder.max_position_excess, Some(0.0), "{command}: {shoulder:?}");
        assert!(
            report.max_joint_speed_fraction <= 1.0 + 1e-12,
            "{command}: {}",
            report.max_joint_speed_fraction
        );
        assert!(
            report.max_joint_speed_fraction > 0.99,
            "{command}: the speed limit bound: {}",
            report.max_joint_speed_fraction
        );
    }
}
