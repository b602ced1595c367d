//! The messages and their byte layout: a 32-byte header, then the payload's f64s.
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 4 | magic `INVL` |
//! | 4 | 2 | version (u16, [`VERSION`]) |
//! | 6 | 2 | kind (u16, [`Kind`]) |
//! | 8 | 4 | length of the whole message in bytes (u32) |
//! | 12 | 2 | joints n (u16, ≤ [`MAX_JOINTS`]) |
//! | 14 | 2 | flags (u16: what a state carries, [`carries`]; a command's or hello's [`CommandMode`] in the low byte, [`TOOL_FORCE`] above it) |
//! | 16 | 8 | seq (u64) |
//! | 24 | 8 | time (f64, s: the plant's time at the state; a command repeats its state's) |

use invar_abi::MAX_DOF;

/// The first four bytes of every message.
pub const MAGIC: [u8; 4] = *b"INVL";
/// The protocol version this crate speaks; a message of another version is refused.
pub const VERSION: u16 = 1;
/// Most joints a message carries (the host's chain capacity).
pub const MAX_JOINTS: usize = MAX_DOF;
/// Bytes of the header.
pub const HEADER_BYTES: usize = 32;
/// Bytes of the largest message: a state with everything, at [`MAX_JOINTS`] joints.
pub const MAX_MESSAGE: usize = HEADER_BYTES + 8 * (3 * MAX_JOINTS + 3 + 7 * (MAX_JOINTS + 1));

/// Bit of a [`Hello`]'s and a [`Command`]'s flags, above the mode: the host's commands carry a
/// force on the tool (3 values after the n, N, world frame), to apply at the tool point over
/// the step (what an operator pushes with, in a haptic scene).
pub const TOOL_FORCE: u16 = 1 << 8;

/// The bits of a [`Hello`]'s and a [`Command`]'s flags that hold the [`CommandMode`].
const MODE_BITS: u16 = 0x00ff;

/// Bits of a [`State`]'s flags: which optional fields follow the joint positions, in this order.
pub mod carries {
    /// Joint velocities (rad/s or m/s), n values.
    pub const VELOCITY: u16 = 1 << 0;
    /// Measured joint efforts (N·m or N), n values.
    pub const EFFORT: u16 = 1 << 1;
    /// The force on the tool (N, world frame), 3 values.
    pub const FORCE: u16 = 1 << 2;
    /// Each body's world pose, the base and one per joint (n + 1 poses of 7 values: x, y, z,
    /// then the unit quaternion w, i, j, k).
    pub const POSES: u16 = 1 << 3;
    /// Every bit defined.
    pub const ALL: u16 = VELOCITY | EFFORT | FORCE | POSES;
}

/// A message's kind (header bytes 6–7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u16)]
pub enum Kind {
    /// Host → plant: the host's joint count, tick and command mode.
    Hello = 1,
    /// Plant → host: the plant accepts; its joint count, step and what its states carry.
    Welcome = 2,
    /// Plant → host: one step's state.
    State = 3,
    /// Host → plant: the answer to one state.
    Command = 4,
    /// Either way: the end of the session.
    Bye = 5,
}

impl Kind {
    fn from_raw(v: u16) -> Option<Kind> {
        [Kind::Hello, Kind::Welcome, Kind::State, Kind::Command, Kind::Bye]
            .into_iter()
            .find(|k| *k as u16 == v)
    }
}

/// What a command's values are (flags of [`Command`] and [`Hello`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u16)]
pub enum CommandMode {
    /// Joint torques (N·m; N for a prismatic joint), held over the plant's step.
    Torque = 0,
    /// Joint positions to reach by the next state (rad or m), for position-controlled arms.
    Position = 1,
    /// Joint velocities to hold until the next state (rad/s or m/s).
    Velocity = 2,
}

impl CommandMode {
    fn from_raw(v: u16) -> Option<CommandMode> {
        [CommandMode::Torque, CommandMode::Position, CommandMode::Velocity]
            .into_iter()
            .find(|m| *m as u16 == v)
    }
}

/// Host → plant, first: the session's terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hello {
    /// The host's joint count.
    pub joints: usize,
    /// The host's control tick (s); the plant steps by it between states.
    pub dt: f64,
    /// What the host's commands will be.
    pub mode: CommandMode,
    /// Whether they carry a force on the tool ([`TOOL_FORCE`]).
    pub tool_force: bool,
}

/// Plant → host, the answer to [`Hello`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welcome {
    /// The plant's joint count (must equal the host's).
    pub joints: usize,
    /// The plant's step between two states (s).
    pub dt: f64,
    /// What its states carry ([`carries`] bits).
    pub carries: u16,
}

