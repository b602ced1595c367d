//! Frame ownership: a plugin writes only its kind's output ([`PluginKind::writes`]), and a
//! constraint set only its own row slot. The host owns the header (`row_count`, `dof`,
//! `inputs`, …), the time, the robot fields and the supervised state.
//!
//! Enforced by checking: after the sense phase the host copies the frame's head (every field
//! but the rows) into a shadow. After each plugin call the guard compares, with the shadow, the
//! header and every group that something after the plugin reads (a later plugin's `reads`, or
//! the host's actuation and statistics), and compares the rows that are live (written earlier
//! this tick by another set, or read by the supervisor) with the host's own copy. A difference
//! is a fault of that plugin ("wrote … outside its output"), and the shadow is written back, so
//! that no later plugin, the actuation or the report sees the change. Once the host has accepted
//! the plugin's output (or put its safe output in its place), [`FrameGuard::accept`] copies it
//! into the shadow; the guard's rows are thereby also every set's last valid rows, which a
//! faulted set's safe output restores ([`FrameGuard::restore_rows`]). After the last plugin the whole head is compared once more:
//! a write into a group nobody read afterwards is undone there too (so observers such as the
//! recorder never see it) and reported without a culprit, since no per-call check covered it.
//! The rows compared are the parts a supervisor reads (everything but the Hessian beyond
//! `inputs` × `inputs`).

use crate::{AbiRow, Frame, MAX_INPUTS, MAX_ROWS, PluginKind, RowSlot, fields};
use alloc::boxed::Box;
use alloc::string::{String, ToString};
use alloc::vec::Vec;
use alloc::{format, vec};

/// Groups the host itself reads from the frame after the plugins: the measured force
/// (compensation), the reference (tracking), both inputs, the operator force, the supervisor's
/// status (statistics).
const HOST_READS: u64 =
    fields::FORCE | fields::REFERENCE | fields::U_NOMINAL | fields::U_CORRECTED | fields::OPERATOR_FORCE;

/// The host's copy of what plugins may not change.
#[derive(Clone)]
pub struct FrameGuard {
    /// Per plugin, in tick order: the byte ranges of the head compared after its call.
    watched: Vec<Vec<(usize, usize)>>,
    shadow: Box<Frame>,
    /// Rows as the host last accepted them from each set (valid up to `row_count`).
    rows: Box<[AbiRow; MAX_ROWS]>,
    row_count: usize,
    inputs: usize,
}

/// The head of a frame as bytes.
fn head(frame: &Frame) -> &[u8] {
    // SAFETY: `Frame` is `#[repr(C)]` plain data (integers and floats, no padding before
    // `rows`: every field is 4 or 8 bytes, laid out in pairs of u32 before the f64s), and
    // `HEAD_BYTES` is the offset of `rows`, inside the struct.
    unsafe { core::slice::from_raw_parts(frame as *const Frame as *const u8, Frame::HEAD_BYTES) }
}

fn head_mut(frame: &mut Frame) -> &mut [u8] {
    // SAFETY: as in `head`; every byte pattern is a valid value of the head's fields.
    unsafe { core::slice::from_raw_parts_mut(frame as *mut Frame as *mut u8, Frame::HEAD_BYTES) }
}

/// A frame's head as 8-byte words (every group boundary is a multiple of 8 bytes).
fn words(frame: &Frame) -> &[u64] {
    // SAFETY: as in `head`; `Frame` is 8-byte aligned and `HEAD_BYTES` a multiple of 8 (the
    // fields before `rows` are f64s, u64s and pairs of u32s).
    unsafe { core::slice::from_raw_parts(frame as *const Frame as *const u64, Frame::HEAD_BYTES / 8) }
}

/// Whether two word slices differ (branch-free over the slice, so it vectorises).
#[inline]
fn differ(a: &[u64], b: &[u64]) -> bool {
    a.iter().zip(b).fold(0u64, |acc, (x, y)| acc | (x ^ y)) != 0
}

