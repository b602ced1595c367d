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
//! `inputs` × `inputs`). Every comparison covers the entries in use at the frame's dimensions
//! (`dof`, `bodies`, `inputs`), so that it costs by them and not by the capacity: the entries
//! beyond are nobody's, neither read nor guarded by the host.

use crate::{AbiRow, Frame, InputLimit, MAX_BODIES, MAX_DOF, MAX_INPUTS, MAX_ROWS, PluginKind, RowSlot, fields};
use alloc::boxed::Box;
use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;

/// Groups the host itself reads from the frame after the plugins: the measured force
/// (compensation), the reference (tracking), both inputs, the operator force, the supervisor's
/// status (statistics).
const HOST_READS: u64 =
    fields::FORCE | fields::REFERENCE | fields::U_NOMINAL | fields::U_CORRECTED | fields::OPERATOR_FORCE;

/// The host's copy of what plugins may not change.
#[derive(Clone)]
pub struct FrameGuard {
    /// Per plugin, in tick order: the word ranges of the head compared after its call (the
    /// used entries of the groups it must not change).
    watched: Vec<Vec<(usize, usize)>>,
    /// The word ranges of every group's used entries and the header: what [`FrameGuard::finish`]
    /// compares.
    all: Vec<(usize, usize)>,
    /// Each group's (and the header's, as [`HEADER`]) used word ranges: what a change is
    /// named by.
    groups: Vec<(u64, Vec<(usize, usize)>)>,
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

fn words_mut(frame: &mut Frame) -> &mut [u64] {
    // SAFETY: as in `words`; every bit pattern is a valid value of the head's fields.
    unsafe { core::slice::from_raw_parts_mut(frame as *mut Frame as *mut u64, Frame::HEAD_BYTES / 8) }
}

/// Whether two word slices differ: branch-free, four words at a time into four
/// accumulators (a single one makes every word wait for the last, and does not vectorise).
#[inline]
fn differ(a: &[u64], b: &[u64]) -> bool {
    let (mut wide, mut rest) = ([0u64; 4], 0u64);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        rest |= x ^ y;
    }
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            wide[l] |= x[l] ^ y[l];
        }
    }
    (wide[0] | wide[1] | wide[2] | wide[3] | rest) != 0
}

/// Whether two heads differ in any of the word ranges `ranges`.
#[inline]
fn differ_in(now: &[u64], was: &[u64], ranges: &[(usize, usize)]) -> bool {
    ranges.iter().any(|&(a, b)| differ(&now[a..b], &was[a..b]))
}

/// Unused words between two ranges up to which [`used_words`] compares them as one: comparing
/// a few unused words (two cache lines at most) costs less than starting another range.
const MERGE_GAP_WORDS: usize = 16;

