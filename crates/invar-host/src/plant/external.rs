//! A plant in another process or a real arm, over the external-plant protocol
//! (`docs/external-plant.md`, `invar-plant-link`): the host's side of a session. The plant owns
//! time: a step sends the command answering the last state and waits for the next one, each
//! wait at most the deadline; a deadline that passes is counted, a later state's sequence
//! number says how many states went unanswered, and silence beyond the timeout ends the
//! session. What the host does about misses is the fault policy's (`sim/fault.rs`). Poses
//! the plant does not send come from the URDF's kinematics at its q. Nothing here allocates
//! after the session starts, but an error's message.

use crate::error::HostError;
use crate::measure::histogram::Histogram;
use invar_abi::MAX_DOF;
use invar_plant_link::{Command, CommandMode, Endpoint, EndpointAddress, Hello, MAX_JOINTS, Message, State, carries};
use invar_robot::{Robot, SerialChain};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::time::{Duration, Instant};

/// What a session starts from: where the plant is and what the host expects of it.
pub(crate) struct Connect<'a> {
    /// `unix:PATH` or `udp:HOST:PORT`.
    pub(crate) address: &'a str,
    /// The robot and chain the host was built from (for poses the plant does not send).
    pub(crate) robot: &'a Robot,
    pub(crate) chain: &'a SerialChain,
    /// The host's tick (s): the plant must step by it between states.
    pub(crate) dt: f64,
    /// The longest wait for one state before it counts as missed.
    pub(crate) deadline: Duration,
    /// The longest silence before the session ends (also the wait for the Welcome and the
    /// first state).
    pub(crate) timeout: Duration,
    /// Missed states in a row after which the host brakes (`[plant] max_missed`; the fault
    /// policy reads it).
    pub(crate) max_missed: u64,
    /// What the commands carry.
    pub(crate) mode: CommandMode,
    /// Whether the commands carry a force on the tool (the scene's operators push).
    pub(crate) tool_force: bool,
}

/// What one step brought.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Exchange {
    /// The next state the plant sent: `missed` states before it went unanswered (its
    /// sequence number jumped), `waits` deadlines passed while the host waited for it.
    Next { missed: u64, waits: u64 },
    /// No more states: the plant said Bye, broke the protocol or was silent beyond the
    /// timeout ([`External::ended`] says which).
    Ended,
}

impl Exchange {
    /// The next state, on time: rapier's every step, an external plant's as it should be.
    pub(crate) const ON_TIME: Exchange = Exchange::Next { missed: 0, waits: 0 };
}

/// A session with an external plant, at its last state.
pub struct External {
    endpoint: Endpoint,
    n: usize,
    /// What the plant's states carry (`carries` bits).
    carries: u16,
    /// The last state received.
    state: State,
    /// Every body's pose at that state.
    poses: [Isometry3<f64>; MAX_DOF + 1],
    robot: Robot,
    chain: SerialChain,
    /// The next command's values, in `mode`.
    values: [f64; MAX_JOINTS],
    mode: CommandMode,
    /// The force on the tool the next command carries (with operators), and the one the last
    /// carried.
    force: Option<[f64; 3]>,
    sent_force: [f64; 3],
    deadline: Duration,
    timeout: Duration,
    max_missed: u64,
    /// The largest difference between the plant's first q and the scene's `initial_q`.
    start_offset: f64,
    /// Per joint, the URDF's position range and speed limit, within which position and
    /// velocity commands are held.
    limits: [(f64, f64, f64); MAX_JOINTS],
    /// Position or velocity commands with some joint held at its limit.
    clamped: u64,
    states: u64,
    missed: u64,
    waits: u64,
    stale: u64,
    /// Missed states and passed deadlines since the last state on time.
    in_row: u64,
    round_trip_us: Histogram,
    /// When the last state came.
    received: Instant,
    response_us: Histogram,
    ended: Option<String>,
    said_bye: bool,
}