/// Words of a row before its Hessian (y … scale).
const ROW_PREFIX_WORDS: usize = core::mem::offset_of!(AbiRow, hessian) / 8;

/// A row as 8-byte words.
fn row_words(r: &AbiRow) -> &[u64] {
    // SAFETY: `AbiRow` is `#[repr(C)]` plain data of f64s, u32 pairs and f64 arrays, 8-byte
    // aligned with no padding; any bit pattern is a valid u64.
    unsafe { core::slice::from_raw_parts(r as *const AbiRow as *const u64, core::mem::size_of::<AbiRow>() / 8) }
}

/// The row entries a supervisor reads, for `inputs` inputs, compared bit for bit: everything
/// before the Hessian (`has_hessian` among it) and, when the row has one, the Hessian's first
/// `inputs` rows.
fn same_row(a: &AbiRow, b: &AbiRow, inputs: usize) -> bool {
    let used = if a.has_hessian == 0 {
        ROW_PREFIX_WORDS
    } else {
        ROW_PREFIX_WORDS + inputs.min(MAX_INPUTS) * MAX_INPUTS
    };
    !differ(&row_words(a)[..used], &row_words(b)[..used])
}

impl FrameGuard {
    /// A guard for a frame with `row_count` rows and `inputs` supervised inputs, for plugins
    /// of the given kinds and reads, in tick order.
    pub fn new(frame: &Frame, plugins: &[(PluginKind, u64)]) -> FrameGuard {
        let watched = (0..plugins.len())
            .map(|s| {
                let later = plugins[s + 1..].iter().fold(HOST_READS, |acc, (_, r)| acc | r);
                let mask = later & !plugins[s].0.writes() & !fields::ROWS;
                let mut ranges = vec![Frame::group_bytes(0)];
                for (bit, _) in fields::NAMES {
                    if mask & bit != 0 {
                        let r = Frame::group_bytes(bit);
                        match ranges.last_mut() {
                            Some(last) if last.1 == r.0 => last.1 = r.1,
                            _ => ranges.push(r),
                        }
                    }
                }
                ranges
            })
            .collect();
        FrameGuard {
            watched,
            shadow: Box::new(*frame),
            rows: Box::new(frame.rows),
            row_count: (frame.row_count as usize).min(MAX_ROWS),
            inputs: (frame.inputs as usize).min(MAX_INPUTS),
        }
    }

    /// After the sense phase: the host's head is the reference.
    pub fn sensed(&mut self, frame: &Frame) {
        head_mut(&mut self.shadow).copy_from_slice(head(frame));
    }

    /// After a call of a plugin of `kind` with row slot `slot`: restores and names whatever it
    /// changed outside its output (`None` if nothing). Its output itself is left for the host
    /// to check and [`FrameGuard::accept`].
    pub fn check(&mut self, frame: &mut Frame, index: usize, kind: PluginKind, slot: RowSlot) -> Option<String> {
        let (start, end) = match kind {
            PluginKind::Constraint => (0, 0),
            k => Frame::group_bytes(k.writes()),
        };
        let mut changed = 0u64;
        {
            let (now, was) = (words(frame), words(&self.shadow));
            if self.watched[index]
                .iter()
                .any(|&(a, b)| differ(&now[a / 8..b / 8], &was[a / 8..b / 8]))
            {
                changed = changed_groups(head(frame), head(&self.shadow), start, end);
            }
        }
        let (o, c) = (slot.offset as usize, slot.count as usize);
        let own = |i: usize| kind == PluginKind::Constraint && (o..o + c).contains(&i);
        // Live rows: those written earlier this tick (constraint phase) or all of them (later).
        let live = match kind {
            PluginKind::Reference | PluginKind::Nominal => 0,
            PluginKind::Constraint => o.min(self.row_count),
            PluginKind::Supervisor | PluginKind::Operator => self.row_count,
        };
        let mut rows_changed = false;
        for i in 0..live {
            if !own(i) && !same_row(&frame.rows[i], &self.rows[i], self.inputs) {
                frame.rows[i].copy_used_from(&self.rows[i], self.inputs);
                rows_changed = true;
            }
        }
        if changed != 0 {
            let was = head(&self.shadow);
            let now = head_mut(frame);
            now[..start].copy_from_slice(&was[..start]);
            now[end..].copy_from_slice(&was[end..]);
        }
        if changed == 0 && !rows_changed {
            return None;
        }
        let mut what = group_names(changed);
        if rows_changed {
            what.push_str(if what.is_empty() { "" } else { ", " });
            what.push_str("another plugin's rows");
        }
        Some(format!(
            "wrote {what} outside its output (a {} plugin writes only {}); restored",
            kind.name(),
            group_names(kind.writes())
        ))
    }

