//! A scene's plant served over the external-plant protocol (`docs/external-plant.md`): what
//! `invar plant-server SCENE` runs. The plant is built as a run builds it (the robot and chain,
//! the initial state, `[plant]` and the obstacles, stepped `substeps` times per tick); the
//! scene's plugins, sensors and measurements are the host's side and are not run here.
//!
//! One session: the host's Hello (its joint count, tick and command mode must match the scene),
//! this side's Welcome, then the state at seq 0; each command for the current state's seq is
//! applied over one tick, and the next state sent; a Bye ends the session. In lockstep (the
//! default) each step waits for its command; paced, the plant steps on its own clock and holds
//! the last command when the next is late, as a real arm's driver does.

use super::build;
use crate::error::HostError;
use crate::scene::Scene;
use invar_plant::Plant;
use invar_plant_link::{CommandMode, Endpoint, MAX_JOINTS, Message, State, TransportError, Welcome, carries};
use nalgebra::Vector3;
use std::time::{Duration, Instant};

/// How long a server waits for the host.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServeOptions {
    /// The longest wait for the host's Hello, and then for each command, before the session
    /// ends with an error.
    pub idle: Duration,
    /// States not sent, to test a host against a plant that stops answering: `(from, count)`
    /// skips the states numbered `from` to `from + count − 1`; the plant steps through them
    /// under the last command held, one per tick of wall-clock time, as a real arm's driver
    /// goes on stepping on its own clock (a Bye meanwhile ends the session).
    pub silent: Option<(u64, u64)>,
    /// Steps on the plant's own clock, one per tick of wall-clock time from the first state,
    /// as a real arm: a command that has not come by its step is late, and the last one is
    /// held. Otherwise (lockstep) each step waits for its command.
    pub paced: bool,
}

impl Default for ServeOptions {
    fn default() -> ServeOptions {
        ServeOptions {
            idle: Duration::from_secs(30),
            silent: None,
            paced: false,
        }
    }
}

/// What a session did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Served {
    /// Ticks stepped (commands applied).
    pub ticks: u64,
    /// The plant's time at the last state sent (s).
    pub time: f64,
    /// Commands for an earlier state than the current one, dropped.
    pub stale_commands: u64,
    /// States not sent ([`ServeOptions::silent`]).
    pub silent_states: u64,
    /// Paced: steps taken before the command for their state came, under the last one held.
    pub late_commands: u64,
}

fn link(endpoint: &Endpoint, message: impl Into<String>) -> HostError {
    HostError::Link {
        address: endpoint.address().to_string(),
        message: message.into(),
    }
}

fn transport(endpoint: &Endpoint, e: TransportError) -> HostError {
    link(endpoint, e.to_string())
}

/// The plant's state as a message: positions, velocities and every body's pose.
fn state_of(plant: &Plant, n: usize, seq: u64) -> State {
    let mut s = State {
        seq,
        time: plant.time(),
        joints: n,
        q: [0.0; MAX_JOINTS],
        qd: Some([0.0; MAX_JOINTS]),
        effort: None,
        force: None,
        poses: Some([[0.0; 7]; MAX_JOINTS + 1]),
    };
    s.q[..n].copy_from_slice(&plant.q()[..n]);
    if let Some(qd) = &mut s.qd {
        qd[..n].copy_from_slice(&plant.qd()[..n]);
    }
    if let Some(poses) = &mut s.poses {
        for (b, p) in poses.iter_mut().enumerate().take(n + 1) {
            let pose = plant.body_pose(b);
            let (t, r) = (pose.translation.vector, pose.rotation);
            *p = [t.x, t.y, t.z, r.w, r.i, r.j, r.k];
        }
    }
    s
}

