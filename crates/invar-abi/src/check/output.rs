//! What a plugin's output may hold: finite values within bounds ([`OutputLimits`]), rows of a
//! relative degree the supervisors handle with a braking γ, a supervisor status that names
//! existing rows. Checked after every call on the writer's own output, so that the blame goes
//! to the plugin that wrote the bad value.

use crate::{AbiRow, Frame, MAX_INPUTS, PluginKind, RowSlot, units};
use alloc::format;
use alloc::string::String;

/// Bounds on what plugins may output, per entry. Beyond them an output is a fault of its
/// writer, not a command to follow (a finite 1e300 makes the supervisor's QP meaningless). A
/// host's scene `[limits]` section holds these (its keys are these fields' names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputLimits {
    /// |u_nominal|, |u_corrected| and the reference's acceleration (m/s² or rad/s², the
    /// supervised system's unit).
    pub acceleration: f64,
    /// |reference velocity| (m/s or rad/s).
    pub velocity: f64,
    /// |reference position| (m or rad).
    pub position: f64,
    /// |operator force| per axis (N).
    pub force: f64,
    /// |y⁽ʲ⁾|, |aᵢ|, |b|, |γ| and |Hᵢⱼ| of every row (the row's own unit). Keeps the sampled
    /// bound's arithmetic far from overflow.
    pub row: f64,
}

impl OutputLimits {
    /// The defaults: generous, so that only absurd values are faults.
    pub const DEFAULT: OutputLimits = OutputLimits {
        acceleration: 1e4,
        velocity: 1e3,
        position: 1e3,
        force: 1e4,
        row: 1e9,
    };
}

impl Default for OutputLimits {
    fn default() -> OutputLimits {
        OutputLimits::DEFAULT
    }
}

/// Whether `x` is a number of magnitude at most `limit` (false for NaN and ±∞).
fn inside(x: f64, limit: f64) -> bool {
    x.abs() <= limit
}

/// The first entry of `v` that is not finite or exceeds `limit` in magnitude.
fn beyond(v: &[f64], limit: f64) -> Option<(usize, f64)> {
    // Branch-free over the slice (it vectorises); the rare failure is then located.
    if v.iter().fold(true, |ok, &x| ok & inside(x, limit)) {
        return None;
    }
    v.iter().position(|&x| !inside(x, limit)).map(|i| (i, v[i]))
}

/// `v` (named by `name`, called only on failure: the check itself allocates nothing) within
/// ±`limit` ([limits] `key`).
fn check<N: core::fmt::Display>(name: impl Fn() -> N, v: &[f64], limit: f64, key: &str) -> Result<(), String> {
    match beyond(v, limit) {
        None => Ok(()),
        Some((i, x)) if x.is_finite() => Err(format!(
            "{}[{i}] = {x:e} is beyond the scene's limit {limit:e} ([limits] {key})",
            name()
        )),
        Some((i, x)) => Err(format!("{}[{i}] = {x} is not finite", name())),
    }
}

/// Per lane of `W` entries, whether an entry was not a number within ±limit (NaN and ±∞
/// among them). Lanes at or beyond the inputs in use are masked to zero (they are nobody's).
/// Element-wise over arrays of known length, so that it vectorises.
struct Lanes<const W: usize> {
    keep: [u64; W],
    flagged: [u64; W],
    limit: f64,
}

impl<const W: usize> Lanes<W> {
    #[inline(always)]
    fn new(inputs: usize, limit: f64) -> Self {
        Lanes {
            keep: core::array::from_fn(|j| if j < inputs { u64::MAX } else { 0 }),
            flagged: [0; W],
            limit,
        }
    }

    /// Takes in the first `W` entries of `v`.
    #[inline(always)]
    fn add(&mut self, v: &[f64]) {
        let v: &[f64; W] = v[..W].try_into().expect("W entries");
        for j in 0..W {
            let x = f64::from_bits(v[j].to_bits() & self.keep[j]);
            self.flagged[j] |= u64::from(!inside(x, self.limit));
        }
    }

    /// Whether no entry taken in was flagged.
    #[inline(always)]
    fn clear(&self) -> bool {
        self.flagged.iter().fold(0, |acc, f| acc | f) == 0
    }
}

