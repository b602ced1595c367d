//! Frame ownership: a plugin writes only its kind's output ([`PluginKind::writes`]), and a
//! constraint set only its own row slot. The host owns the header (`row_count`, `dof`,
//! `inputs`, …), the time, the robot fields and the supervised state.
//!
//! Enforced by checking: after the sense phase the host copies the frame's head (every field
//! but the rows) into a shadow. After each plugin call the guard compares the head, outside the
//! plugin's own output, with the shadow, and the rows that are live (written earlier this tick
//! by another set, or read by the supervisor) with the host's own copy. A difference is a fault
//! of that plugin ("wrote … outside its output"), and the shadow is written back, so that no
//! later plugin, the actuation or the report sees the change. What the plugin may write is then
//! copied into the shadow. The rows compared are the parts a supervisor reads (everything but
//! the Hessian beyond `inputs` × `inputs`).

use invar_abi::{AbiRow, Frame, MAX_INPUTS, MAX_ROWS, PluginKind, RowSlot, fields};

/// The host's copy of what plugins may not change.
#[derive(Clone)]
pub(crate) struct FrameGuard {
    shadow: Box<Frame>,
    /// Rows as the constraint sets wrote them this tick (valid up to `row_count`).
    rows: Box<[AbiRow; MAX_ROWS]>,
    row_count: usize,
    inputs: usize,
}

/// The head of a frame as bytes.
fn head(frame: &Frame) -> &[u8] {
    // SAFETY: `Frame` is `#[repr(C)]` plain data (integers and floats, no padding before
    // `rows`: every field is 4 or 8 bytes, laid out in pairs of u32 before the f64s), and
    // `HEAD_BYTES` is the offset of `rows`, inside the struct.
    unsafe { std::slice::from_raw_parts(frame as *const Frame as *const u8, Frame::HEAD_BYTES) }
}

fn head_mut(frame: &mut Frame) -> &mut [u8] {
    // SAFETY: as in `head`; every byte pattern is a valid value of the head's fields.
    unsafe { std::slice::from_raw_parts_mut(frame as *mut Frame as *mut u8, Frame::HEAD_BYTES) }
}

/// The row entries a supervisor reads, for `inputs` inputs, compared bit for bit.
fn same_row(a: &AbiRow, b: &AbiRow, inputs: usize) -> bool {
    let bits = |x: f64| x.to_bits();
    let mut same = a.degree == b.degree && a.has_hessian == b.has_hessian && a.unit == b.unit;
    same &= a.y.map(bits) == b.y.map(bits) && bits(a.gamma) == bits(b.gamma) && bits(a.b) == bits(b.b);
    same &= a.a.map(bits) == b.a.map(bits) && bits(a.scale) == bits(b.scale);
    if a.has_hessian == 1 {
        for i in 0..inputs {
            for j in 0..inputs {
                same &= bits(a.hessian[i][j]) == bits(b.hessian[i][j]);
            }
        }
    }
    same
}

impl FrameGuard {
    /// A guard for a frame with `row_count` rows and `inputs` supervised inputs.
    pub fn new(frame: &Frame) -> FrameGuard {
        FrameGuard {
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
    /// changed outside its output (`None` if nothing), then takes its output as the reference.
    pub fn check(&mut self, frame: &mut Frame, kind: PluginKind, slot: RowSlot) -> Option<String> {
        let (start, end) = match kind {
            PluginKind::Constraint => (0, 0),
            k => Frame::group_bytes(k.writes()),
        };
        let mut changed = 0u64;
        {
            let (now, was) = (head(frame), head(&self.shadow));
            if now[..start] != was[..start] || now[end..] != was[end..] {
                changed = changed_groups(now, was, start, end);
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
        // Take the plugin's own output as the reference for the plugins after it.
        if kind == PluginKind::Constraint {
            let c = c.min(self.row_count.saturating_sub(o));
            AbiRow::copy_used(&mut self.rows[o..o + c], &frame.rows[o..o + c], self.inputs);
        } else {
            let (shadow, now) = (head_mut(&mut self.shadow), head(frame));
            shadow[start..end].copy_from_slice(&now[start..end]);
        }
        if changed == 0 && !rows_changed {
            return None;
        }
        let mut what: Vec<&str> = fields::NAMES
            .iter()
            .filter(|(b, _)| changed & b != 0)
            .map(|(_, n)| *n)
            .collect();
        if changed & HEADER != 0 {
            what.insert(0, "the header (row_count, dof, inputs, …)");
        }
        if rows_changed {
            what.push("another plugin's rows");
        }
        Some(format!(
            "wrote {} outside its output (a {} plugin writes only {}); restored",
            what.join(", "),
            kind.name(),
            fields::NAMES
                .iter()
                .find(|(b, _)| *b == kind.writes())
                .map_or("", |(_, n)| *n)
        ))
    }

    /// A faulted plugin's safe output went into the frame: take it as the reference.
    pub fn replaced(&mut self, frame: &Frame, kind: PluginKind, slot: RowSlot) {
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