/// Plant → host: one step's state. Fields the plant does not send are `None`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Increases by one per state from 0.
    pub seq: u64,
    /// The plant's time at this state (s).
    pub time: f64,
    /// Joints in use.
    pub joints: usize,
    /// Joint positions (`joints` used).
    pub q: [f64; MAX_JOINTS],
    /// Joint velocities.
    pub qd: Option<[f64; MAX_JOINTS]>,
    /// Measured joint efforts.
    pub effort: Option<[f64; MAX_JOINTS]>,
    /// The force on the tool (N, world frame).
    pub force: Option<[f64; 3]>,
    /// Bodies' world poses (`joints + 1` used): x, y, z, w, i, j, k.
    pub poses: Option<[[f64; 7]; MAX_JOINTS + 1]>,
}

/// Host → plant: what to apply until the next state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The `seq` of the state this command answers.
    pub seq: u64,
    /// That state's time.
    pub time: f64,
    /// What the values are.
    pub mode: CommandMode,
    /// Joints in use.
    pub joints: usize,
    /// One value per joint (`joints` used).
    pub values: [f64; MAX_JOINTS],
    /// The force on the tool to apply over the step (N, world frame), when the session's Hello
    /// said so ([`TOOL_FORCE`]).
    pub tool_force: Option<[f64; 3]>,
}

/// One message of the protocol.
// A state is 1.4 KB and the other kinds a few bytes: boxing it would allocate per message,
// and messages are decoded on the control path, which must not allocate.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Message {
    /// See [`Hello`].
    Hello(Hello),
    /// See [`Welcome`].
    Welcome(Welcome),
    /// See [`State`].
    State(State),
    /// See [`Command`].
    Command(Command),
    /// The end of the session; `seq` is the sender's last.
    Bye {
        /// The sender's last sequence number.
        seq: u64,
    },
}

/// Why bytes are not a message of this protocol (or a message does not fit a buffer).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinkError {
    /// Fewer bytes than a header, or than the header's length says.
    #[error("{got} bytes: a message needs {need}")]
    Short {
        /// Bytes received.
        got: usize,
        /// Bytes needed.
        need: usize,
    },
    /// The first four bytes are not `INVL`.
    #[error("not an Invar plant-link message (magic {0:02x?}, `INVL` expected)")]
    Magic([u8; 4]),
    /// Another protocol version.
    #[error("protocol version {found}, this side speaks {VERSION}")]
    Version {
        /// The version in the message.
        found: u16,
    },
    /// An unknown kind.
    #[error("unknown message kind {0}")]
    Kind(u16),
    /// An unknown command mode, or a command's flags with bits this version does not define.
    #[error("command flags {0:#06x}: an unknown mode or bits this version does not define")]
    Mode(u16),
    /// State flags naming fields this version does not define.
    #[error("state flags {0:#06x} name fields this version does not define")]
    Flags(u16),
    /// More joints than [`MAX_JOINTS`].
    #[error("{0} joints: at most {MAX_JOINTS}")]
    Joints(usize),
    /// The header's length is not the kind's length at its joint count and flags.
    #[error("a {kind:?} of {joints} joints is {expected} bytes; the header says {said}, {got} arrived")]
    Length {
        /// The message's kind.
        kind: Kind,
        /// Its joint count.
        joints: usize,
        /// The length it must have.
        expected: usize,
        /// The length its header gives.
        said: usize,
        /// The bytes received.
        got: usize,
    },
    /// A value that is not a finite number.
    #[error("{field} holds {value}, not a finite number")]
    NotFinite {
        /// The field (`q[2]`, `time`, …).
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// The buffer is smaller than the message.
    #[error("the buffer holds {got} bytes; the message needs {need}")]
    Buffer {
        /// The buffer's size.
        got: usize,
        /// The message's size.
        need: usize,
    },
}

/// Payload values of a state with these flags at `n` joints.
fn state_values(n: usize, flags: u16) -> usize {
    let mut v = n;
    if flags & carries::VELOCITY != 0 {
        v += n;
    }
    if flags & carries::EFFORT != 0 {
        v += n;
    }
    if flags & carries::FORCE != 0 {
        v += 3;
    }
    if flags & carries::POSES != 0 {
        v += 7 * (n + 1);
    }
    v
}

