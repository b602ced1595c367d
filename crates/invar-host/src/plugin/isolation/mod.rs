//! Process isolation (`isolation = "process"` on a plugin entry): the plugin runs in a worker
//! process (`invar-plugin-worker`, or `invar plugin-worker`) that loads its library and calls it;
//! the host talks to it over the worker's stdin and stdout. A hang, `abort()`, a segfault or
//! `exit()` inside the plugin then ends the worker, not the host: the call is a fault of that
//! plugin, and the host puts its safe output in place.
//!
//! The protocol, one message at a time, each `tag: u8, len: u32 (LE), payload`:
//! host → worker `C` (create: library path, entry name, config, `CreateInfo`, row offset),
//! `T` (tick: the frame's head and its rows up to `row_count`), `E` (a constraint set's pure
//! `evaluate` on such a frame, for the host's measurement on the true state), `D` (destroy);
//! worker → host
//! `L` (a log line: level u32 and text) any number of times, then `R` (status code i32, error
//! text, and the create result or the frame prefix). The host waits for each reply at most the
//! call budget (`[limits] call_budget_ms`; `create`: `create_budget_ms`), polling the pipe, and kills
//! the worker when it is over. Not isolated: the host loads the library too, to read its
//! declaration (code that runs at load time runs in the host), and snapshots are not offered
//! across the boundary yet.
//!
//! Its parts: the wire format here, the host's side in `client.rs` ([`client::Remote`]), the
//! worker's in `worker.rs` ([`worker::serve`]).

pub(crate) mod client;
pub(crate) mod worker;

use invar_abi::{AbiRow, Frame, MAX_ROWS};
use std::io::Write;

/// Bytes of a frame sent each tick: the head and the rows in use.
pub(crate) fn frame_bytes(row_count: u32) -> usize {
    Frame::HEAD_BYTES + (row_count as usize).min(MAX_ROWS) * std::mem::size_of::<AbiRow>()
}

pub(crate) fn as_bytes<T>(v: &T, len: usize) -> &[u8] {
    assert!(len <= std::mem::size_of::<T>());
    // SAFETY: `T` is one of the ABI's `#[repr(C)]` plain-data structs (frame, create info and
    // result), read as bytes within its size.
    unsafe { std::slice::from_raw_parts(v as *const T as *const u8, len) }
}

/// Writes one message through `scratch` (reused: after the first ticks nothing allocates).
pub(crate) fn write_message(
    w: &mut impl Write,
    scratch: &mut Vec<u8>,
    tag: u8,
    parts: &[&[u8]],
) -> std::io::Result<()> {
    let len: usize = parts.iter().map(|p| 4 + p.len()).sum();
    scratch.clear();
    scratch.push(tag);
    scratch.extend_from_slice(&(len as u32).to_le_bytes());
    for p in parts {
        scratch.extend_from_slice(&(p.len() as u32).to_le_bytes());
        scratch.extend_from_slice(p);
    }
    w.write_all(scratch)?;
    w.flush()
}

/// The `N` length-prefixed parts of a message payload (`None` unless exactly `N`).
pub(crate) fn parts<const N: usize>(payload: &[u8]) -> Option<[&[u8]; N]> {
    let mut out = [&payload[..0]; N];
    let mut rest = payload;
    for part in out.iter_mut() {
        let n = u32::from_le_bytes(rest.get(..4)?.try_into().ok()?) as usize;
        *part = rest.get(4..4 + n)?;
        rest = &rest[4 + n..];
    }
    rest.is_empty().then_some(out)
}