/// The word ranges of a field group that hold data at the frame's dimensions (`dof` joints,
/// `bodies` bodies, `inputs` inputs), appended to `out`, adjacent ranges merged: what the guard
/// compares, so that the checks cost by the joints and inputs in use, not by the capacity. The
/// entries beyond the dimensions are nobody's: the host neither reads nor guards them.
fn used_words(frame: &Frame, group: u64, out: &mut Vec<(usize, usize)>) {
    use core::mem::offset_of;
    let dof = (frame.dof as usize).min(MAX_DOF);
    let bodies = (frame.bodies as usize).min(MAX_BODIES);
    let inputs = (frame.inputs as usize).min(MAX_INPUTS);
    // A reference has its own dimension (3 for a tool path, whatever the inputs).
    let reference = inputs.max(3);
    let mut push = |byte: usize, words: usize| {
        let (a, b) = (byte / 8, byte / 8 + words);
        match out.last_mut() {
            // Across a short gap, one range: comparing a few unused words costs less than
            // starting another range.
            Some(last) if words > 0 && a >= last.1 && a - last.1 <= MERGE_GAP_WORDS => last.1 = b,
            _ if words > 0 => out.push((a, b)),
            _ => {}
        }
    };
    match group {
        fields::ROBOT => {
            push(offset_of!(Frame, q), dof);
            push(offset_of!(Frame, qd), dof);
            let tool = offset_of!(Frame, tool_position);
            push(tool, (offset_of!(Frame, jacobian) - tool) / 8);
            for r in 0..6 {
                push(offset_of!(Frame, jacobian) + r * MAX_DOF * 8, dof);
            }
            push(offset_of!(Frame, jdot_qdot), 6);
            push(offset_of!(Frame, body_position), 3 * bodies);
            push(offset_of!(Frame, body_rotation), 9 * bodies);
            push(offset_of!(Frame, joint_axis), 3 * dof);
            push(offset_of!(Frame, joint_origin), 3 * dof);
        }
        fields::STATE => {
            push(offset_of!(Frame, state_position), inputs);
            push(offset_of!(Frame, state_velocity), inputs);
        }
        fields::ACTUATION => {
            push(offset_of!(Frame, input_limit_count), 1);
            // At most one bound per joint: its normal's used entries, then lower, upper, step.
            let size = core::mem::size_of::<InputLimit>();
            for k in 0..dof {
                let at = offset_of!(Frame, input_limits) + k * size;
                push(at, inputs);
                push(at + offset_of!(InputLimit, lower), 3);
            }
        }
        fields::REFERENCE => {
            push(offset_of!(Frame, reference_position), reference);
            push(offset_of!(Frame, reference_velocity), reference);
            push(offset_of!(Frame, reference_acceleration), reference);
        }
        fields::U_NOMINAL => push(offset_of!(Frame, u_nominal), inputs),
        fields::U_CORRECTED => {
            push(offset_of!(Frame, u_corrected), inputs);
            let status = offset_of!(Frame, supervisor);
            push(status, core::mem::size_of::<crate::SupervisorStatus>() / 8);
        }
        // The header, the time, the force and the operator force: small, whole.
        g => {
            let (a, b) = Frame::group_bytes(g);
            push(a, (b - a) / 8);
        }
    }
}

/// Words of a row before its gradient (y … scale).
const ROW_SCALAR_WORDS: usize = core::mem::offset_of!(AbiRow, a) / 8;
/// Words of a row before its Hessian.
const ROW_HESSIAN_WORD: usize = core::mem::offset_of!(AbiRow, hessian) / 8;
const _: () = assert!(ROW_HESSIAN_WORD == ROW_SCALAR_WORDS + MAX_INPUTS);

/// A row as 8-byte words.
fn row_words(r: &AbiRow) -> &[u64] {
    // SAFETY: `AbiRow` is `#[repr(C)]` plain data of f64s, u32 pairs and f64 arrays, 8-byte
    // aligned with no padding; any bit pattern is a valid u64.
    unsafe { core::slice::from_raw_parts(r as *const AbiRow as *const u64, core::mem::size_of::<AbiRow>() / 8) }
}

/// The row entries a supervisor reads, for `inputs` inputs, compared bit for bit: the scalars
/// (`has_hessian` among them), the gradient's first entries and, when the row has a Hessian,
/// its first `inputs` rows, each over [`AbiRow::hessian_width`] entries (as far as
/// [`AbiRow::copy_used_from`] copies them; the gradient to the same width).
fn same_row(a: &AbiRow, b: &AbiRow, inputs: usize) -> bool {
    let k = inputs.min(MAX_INPUTS);
    let (x, y) = (row_words(a), row_words(b));
    let hessian = a.has_hessian != 0;
    // One fixed width per size class, so that every comparison is unrolled.
    let acc = match AbiRow::hessian_width(k) {
        4 => row_xor::<4>(x, y, k, hessian),
        8 => row_xor::<8>(x, y, k, hessian),
        _ => row_xor::<MAX_INPUTS>(x, y, k, hessian),
    };
    acc == 0
}