/// Serves the plant of `scene` to one host over `endpoint` (bound by the caller), until the
/// host's Bye. Refuses a host whose joint count, tick or command mode differs from the scene's;
/// ends with an error when the host is silent for `options.idle`. A command's force on the tool
/// (the host's operators) is applied over its step at the tool point.
pub fn serve_plant(scene: &Scene, endpoint: &mut Endpoint, options: &ServeOptions) -> Result<Served, HostError> {
    let f = &scene.file;
    let (mut plant, substeps, n) = build::plant(scene)?;
    let wait = Some(options.idle);

    let hello = match endpoint.recv(wait).map_err(|e| transport(endpoint, e))? {
        Some(Message::Hello(h)) => h,
        Some(m) => return Err(link(endpoint, format!("a Hello expected first, got a {:?}", m.kind()))),
        None => {
            return Err(link(
                endpoint,
                format!("no Hello from the host within {:?}", options.idle),
            ));
        }
    };
    let refuse = |endpoint: &mut Endpoint, why: String| {
        let _ = endpoint.send(&Message::Bye { seq: 0 });
        Err(link(endpoint, why))
    };
    if hello.joints != n {
        return refuse(
            endpoint,
            format!("the host has {} joints, the scene's chain {n}", hello.joints),
        );
    }
    if (hello.dt - f.dt).abs() > 1e-12 * f.dt {
        return refuse(
            endpoint,
            format!("the host ticks every {} s, the scene every {} s", hello.dt, f.dt),
        );
    }
    if hello.mode != CommandMode::Torque {
        return refuse(
            endpoint,
            format!("{:?} commands: plant-server takes torques", hello.mode),
        );
    }
    let welcome = Welcome {
        joints: n,
        dt: f.dt,
        carries: carries::VELOCITY | carries::POSES,
    };
    endpoint
        .send(&Message::Welcome(welcome))
        .map_err(|e| transport(endpoint, e))?;

    let plant = &mut plant;
    let mut served = Served {
        ticks: 0,
        time: plant.time(),
        stale_commands: 0,
        silent_states: 0,
        late_commands: 0,
    };
    let silent = |seq: u64| {
        options
            .silent
            .is_some_and(|(from, count)| seq >= from && seq - from < count)
    };
    let tick = Duration::from_secs_f64(f.dt);
    let start = Instant::now();
    let mut heard = Instant::now();
    let mut seq = 0u64;
    loop {
        let sent = !silent(seq);
        if sent {
            endpoint
                .send(&Message::State(state_of(plant, n, seq)))
                .map_err(|e| transport(endpoint, e))?;
        }
        // When the next step is taken: on the plant's own clock (paced), else when the command
        // comes (a state not sent: a tick of wall-clock time later).
        let step_at = if options.paced {
            Some(start + Duration::from_secs_f64(f.dt * (seq + 1) as f64))
        } else {
            (!sent).then(|| Instant::now() + tick)
        };
        let mut command = None;
        loop {
            let wait = step_at.map_or(options.idle, |at| at.saturating_duration_since(Instant::now()));
            match endpoint.recv(Some(wait)).map_err(|e| transport(endpoint, e))? {
                Some(Message::Command(c)) if c.seq < seq || (c.seq == seq && !sent) => {
                    served.stale_commands += 1;
                    heard = Instant::now();
                }
                Some(Message::Command(c)) if c.seq == seq => {
                    if c.joints != n || c.mode != CommandMode::Torque {
                        return Err(link(
                            endpoint,
                            format!(
                                "a {:?} command for {} joints; torques for {n} expected",
                                c.mode, c.joints
                            ),
                        ));
                    }
                    command = Some((c.values, c.tool_force));
                    heard = Instant::now();
                    if step_at.is_none() {
                        break;
                    }
                }
                Some(Message::Command(c)) => {
                    return Err(link(
                        endpoint,
                        format!("a command for state {}, ahead of the last state sent ({seq})", c.seq),
                    ));
                }
                Some(Message::Bye { .. }) => return Ok(served),
                Some(m) => return Err(link(endpoint, format!("a {:?} in a session", m.kind()))),
                None if step_at.is_some() => break,
                None => {}
            }
            if heard.elapsed() >= options.idle {
                return Err(link(
                    endpoint,
                    format!("no command for state {seq} within {:?}", options.idle),
                ));
            }
            if step_at.is_some_and(|at| Instant::now() >= at) {
                break;
            }
        }
        match command {
            Some((values, force)) => {
                plant.set_torques(&values[..n]);
                plant.set_tool_force(force.map_or(Vector3::zeros(), Vector3::from));
                served.ticks += 1;
            }
            // The last torques held, as a real arm's driver holds them.
            None if sent => served.late_commands += 1,
            None => served.silent_states += 1,
        }
        for _ in 0..substeps {
            plant.step();
        }
        seq += 1;
        served.time = plant.time();
    }
}