/// Whether row `r` is well formed for `inputs` inputs, in one branch-free pass over its used
/// entries (every row, every tick): what [`row_fault`] checks, without locating a failure.
#[inline(always)]
fn row_sound(r: &AbiRow, inputs: usize, limit: f64) -> bool {
    fn at<const W: usize>(r: &AbiRow, inputs: usize, limit: f64) -> bool {
        let d = r.degree as usize;
        let mut ok = (1..=3).contains(&d) & (r.has_hessian <= 1) & (r.unit <= units::OTHER);
        ok &= (r.scale >= 0.0) & (r.scale <= limit);
        ok &= inside(r.b, limit) & inside(r.gamma, limit);
        for (j, &y) in r.y.iter().enumerate() {
            ok &= inside(y, limit) | (j >= d);
        }
        ok &= (d < 2) | (r.gamma < 0.0);
        let mut lanes = Lanes::<W>::new(inputs, limit);
        lanes.add(&r.a);
        if r.has_hessian == 1 {
            for h in &r.hessian[..inputs] {
                lanes.add(h);
            }
        }
        ok & lanes.clear()
    }
    const _: () = assert!(units::NONE == 0 && units::METRE == 1 && units::RADIAN == 2 && units::OTHER == 3);
    match AbiRow::hessian_width(inputs) {
        4 => at::<4>(r, inputs, limit),
        8 => at::<8>(r, inputs, limit),
        _ => at::<MAX_INPUTS>(r, inputs, limit),
    }
}

/// What is wrong with row `i`, if anything, for a supervised system of `inputs` inputs.
fn row_fault(r: &AbiRow, i: usize, inputs: usize, limit: f64) -> Result<(), String> {
    let d = r.degree as usize;
    if !(1..=3).contains(&d) {
        return Err(format!("row {i} has relative degree {}; 1, 2 or 3 expected", r.degree));
    }
    if r.has_hessian > 1 {
        return Err(format!("row {i} has has_hessian = {}; 0 or 1 expected", r.has_hessian));
    }
    if ![units::NONE, units::METRE, units::RADIAN, units::OTHER].contains(&r.unit) {
        return Err(format!("row {i} has unknown unit {}", r.unit));
    }
    // Bounded like the row's values, so that y × scale in the report stays finite.
    if !(r.scale >= 0.0 && r.scale <= limit) {
        return Err(format!(
            "row {i} has scale {:e}; in [0, {limit:e}] expected ([limits] row)",
            r.scale
        ));
    }
    check(|| format!("row {i} y"), &r.y[..d], limit, "row")?;
    check(|| format!("row {i} a"), &r.a[..inputs], limit, "row")?;
    check(|| format!("row {i} b"), &[r.b], limit, "row")?;
    check(|| format!("row {i} gamma"), &[r.gamma], limit, "row")?;
    if d >= 2 && r.gamma >= 0.0 {
        return Err(format!(
            "row {i} has γ = {} at relative degree {d}; a braking γ < 0 expected",
            r.gamma
        ));
    }
    if r.has_hessian == 1 {
        for (k, h) in r.hessian[..inputs].iter().enumerate() {
            check(|| format!("row {i} hessian[{k}]"), &h[..inputs], limit, "row")?;
        }
    }
    Ok(())
}