    /// After the last plugin: undoes any change to the head that no per-call check covered,
    /// because nothing after the writer read that group, and returns the groups it undid
    /// (name them with [`group_names`]). Allocates nothing, even when the write repeats.
    pub fn finish(&mut self, frame: &mut Frame) -> Option<u64> {
        if !differ(words(frame), words(&self.shadow)) {
            return None;
        }
        let changed = changed_groups(head(frame), head(&self.shadow), 0, 0);
        head_mut(frame).copy_from_slice(head(&self.shadow));
        Some(changed)
    }

    /// The output of a plugin of `kind` with row slot `slot` stands in the frame (its own, once
    /// checked, or the safe output the host put there): the reference for the plugins after it.
    pub fn accept(&mut self, frame: &Frame, kind: PluginKind, slot: RowSlot) {
        if kind == PluginKind::Constraint {
            let o = slot.offset as usize;
            let c = (slot.count as usize).min(self.row_count.saturating_sub(o));
            AbiRow::copy_used(&mut self.rows[o..o + c], &frame.rows[o..o + c], self.inputs);
        } else {
            let (start, end) = Frame::group_bytes(kind.writes());
            let (shadow, now) = (head_mut(&mut self.shadow), head(frame));
            shadow[start..end].copy_from_slice(&now[start..end]);
        }
    }

    /// A faulted set's safe output: its last accepted rows back into its slot.
    pub fn restore_rows(&self, frame: &mut Frame, slot: RowSlot) {
        let o = slot.offset as usize;
        let c = (slot.count as usize).min(self.row_count.saturating_sub(o));
        AbiRow::copy_used(&mut frame.rows[o..o + c], &self.rows[o..o + c], self.inputs);
    }
}

/// The names of the frame's field groups in `bits` (with the header bit as "the header (row_count,
/// dof, inputs, …)"), comma-separated: how the host names a plugin's declared reads and writes.
pub fn group_names(bits: u64) -> String {
    let mut out: Vec<String> = Vec::new();
    if bits & HEADER != 0 {
        out.push("the header (row_count, dof, inputs, …)".into());
    }
    out.extend(
        fields::NAMES
            .iter()
            .filter(|(b, _)| bits & b != 0)
            .map(|(_, n)| n.to_string()),
    );
    let unknown = bits & !fields::NAMES.iter().fold(HEADER, |acc, (b, _)| acc | b);
    if unknown != 0 {
        out.push(format!("bits {unknown:#x}, which name no field group"));
    }
    out.join(", ")
}

/// Bit for "the header" in [`changed_groups`] (no field group of its own).
const HEADER: u64 = 1 << 63;

/// The groups (and [`HEADER`]) whose bytes differ outside `start..end`.
fn changed_groups(now: &[u8], was: &[u8], start: usize, end: usize) -> u64 {
    let mut out = 0;
    let outside = |(s, e): (usize, usize)| {
        let differs = |a: usize, b: usize| a < b && now[a..b] != was[a..b];
        differs(s, e.min(start)) || differs(s.max(end), e)
    };
    if outside(Frame::group_bytes(0)) {
        out |= HEADER;
    }
    for (bit, _) in fields::NAMES {
        if bit != fields::ROWS && outside(Frame::group_bytes(bit)) {
            out |= bit;
        }
    }
    out
}