/// Writes f64s after the header, in order.
struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, v: f64) {
        self.buf[self.at..self.at + 8].copy_from_slice(&v.to_le_bytes());
        self.at += 8;
    }
    fn put_all(&mut self, v: &[f64]) {
        for &x in v {
            self.put(x);
        }
    }
}

/// Reads f64s after the header, in order, refusing non-finite values.
struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn get(&mut self, field: &'static str) -> Result<f64, LinkError> {
        let bytes: [u8; 8] = self.buf[self.at..self.at + 8].try_into().expect("length checked");
        self.at += 8;
        let value = f64::from_le_bytes(bytes);
        if value.is_finite() {
            Ok(value)
        } else {
            Err(LinkError::NotFinite { field, value })
        }
    }
    fn get_into(&mut self, field: &'static str, out: &mut [f64]) -> Result<(), LinkError> {
        for o in out {
            *o = self.get(field)?;
        }
        Ok(())
    }
}

impl Message {
    /// The message's kind.
    pub fn kind(&self) -> Kind {
        match self {
            Message::Hello(_) => Kind::Hello,
            Message::Welcome(_) => Kind::Welcome,
            Message::State(_) => Kind::State,
            Message::Command(_) => Kind::Command,
            Message::Bye { .. } => Kind::Bye,
        }
    }

    /// The header's joints, flags, seq and time, and the payload's length in values.
    fn header_fields(&self) -> (usize, u16, u64, f64, usize) {
        match self {
            Message::Hello(h) => (
                h.joints,
                h.mode as u16 | if h.tool_force { TOOL_FORCE } else { 0 },
                0,
                0.0,
                1,
            ),
            Message::Welcome(w) => (w.joints, w.carries, 0, 0.0, 1),
            Message::State(s) => {
                let flags = s.qd.map_or(0, |_| carries::VELOCITY)
                    | s.effort.map_or(0, |_| carries::EFFORT)
                    | s.force.map_or(0, |_| carries::FORCE)
                    | s.poses.map_or(0, |_| carries::POSES);
                (s.joints, flags, s.seq, s.time, state_values(s.joints, flags))
            }
            Message::Command(c) => {
                let force = c.tool_force.map_or(0, |_| TOOL_FORCE);
                (
                    c.joints,
                    c.mode as u16 | force,
                    c.seq,
                    c.time,
                    c.joints + 3 * (force != 0) as usize,
                )
            }
            Message::Bye { seq } => (0, 0, *seq, 0.0, 0),
        }
    }

    /// Writes the message into `buf`; returns its length in bytes. Allocates nothing.
    pub fn encode(&self, buf: &mut [u8]) -> Result<usize, LinkError> {
        let (joints, flags, seq, time, values) = self.header_fields();
        if joints > MAX_JOINTS {
            return Err(LinkError::Joints(joints));
        }
        let len = HEADER_BYTES + 8 * values;
        if buf.len() < len {
            return Err(LinkError::Buffer {
                got: buf.len(),
                need: len,
            });
        }
        buf[0..4].copy_from_slice(&MAGIC);
        buf[4..6].copy_from_slice(&VERSION.to_le_bytes());
        buf[6..8].copy_from_slice(&(self.kind() as u16).to_le_bytes());
        buf[8..12].copy_from_slice(&(len as u32).to_le_bytes());
        buf[12..14].copy_from_slice(&(joints as u16).to_le_bytes());
        buf[14..16].copy_from_slice(&flags.to_le_bytes());
        buf[16..24].copy_from_slice(&seq.to_le_bytes());
        buf[24..32].copy_from_slice(&time.to_le_bytes());
        let mut w = Writer { buf, at: HEADER_BYTES };
        match self {
            Message::Hello(h) => w.put(h.dt),
            Message::Welcome(x) => w.put(x.dt),
            Message::State(s) => {
                let n = s.joints;
                w.put_all(&s.q[..n]);
                if let Some(v) = &s.qd {
                    w.put_all(&v[..n]);
                }
                if let Some(v) = &s.effort {
                    w.put_all(&v[..n]);
                }
                if let Some(f) = &s.force {
                    w.put_all(f);
                }
                if let Some(p) = &s.poses {
                    for pose in &p[..=n] {
                        w.put_all(pose);
                    }
                }
            }
            Message::Command(c) => {
                w.put_all(&c.values[..c.joints]);
                if let Some(f) = &c.tool_force {
                    w.put_all(f);
                }
            }
            Message::Bye { .. } => {}
        }
        debug_assert_eq!(w.at, len);
        Ok(len)
    }