/// The OR of the XORs of two rows' words: the scalars and the gradient's first `W` entries,
/// and with `hessian` the first `W` entries of the Hessian's first `k` rows.
#[inline(always)]
fn row_xor<const W: usize>(x: &[u64], y: &[u64], k: usize, hessian: bool) -> u64 {
    let xor = |s: usize| -> u64 {
        match (x[s..].first_chunk::<W>(), y[s..].first_chunk::<W>()) {
            (Some(p), Some(q)) => {
                let mut wide = [0u64; 4];
                for i in 0..W {
                    wide[i % 4] |= p[i] ^ q[i];
                }
                wide[0] | wide[1] | wide[2] | wide[3]
            }
            _ => 1,
        }
    };
    let mut acc = xor(ROW_SCALAR_WORDS);
    for (p, q) in x[..ROW_SCALAR_WORDS].iter().zip(&y[..ROW_SCALAR_WORDS]) {
        acc |= p ^ q;
    }
    if hessian {
        for i in 0..k {
            acc |= xor(ROW_HESSIAN_WORD + i * MAX_INPUTS);
        }
    }
    acc
}

impl FrameGuard {
    /// A guard for a frame with `row_count` rows and `inputs` supervised inputs, for plugins
    /// of the given kinds and reads, in tick order.
    pub fn new(frame: &Frame, plugins: &[(PluginKind, u64)]) -> FrameGuard {
        let ranges = |mask: u64| {
            let mut out = Vec::new();
            used_words(frame, 0, &mut out);
            for (bit, _) in fields::NAMES {
                if mask & bit != 0 && bit != fields::ROWS {
                    used_words(frame, bit, &mut out);
                }
            }
            out
        };
        let one = |group: u64| {
            let mut out = Vec::new();
            used_words(frame, group, &mut out);
            out
        };
        let groups = core::iter::once((HEADER, one(0)))
            .chain(
                fields::NAMES
                    .iter()
                    .filter(|(bit, _)| *bit != fields::ROWS)
                    .map(|&(bit, _)| (bit, one(bit))),
            )
            .collect();
        let watched = (0..plugins.len())
            .map(|s| {
                let later = plugins[s + 1..].iter().fold(HOST_READS, |acc, (_, r)| acc | r);
                ranges(later & !plugins[s].0.writes())
            })
            .collect();
        FrameGuard {
            watched,
            all: ranges(!0),
            groups,
            shadow: Box::new(*frame),
            rows: Box::new(frame.rows),
            row_count: (frame.row_count as usize).min(MAX_ROWS),
            inputs: (frame.inputs as usize).min(MAX_INPUTS),
        }
    }

    /// After the sense phase: the host's head is the reference (its used entries: nothing
    /// compares the rest).
    pub fn sensed(&mut self, frame: &Frame) {
        let (now, was) = (words(frame), words_mut(&mut self.shadow));
        for &(a, b) in &self.all {
            was[a..b].copy_from_slice(&now[a..b]);
        }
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
        if differ_in(words(frame), words(&self.shadow), &self.watched[index]) {
            changed = self.changed_groups(frame, start, end);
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
        if !differ_in(words(frame), words(&self.shadow), &self.all) {
            return None;
        }
        let changed = self.changed_groups(frame, 0, 0);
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

    /// The groups (and [`HEADER`]) whose used entries differ from the shadow's outside the
    /// bytes `start..end` (a plugin's own output). Allocates nothing.
    fn changed_groups(&self, frame: &Frame, start: usize, end: usize) -> u64 {
        let (now, was) = (words(frame), words(&self.shadow));
        let (start, end) = (start / 8, end / 8);
        let differs = |a: usize, b: usize| a < b && differ(&now[a..b], &was[a..b]);
        let outside = |&(a, b): &(usize, usize)| differs(a, b.min(start)) || differs(a.max(end), b);
        self.groups
            .iter()
            .filter(|(_, ranges)| ranges.iter().any(outside))
            .fold(0, |acc, (bit, _)| acc | bit)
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

/// Bit for "the header" in [`FrameGuard::changed_groups`] (no field group of its own).
const HEADER: u64 = 1 << 63;
