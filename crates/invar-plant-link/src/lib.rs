//! The external-plant protocol: what the Invar host and a plant in another process (a
//! simulator, a hardware driver) send each other, one datagram per message, every number
//! little-endian. `docs/external-plant.md` is the protocol's reference; this crate is its one
//! implementation in Rust, for the host and for a plant written in Rust.
//!
//! The plant owns time. After a [`Hello`] from the host and its [`Welcome`], the plant sends a
//! [`State`] each step (its time, the joint positions and what else it has); the host answers
//! each state with one [`Command`] carrying the state's `seq`; either side ends with [`Bye`].
//!
//! ```
//! use invar_plant_link::{Command, CommandMode, Message, MAX_MESSAGE};
//!
//! let mut buf = [0u8; MAX_MESSAGE];
//! let mut values = [0.0; invar_plant_link::MAX_JOINTS];
//! values[..3].copy_from_slice(&[0.5, -1.0, 2.0]);
//! let cmd = Message::Command(Command { seq: 7, time: 0.0035, mode: CommandMode::Torque, joints: 3, values, tool_force: None });
//! let n = cmd.encode(&mut buf).unwrap();
//! assert_eq!(n, 32 + 3 * 8);
//! assert_eq!(Message::decode(&buf[..n]).unwrap(), cmd);
//! ```

mod message;
mod transport;

pub use message::{
    Command, CommandMode, HEADER_BYTES, Hello, Kind, LinkError, MAGIC, MAX_JOINTS, MAX_MESSAGE, Message, State,
    TOOL_FORCE, VERSION, Welcome, carries,
};
pub use transport::{Endpoint, EndpointAddress, TransportError};