/// What is wrong with the output of a plugin of `kind` (row slot `slot`) in `frame`, if
/// anything: a non-finite value, a value beyond `limits`, an ill-formed row, or a supervisor
/// status naming rows that do not exist.
pub fn output_fault(frame: &Frame, kind: PluginKind, slot: RowSlot, limits: &OutputLimits) -> Option<String> {
    let m = (frame.inputs as usize).min(MAX_INPUTS);
    let result = match kind {
        PluginKind::Reference => check(
            || "reference_position",
            &frame.reference_position[..m],
            limits.position,
            "position",
        )
        .and_then(|_| {
            check(
                || "reference_velocity",
                &frame.reference_velocity[..m],
                limits.velocity,
                "velocity",
            )
        })
        .and_then(|_| {
            check(
                || "reference_acceleration",
                &frame.reference_acceleration[..m],
                limits.acceleration,
                "acceleration",
            )
        }),
        PluginKind::Nominal => check(
            || "u_nominal",
            &frame.u_nominal[..m],
            limits.acceleration,
            "acceleration",
        ),
        PluginKind::Constraint => {
            let (o, c) = (slot.offset as usize, slot.count as usize);
            frame.rows[o..o + c].iter().enumerate().try_for_each(|(i, r)| {
                // The sound row in one pass; a fault is then located and named.
                if row_sound(r, m, limits.row) {
                    Ok(())
                } else {
                    row_fault(r, o + i, m, limits.row)
                }
            })
        }
        PluginKind::Supervisor => {
            let rows = frame.row_count as usize;
            let exists = if rows >= 64 { u64::MAX } else { (1u64 << rows) - 1 };
            let s = &frame.supervisor;
            check(
                || "u_corrected",
                &frame.u_corrected[..m],
                limits.acceleration,
                "acceleration",
            )
            .and_then(|_| {
                if (s.binding | s.considered) & !exists != 0 {
                    Err(format!(
                        "its status names rows beyond the {rows} rows (binding {:#x}, considered {:#x})",
                        s.binding, s.considered
                    ))
                } else if s.feasible > 1 || s.proposition1 > 1 || s.phi_max.is_nan() {
                    Err("its status is ill-formed (feasible and proposition1 are 0 or 1, phi_max a number)".into())
                } else {
                    Ok(())
                }
            })
        }
        PluginKind::Operator => check(|| "operator_force", &frame.operator_force, limits.force, "force"),
    };
    result.err()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Supervised;

    fn frame() -> Frame {
        let mut f = Frame::new(3, 3, Supervised::Tool, 0.001);
        f.row_count = 2;
        for r in &mut f.rows[..2] {
            *r = AbiRow {
                y: [-0.1, 0.0, 0.0],
                degree: 2,
                gamma: -10.0,
                ..AbiRow::EMPTY
            };
            r.a[2] = 1.0;
        }
        f
    }

    const ROWS: RowSlot = RowSlot { offset: 0, count: 2 };

    #[test]
    fn sane_outputs_pass() {
        let f = frame();
        for k in PluginKind::ALL {
            assert_eq!(output_fault(&f, k, ROWS, &OutputLimits::DEFAULT), None, "{k:?}");
        }
    }

    #[test]
    fn absurd_finite_values_are_faults_naming_the_entry_and_the_limit() {
        let mut f = frame();
        f.u_nominal[1] = 1e300;
        let e = output_fault(&f, PluginKind::Nominal, ROWS, &OutputLimits::DEFAULT).unwrap();
        assert!(
            e.contains("u_nominal[1] = 1e300") && e.contains("[limits] acceleration"),
            "{e}"
        );
        // Capacity beyond the inputs is nobody's: not checked.
        let mut f = frame();
        f.u_corrected[5] = f64::NAN;
        assert_eq!(
            output_fault(&f, PluginKind::Supervisor, ROWS, &OutputLimits::DEFAULT),
            None
        );
        f.u_corrected[0] = f64::INFINITY;
        let e = output_fault(&f, PluginKind::Supervisor, ROWS, &OutputLimits::DEFAULT).unwrap();
        assert!(e.contains("not finite"), "{e}");
        let mut f = frame();
        f.operator_force[2] = -1e9;
        assert!(output_fault(&f, PluginKind::Operator, ROWS, &OutputLimits::DEFAULT).is_some());
        f.operator_force[2] = -1e3;
        assert!(output_fault(&f, PluginKind::Operator, ROWS, &OutputLimits::DEFAULT).is_none());
    }

    #[test]
    fn ill_formed_rows_are_faults_of_their_set() {
        type Spoil = fn(&mut AbiRow);
        let cases: [(&str, Spoil); 7] = [
            ("relative degree 7", |r| r.degree = 7),
            ("relative degree 0", |r| r.degree = 0),
            ("a braking γ < 0", |r| r.gamma = 3.0),
            ("row 1 y[0] = 1e301", |r| r.y[0] = 1e301),
            ("hessian[2]", |r| {
                r.has_hessian = 1;
                r.hessian[2][0] = f64::NAN
            }),
            ("unknown unit", |r| r.unit = 99),
            ("scale 1e300", |r| r.scale = 1e300),
        ];
        for (what, spoil) in cases {
            let mut f = frame();
            spoil(&mut f.rows[1]);
            let e = output_fault(&f, PluginKind::Constraint, ROWS, &OutputLimits::DEFAULT).unwrap();
            assert!(e.contains(what), "{what}: {e}");
        }
        // A relative-degree-1 row has no γ to brake with.
        let mut f = frame();
        f.rows[0].degree = 1;
        f.rows[0].gamma = 0.0;
        assert_eq!(
            output_fault(&f, PluginKind::Constraint, ROWS, &OutputLimits::DEFAULT),
            None
        );
    }

    #[test]
    fn the_one_pass_check_and_the_naming_check_agree() {
        // Every spoiler alone, at each width class, on a row with and without a Hessian: the
        // one-pass check fails exactly where the naming check names a fault.
        type Spoil = fn(&mut AbiRow, usize);
        let spoilers: [Spoil; 16] = [
            |_, _| {},
            |r, _| r.degree = 4,
            |r, _| r.has_hessian = 2,
            |r, _| r.unit = 4,
            |r, _| r.scale = -1.0,
            |r, _| r.scale = f64::NAN,
            |r, _| r.y[1] = f64::INFINITY,
            |r, _| r.y[2] = f64::NAN,
            |r, m| r.a[m - 1] = 2e9,
            |r, m| r.a[m] = f64::NAN,
            |r, _| r.b = f64::NAN,
            |r, _| r.gamma = 0.0,
            |r, _| r.gamma = -2e9,
            |r, m| r.hessian[m - 1][0] = f64::NAN,
            |r, m| r.hessian[0][m] = f64::NAN,
            |r, m| r.hessian[m][m - 1] = f64::INFINITY,
        ];
        for m in [3, 7, 12] {
            for hessian in [0, 1] {
                for (k, spoil) in spoilers.iter().enumerate() {
                    let mut r = AbiRow {
                        y: [-0.1, 0.2, 0.0],
                        degree: 2,
                        gamma: -10.0,
                        has_hessian: hessian,
                        ..AbiRow::EMPTY
                    };
                    r.a[..m].fill(0.5);
                    spoil(&mut r, m);
                    let named = row_fault(&r, 0, m, 1e9).is_err();
                    assert_eq!(
                        !row_sound(&r, m, 1e9),
                        named,
                        "{m} inputs, Hessian {hessian}, spoiler {k}"
                    );
                }
            }
        }
        // At the limit itself: inside; just beyond it: a fault.
        let mut f = frame();
        f.rows[1].a[0] = 1e9;
        f.rows[1].has_hessian = 1;
        f.rows[1].hessian[2][1] = -1e9;
        assert!(row_sound(&f.rows[1], 3, 1e9));
        assert_eq!(
            output_fault(&f, PluginKind::Constraint, ROWS, &OutputLimits::DEFAULT),
            None
        );
        f.rows[1].hessian[2][1] = -1.000_000_1e9;
        assert!(output_fault(&f, PluginKind::Constraint, ROWS, &OutputLimits::DEFAULT).is_some());
    }

    #[test]
    fn a_status_naming_rows_that_do_not_exist_is_a_fault() {
        let mut f = frame();
        f.supervisor.binding = 1 << 5;
        let e = output_fault(&f, PluginKind::Supervisor, ROWS, &OutputLimits::DEFAULT).unwrap();
        assert!(e.contains("beyond the 2 rows"), "{e}");
        f.supervisor.binding = 0b11;
        assert_eq!(
            output_fault(&f, PluginKind::Supervisor, ROWS, &OutputLimits::DEFAULT),
            None
        );
    }

    #[test]
    fn a_hessian_is_checked_over_its_used_block_only() {
        // 7 inputs: rows are read over a width of 8; the eighth column and the eighth row are
        // nobody's.
        for (inputs, width) in [(3, 4), (7, 8), (12, 16)] {
            let mut f = Frame::new(inputs as u32, inputs as u32, Supervised::Joints, 0.001);
            f.row_count = 1;
            f.rows[0] = AbiRow {
                y: [-0.1, 0.0, 0.0],
                degree: 2,
                gamma: -10.0,
                has_hessian: 1,
                ..AbiRow::EMPTY
            };
            let slot = RowSlot { offset: 0, count: 1 };
            let fault = |f: &Frame| output_fault(f, PluginKind::Constraint, slot, &OutputLimits::DEFAULT);
            assert_eq!(fault(&f), None);
            let r = &mut f.rows[0];
            r.hessian[0][inputs] = f64::NAN;
            r.hessian[inputs - 1][width - 1] = 1e300;
            r.hessian[inputs][0] = f64::NAN;
            assert_eq!(fault(&f), None, "{inputs} inputs: beyond the used block");
            f.rows[0].hessian[inputs - 1][inputs - 1] = f64::NAN;
            let e = fault(&f).unwrap();
            assert!(
                e.contains(&format!("row 0 hessian[{}]", inputs - 1)) && e.contains("not finite"),
                "{e}"
            );
            f.rows[0].hessian[inputs - 1][inputs - 1] = 0.0;
            f.rows[0].hessian[1][0] = -1e300;
            let e = fault(&f).unwrap();
            assert!(e.contains("row 0 hessian[1][0]") && e.contains("[limits] row"), "{e}");
        }
    }
}