impl External {
    /// Connects, says Hello (the chain's joint count, `dt`, the command mode), checks the
    /// plant's Welcome (the same joint count and step, velocities in its states) and waits for
    /// its first state.
    pub(crate) fn connect(c: &Connect<'_>) -> Result<External, HostError> {
        let link = |message: String| HostError::Link {
            address: c.address.to_string(),
            message,
        };
        let address: EndpointAddress = c
            .address
            .parse()
            .map_err(|e: invar_plant_link::TransportError| link(e.to_string()))?;
        let mut endpoint = Endpoint::connect(&address).map_err(|e| link(e.to_string()))?;
        let n = c.chain.dof();
        endpoint
            .send(&Message::Hello(Hello {
                joints: n,
                dt: c.dt,
                mode: c.mode,
                tool_force: c.tool_force,
            }))
            .map_err(|e| link(e.to_string()))?;
        let welcome = match endpoint.recv(Some(c.timeout)).map_err(|e| link(e.to_string()))? {
            Some(Message::Welcome(w)) => w,
            Some(Message::Bye { .. }) => return Err(link("the plant refused the session (Bye)".into())),
            Some(m) => return Err(link(format!("a Welcome expected, got a {:?}", m.kind()))),
            None => return Err(link(format!("no Welcome within {:?}", c.timeout))),
        };
        let bye = |endpoint: &mut Endpoint, why: String| {
            let _ = endpoint.send(&Message::Bye { seq: 0 });
            Err(link(why))
        };
        if welcome.joints != n {
            return bye(
                &mut endpoint,
                format!("the plant has {} joints, the scene's chain {n}", welcome.joints),
            );
        }
        if (welcome.dt - c.dt).abs() > 1e-12 * c.dt {
            return bye(
                &mut endpoint,
                format!(
                    "the plant steps {} s between states, the scene ticks every {} s",
                    welcome.dt, c.dt
                ),
            );
        }
        if welcome.carries & carries::VELOCITY == 0 {
            return bye(
                &mut endpoint,
                "the plant's states carry no joint velocities (flag bit 0): the host needs them, \
                 as a plant's own estimate if it has no sensor"
                    .into(),
            );
        }
        let state = match endpoint.recv(Some(c.timeout)).map_err(|e| link(e.to_string()))? {
            Some(Message::State(s)) => s,
            Some(m) => return Err(link(format!("a first State expected, got a {:?}", m.kind()))),
            None => return Err(link(format!("no first state within {:?}", c.timeout))),
        };
        let mut plant = External {
            endpoint,
            n,
            carries: welcome.carries,
            state,
            poses: [Isometry3::identity(); MAX_DOF + 1],
            robot: c.robot.clone(),
            chain: c.chain.clone(),
            values: [0.0; MAX_JOINTS],
            mode: c.mode,
            force: c.tool_force.then_some([0.0; 3]),
            sent_force: [0.0; 3],
            deadline: c.deadline,
            timeout: c.timeout,
            max_missed: c.max_missed,
            start_offset: 0.0,
            limits: std::array::from_fn(|k| match c.chain.joints.get(k) {
                Some(&j) => {
                    let l = &c.robot.joints[j].limits;
                    (l.lower, l.upper, l.velocity)
                }
                None => (f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY),
            }),
            clamped: 0,
            states: 1,
            missed: 0,
            waits: 0,
            stale: 0,
            in_row: 0,
            round_trip_us: Histogram::new(),
            received: Instant::now(),
            response_us: Histogram::new(),
            ended: None,
            said_bye: false,
        };
        if let Err(why) = plant.accept(state) {
            return bye(&mut plant.endpoint, why);
        }
        Ok(plant)
    }