    /// Reads one message from `buf` (exactly one datagram). Allocates nothing; refuses a
    /// message of another version, a length that does not match its kind, joints beyond
    /// [`MAX_JOINTS`] and non-finite values, each with why.
    pub fn decode(buf: &[u8]) -> Result<Message, LinkError> {
        if buf.len() < HEADER_BYTES {
            return Err(LinkError::Short {
                got: buf.len(),
                need: HEADER_BYTES,
            });
        }
        let u16_at = |i: usize| u16::from_le_bytes([buf[i], buf[i + 1]]);
        let magic: [u8; 4] = buf[0..4].try_into().expect("4 bytes");
        if magic != MAGIC {
            return Err(LinkError::Magic(magic));
        }
        let version = u16_at(4);
        if version != VERSION {
            return Err(LinkError::Version { found: version });
        }
        let kind = Kind::from_raw(u16_at(6)).ok_or(LinkError::Kind(u16_at(6)))?;
        let said = u32::from_le_bytes(buf[8..12].try_into().expect("4 bytes")) as usize;
        let joints = u16_at(12) as usize;
        let flags = u16_at(14);
        let seq = u64::from_le_bytes(buf[16..24].try_into().expect("8 bytes"));
        let time = f64::from_le_bytes(buf[24..32].try_into().expect("8 bytes"));
        if joints > MAX_JOINTS {
            return Err(LinkError::Joints(joints));
        }
        let values = match kind {
            Kind::Hello | Kind::Welcome => 1,
            Kind::State => {
                if flags & !carries::ALL != 0 {
                    return Err(LinkError::Flags(flags));
                }
                state_values(joints, flags)
            }
            Kind::Command => joints + if flags & TOOL_FORCE != 0 { 3 } else { 0 },
            Kind::Bye => 0,
        };
        let expected = HEADER_BYTES + 8 * values;
        if said != expected || buf.len() != expected {
            return Err(LinkError::Length {
                kind,
                joints,
                expected,
                said,
                got: buf.len(),
            });
        }
        if !time.is_finite() {
            return Err(LinkError::NotFinite {
                field: "time",
                value: time,
            });
        }
        let mode = || {
            if flags & !(MODE_BITS | TOOL_FORCE) != 0 {
                return Err(LinkError::Mode(flags));
            }
            CommandMode::from_raw(flags & MODE_BITS).ok_or(LinkError::Mode(flags))
        };
        let mut r = Reader { buf, at: HEADER_BYTES };
        Ok(match kind {
            Kind::Hello => Message::Hello(Hello {
                joints,
                dt: r.get("dt")?,
                mode: mode()?,
                tool_force: flags & TOOL_FORCE != 0,
            }),
            Kind::Welcome => {
                if flags & !carries::ALL != 0 {
                    return Err(LinkError::Flags(flags));
                }
                Message::Welcome(Welcome {
                    joints,
                    dt: r.get("dt")?,
                    carries: flags,
                })
            }
            Kind::State => {
                let mut s = State {
                    seq,
                    time,
                    joints,
                    q: [0.0; MAX_JOINTS],
                    qd: None,
                    effort: None,
                    force: None,
                    poses: None,
                };
                r.get_into("q", &mut s.q[..joints])?;
                if flags & carries::VELOCITY != 0 {
                    let mut v = [0.0; MAX_JOINTS];
                    r.get_into("qd", &mut v[..joints])?;
                    s.qd = Some(v);
                }
                if flags & carries::EFFORT != 0 {
                    let mut v = [0.0; MAX_JOINTS];
                    r.get_into("effort", &mut v[..joints])?;
                    s.effort = Some(v);
                }
                if flags & carries::FORCE != 0 {
                    let mut f = [0.0; 3];
                    r.get_into("force", &mut f)?;
                    s.force = Some(f);
                }
                if flags & carries::POSES != 0 {
                    let mut p = [[0.0; 7]; MAX_JOINTS + 1];
                    for pose in &mut p[..=joints] {
                        r.get_into("poses", pose)?;
                    }
                    s.poses = Some(p);
                }
                Message::State(s)
            }
            Kind::Command => {
                let mode = mode()?;
                let mut values = [0.0; MAX_JOINTS];
                r.get_into("values", &mut values[..joints])?;
                let tool_force = if flags & TOOL_FORCE != 0 {
                    let mut f = [0.0; 3];
                    r.get_into("tool_force", &mut f)?;
                    Some(f)
                } else {
                    None
                };
                Message::Command(Command {
                    seq,
                    time,
                    mode,
                    joints,
                    values,
                    tool_force,
                })
            }
            Kind::Bye => Message::Bye { seq },
        })
    }
}