    /// Takes `s` as the plant's state: its joint count checked, its poses (or the URDF's at
    /// its q).
    fn accept(&mut self, s: State) -> Result<(), String> {
        let n = self.n;
        if s.joints != n || s.qd.is_none() {
            return Err(format!(
                "state {} has {} joints{}; {n} with velocities expected",
                s.seq,
                s.joints,
                if s.qd.is_none() { " and no velocities" } else { "" }
            ));
        }
        match &s.poses {
            Some(poses) => {
                for (b, p) in poses.iter().enumerate().take(n + 1) {
                    let r = Quaternion::new(p[3], p[4], p[5], p[6]);
                    if (r.norm() - 1.0).abs() > 1e-6 {
                        return Err(format!(
                            "state {}: body {b}'s orientation is not a unit quaternion (norm {})",
                            s.seq,
                            r.norm()
                        ));
                    }
                    self.poses[b] =
                        Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), UnitQuaternion::new_unchecked(r));
                }
            }
            None => self.chain.body_poses(&self.robot, &s.q[..n], &mut self.poses),
        }
        self.state = s;
        Ok(())
    }

    /// Sends the torques set as the command answering the last state, then waits for the next
    /// state (each wait at most the deadline, all of them at most the timeout).
    pub(crate) fn exchange(&mut self) -> Exchange {
        if self.ended.is_some() {
            return Exchange::Ended;
        }
        let command = Message::Command(Command {
            seq: self.state.seq,
            time: self.state.time,
            mode: self.mode,
            joints: self.n,
            values: self.values,
            tool_force: self.force,
        });
        if let Err(e) = self.endpoint.send(&command) {
            return self.end(e.to_string());
        }
        let sent = Instant::now();
        self.sent_force = self.force.unwrap_or_default();
        self.response_us
            .record(sent.saturating_duration_since(self.received).as_secs_f64() * 1e6);
        let mut waits = 0;
        loop {
            match self.endpoint.recv(Some(self.deadline)) {
                Ok(Some(Message::State(s))) if s.seq > self.state.seq => {
                    let last = self.state.seq;
                    if let Err(why) = self.accept(s) {
                        return self.end(why);
                    }
                    self.received = Instant::now();
                    self.round_trip_us
                        .record(self.received.saturating_duration_since(sent).as_secs_f64() * 1e6);
                    // A plant on its own clock may have sent more while the host was late:
                    // the newest is answered, the ones before it are missed.
                    if let Some(ended) = self.newest() {
                        return ended;
                    }
                    let missed = self.state.seq - last - 1;
                    self.states += 1;
                    self.missed += missed;
                    self.waits += waits;
                    self.in_row = match missed.max(waits) {
                        0 => 0,
                        m => self.in_row + m,
                    };
                    return Exchange::Next { missed, waits };
                }
                Ok(Some(Message::State(_))) => self.stale += 1,
                Ok(Some(Message::Bye { .. })) => {
                    self.said_bye = true;
                    return self.end(format!(
                        "the plant ended the session (Bye) after state {}",
                        self.state.seq
                    ));
                }
                Ok(Some(m)) => return self.end(format!("a {:?} from the plant in a session", m.kind())),
                Ok(None) => {
                    waits += 1;
                    if sent.elapsed() >= self.timeout {
                        self.waits += waits;
                        return self.end(format!(
                            "no state for {:.3} s after state {} (timeout {:?})",
                            sent.elapsed().as_secs_f64(),
                            self.state.seq,
                            self.timeout
                        ));
                    }
                }
                Err(e) => return self.end(e.to_string()),
            }
        }
    }

    /// Takes the newest of the states already waiting, if any; `Some(Ended)` when a Bye or a
    /// broken message was among them.
    fn newest(&mut self) -> Option<Exchange> {
        loop {
            match self.endpoint.recv(Some(Duration::ZERO)) {
                Ok(None) => return None,
                Ok(Some(Message::State(s))) if s.seq > self.state.seq => {
                    if let Err(why) = self.accept(s) {
                        return Some(self.end(why));
                    }
                }
                Ok(Some(Message::State(_))) => self.stale += 1,
                Ok(Some(Message::Bye { .. })) => {
                    self.said_bye = true;
                    return Some(self.end(format!(
                        "the plant ended the session (Bye) after state {}",
                        self.state.seq
                    )));
                }
                Ok(Some(m)) => return Some(self.end(format!("a {:?} from the plant in a session", m.kind()))),
                Err(e) => return Some(self.end(e.to_string())),
            }
        }
    }

    fn end(&mut self, why: String) -> Exchange {
        self.ended = Some(why);
        Exchange::Ended
    }

    /// Ends the session: the host's Bye, once (not after the plant's own).
    pub(crate) fn finish(&mut self) {
        if !self.said_bye {
            self.said_bye = true;
            let _ = self.endpoint.send(&Message::Bye { seq: self.state.seq });
        }
    }

    /// The torques the next command carries (torque mode).
    pub(crate) fn set_torques(&mut self, tau: &[f64]) {
        self.values[..self.n].copy_from_slice(&tau[..self.n]);
    }

    /// The next command of a position or velocity mode: from the sensed (`q`, `q̇`) and the
    /// acceleration `qdd` the torques give, one tick of semi-implicit Euler (q̇ + q̈ dt, then
    /// q + that · dt), held within the URDF's speed limit and position range (a velocity such
    /// that the next position stays in the range; a command held is counted:
    /// [`External::clamped`]).
    pub(crate) fn set_motion(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], dt: f64) {
        let mut held = false;
        for k in 0..self.n {
            let (lower, upper, speed) = self.limits[k];
            let free = qd[k] + qdd[k] * dt;
            let v = if speed > 0.0 { free.clamp(-speed, speed) } else { free };
            let (value, unheld) = match self.mode {
                // A speed that keeps the next position within the range, too.
                CommandMode::Velocity if lower <= upper => (v.clamp((lower - q[k]) / dt, (upper - q[k]) / dt), free),
                CommandMode::Velocity => (v, free),
                // A range that is not one (NaN) is left alone; the URDF's reader refuses those.
                _ if lower <= upper => ((q[k] + v * dt).clamp(lower, upper), q[k] + free * dt),
                _ => (q[k] + v * dt, q[k] + free * dt),
            };
            held |= value != unheld;
            self.values[k] = value;
        }
        self.clamped += u64::from(held);
    }

    /// Position or velocity commands with some joint held at the URDF's speed limit or
    /// position range.
    pub fn clamped(&self) -> u64 {
        self.clamped
    }

    /// The force on the tool the next command carries (N, world frame); nothing when the
    /// session carries none.
    pub(crate) fn set_tool_force(&mut self, force: [f64; 3]) {
        if let Some(f) = &mut self.force {
            *f = force;
        }
    }

    /// What the commands carry.
    pub fn mode(&self) -> CommandMode {
        self.mode
    }

    /// The plant's address.
    pub fn address(&self) -> &str {
        self.endpoint.address()
    }

    /// Movable joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// The last state's time (s).
    pub fn time(&self) -> f64 {
        self.state.time
    }

    /// The last state's sequence number: the plant's steps since the session began.
    pub fn seq(&self) -> u64 {
        self.state.seq
    }

    /// Joint positions at the last state.
    pub fn q(&self) -> &[f64] {
        &self.state.q[..self.n]
    }

    /// Joint velocities at the last state.
    pub fn qd(&self) -> &[f64] {
        match &self.state.qd {
            Some(qd) => &qd[..self.n],
            None => &[],
        }
    }

    /// The force on the tool at the last state: the plant's measurement when its states carry
    /// one, else the force the last command carried (zero without operators), as the rapier
    /// plant gives the force applied.
    pub fn tool_force(&self) -> Vector3<f64> {
        Vector3::from(self.state.force.unwrap_or(self.sent_force))
    }

    /// World pose of chain body `b` at the last state.
    pub fn body_pose(&self, b: usize) -> Isometry3<f64> {
        self.poses[b]
    }

    /// World pose of link `l` (index into the robot's links).
    pub fn link_pose(&self, l: usize) -> Isometry3<f64> {
        let (b, pose) = self.chain.link_body[l];
        self.poses[b] * pose
    }

    /// World pose of the tool frame: the last body's orientation at the tool point (as the
    /// rapier plant gives it).
    pub fn tool_pose(&self) -> Isometry3<f64> {
        let body = self.poses[self.n];
        let at = body * Point3::from(self.chain.tool.translation.vector);
        Isometry3::from_parts(Translation3::from(at.coords), body.rotation)
    }

    /// What the plant's states carry, by name.
    pub fn carries(&self) -> Vec<&'static str> {
        [
            (carries::VELOCITY, "velocity"),
            (carries::EFFORT, "effort"),
            (carries::FORCE, "force"),
            (carries::POSES, "poses"),
        ]
        .into_iter()
        .filter(|(bit, _)| self.carries & bit != 0)
        .map(|(_, name)| name)
        .collect()
    }

    /// States received (the first included).
    pub fn states(&self) -> u64 {
        self.states
    }

    /// States the plant sent that never arrived (its sequence numbers jumped).
    pub fn missed(&self) -> u64 {
        self.missed
    }

    /// Deadlines that passed while the host waited.
    pub fn waits(&self) -> u64 {
        self.waits
    }

    /// States older than the last, dropped.
    pub fn stale(&self) -> u64 {
        self.stale
    }

    /// Missed states and passed deadlines since the last state on time.
    pub fn in_row(&self) -> u64 {
        self.in_row
    }

    /// Missed states in a row after which the host brakes.
    pub fn max_missed(&self) -> u64 {
        self.max_missed
    }

    /// The largest difference between the plant's first joint positions and the scene's
    /// `initial_q` (rad or m): the run starts where the plant is.
    pub fn start_offset(&self) -> f64 {
        self.start_offset
    }

    /// Records how far the plant started from the scene's `initial_q`.
    pub(crate) fn started_from(&mut self, initial_q: &[f64]) -> f64 {
        let n = self.n;
        self.start_offset = self.state.q[..n]
            .iter()
            .zip(initial_q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        self.start_offset
    }

    /// The deadline on each state.
    pub fn deadline(&self) -> Duration {
        self.deadline
    }

    /// From sending a command to receiving the next state (µs).
    pub fn round_trip_us(&self) -> &Histogram {
        &self.round_trip_us
    }

    /// From receiving a state to sending the command answering it: the host's tick (µs).
    pub fn response_us(&self) -> &Histogram {
        &self.response_us
    }

    /// Why the session ended early, if it did.
    pub fn ended(&self) -> Option<&str> {
        self.ended.as_deref()
    }
}

impl Drop for External {
    fn drop(&mut self) {
        self.finish();
    }
}
