//! Conversions between [`Row`]/[`StepReport`] and the plugin ABI's frame (feature `abi`).

use crate::prefix::{copy_prefix, copy_width};
use crate::{DoubleIntegratorTerms, InputLimit, MAX_INPUTS, Row, StepReport};
use invar_abi::{AbiRow, Frame, SupervisorStatus};

/// A frame row as a supervisor row for a supervised system of `inputs` inputs; position rows
/// get their double-integrator terms with the frame's supervised velocity.
pub fn row_from_abi(r: &AbiRow, velocity: &[f64; invar_abi::MAX_INPUTS], inputs: usize) -> Row {
    let mut row = Row {
        y: r.y,
        degree: r.degree as u8,
        gamma: r.gamma,
        a: [0.0; MAX_INPUTS],
        b: r.b,
        double_integrator: (r.has_hessian == 1).then_some(DoubleIntegratorTerms {
            velocity: [0.0; MAX_INPUTS],
            hessian: [[0.0; MAX_INPUTS]; MAX_INPUTS],
        }),
    };
    set_from_abi(&mut row, r, velocity, inputs);
    row
}

/// Writes every entry of `row` a frame row sets: y, r, γ, a, b and, if `row` has
/// double-integrator terms, the velocity and the Hessian's `inputs` × `inputs` block.
fn set_from_abi(row: &mut Row, r: &AbiRow, velocity: &[f64; invar_abi::MAX_INPUTS], inputs: usize) {
    row.y = r.y;
    row.degree = r.degree as u8;
    row.gamma = r.gamma;
    let m = invar_abi::MAX_INPUTS.min(MAX_INPUTS);
    let k = inputs.min(m);
    // The used entries by a fixed width (`copy_width`), not the whole capacity: a copy of all
    // of it would touch cache lines nobody reads.
    copy_width(&mut row.a, &r.a, k);
    row.b = r.b;
    if let Some(di) = &mut row.double_integrator {
        copy_width(&mut di.velocity, velocity, k);
        for i in 0..k {
            copy_width(&mut di.hessian[i], &r.hessian[i], k);
        }
    }
}

/// A supervisor row as a frame row (with its Hessian, if any; unit and scale unset).
pub fn row_to_abi(r: &Row) -> AbiRow {
    let mut out = AbiRow {
        a: [0.0; invar_abi::MAX_INPUTS],
        ..AbiRow::EMPTY
    };
    row_into_abi(r, &mut out, invar_abi::MAX_INPUTS);
    out
}

/// Writes `r` into the frame row `out` as [`row_to_abi`] would, for a supervised system of
/// `inputs` inputs: only what a supervisor reads (the gradient's first `inputs` entries, the
/// Hessian's `inputs` × `inputs` block), and the row's `unit` and `scale` are left for the
/// caller.
pub fn row_into_abi(r: &Row, out: &mut AbiRow, inputs: usize) {
    out.y = r.y;
    out.degree = r.degree as u32;
    out.gamma = r.gamma;
    let m = invar_abi::MAX_INPUTS.min(MAX_INPUTS);
    let k = inputs.min(m);
    copy_width(&mut out.a, &r.a, k);
    out.b = r.b;
    match &r.double_integrator {
        Some(di) => {
            out.has_hessian = 1;
            for i in 0..k {
                copy_width(&mut out.hessian[i], &di.hessian[i], k);
            }
        }
        None => out.has_hessian = 0,
    }
}

/// Overwrites `row` with the frame row `r`, as [`row_from_abi`] would, for a reader of its
/// first `inputs` entries, when `row` already has double-integrator terms, or neither has them:
/// the entries beyond `inputs` are left as they are or copied up to a fixed width (every reader
/// of an `inputs`-input row ignores them), since rewriting all of them (or building a whole
/// row, 2 KB) every tick would cost more than the supervisor's own work on the row.
pub fn update_row_from_abi(row: &mut Row, r: &AbiRow, velocity: &[f64; invar_abi::MAX_INPUTS], inputs: usize) {
    if row.double_integrator.is_some() == (r.has_hessian == 1) {
        set_from_abi(row, r, velocity, inputs);
    } else {
        *row = row_from_abi(r, velocity, inputs);
    }
}

/// A position row h(p) ≤ 0 on the supervised double integrator, written straight into the
/// frame row `out` as `row_to_abi(&Row::position(…))` would write it (the same bits), without
/// building either row: y = [h, ∇hᵀv, 0], a = ∇h, b = vᵀ∇²h v, and the Hessian's
/// `gradient.len()` × `gradient.len()` block. Entries beyond that, `unit` and `scale` are left
/// as they are.
pub fn position_into_abi(
    out: &mut AbiRow,
    h: f64,
    gradient: &[f64],
    hessian: &[[f64; MAX_INPUTS]; MAX_INPUTS],
    velocity: &[f64],
    gamma: f64,
) {
    let m = gradient.len().min(velocity.len()).min(MAX_INPUTS);
    let (yd, b) = crate::row::position_rates(gradient, hessian, velocity, m);
    out.y = [h, yd, 0.0];
    out.degree = 2;
    out.gamma = gamma;
    copy_prefix(&mut out.a, gradient, m);
    out.b = b;
    out.has_hessian = 1;
    for i in 0..m {
        copy_prefix(&mut out.hessian[i], &hessian[i], m);
    }
}

/// The frame's rows in use, converted into `out` (capacity [`crate::MAX_ROWS`]); returns the count.
/// `out` is meant to be kept from tick to tick: rows are updated in place
/// ([`update_row_from_abi`]), so a buffer written by anything else must hold only rows made by
/// [`row_from_abi`] (or without double-integrator terms), for the same input count.
pub fn rows_from_frame(frame: &Frame, out: &mut [Row; crate::MAX_ROWS]) -> usize {
    let n = (frame.row_count as usize).min(crate::MAX_ROWS);
    let inputs = frame.inputs as usize;
    for i in 0..n {
        update_row_from_abi(&mut out[i], &frame.rows[i], &frame.state_velocity, inputs);
    }
    n
}

// Every limit a frame can carry fits: none is dropped by the conversion below.
const _: () = assert!(invar_abi::MAX_DOF <= crate::MAX_LIMITS);

/// The frame's input limits in use ([`Frame::input_limits`]), converted into `out`; returns
/// the count.
pub fn input_limits_from_frame(frame: &Frame, out: &mut [InputLimit; crate::MAX_LIMITS]) -> usize {
    let n = (frame.input_limit_count as usize)
        .min(crate::MAX_LIMITS)
        .min(invar_abi::MAX_DOF);
    let m = (frame.inputs as usize).min(invar_abi::MAX_INPUTS).min(MAX_INPUTS);
    for (o, l) in out.iter_mut().zip(&frame.input_limits).take(n) {
        copy_width(&mut o.g, &l.g, m);
        o.lower = l.lower;
        o.upper = l.upper;
        o.step = l.step;
    }
    n
}

/// A step's report in the frame's form.
pub fn status(report: &StepReport) -> SupervisorStatus {
    SupervisorStatus {
        considered: report.considered,
        binding: report.binding,
        feasible: report.feasible as u32,
        proposition1: report.proposition1 as u32,
        iterations: report.iterations,
        unsettled: report.unsettled_phi.is_some() as u32,
        phi_max: report.phi_max,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frame rows with and without a Hessian, in an order that switches between the two.
    fn frame_rows() -> Vec<AbiRow> {
        (0..12)
            .map(|k| {
                let f = k as f64;
                AbiRow {
                    y: [-0.01 * f, 0.1 - 0.02 * f, 0.0],
                    degree: 2,
                    has_hessian: u32::from(k % 3 != 1),
                    unit: 0,
                    _reserved: 0,
                    gamma: -10.0 - f,
                    a: std::array::from_fn(|i| (i as f64 + 1.0) * (f - 5.0)),
                    b: 0.5 * f,
                    scale: 0.0,
                    hessian: std::array::from_fn(|i| {
                        std::array::from_fn(|j| if i < 3 && j < 3 { (i * 3 + j) as f64 + f } else { 0.0 })
                    }),
                }
            })
            .collect()
    }

    #[test]
    fn updating_in_place_equals_converting_afresh() {
        let mut row = Row::new1(0.0, &[0.0], 0.0);
        for (k, r) in frame_rows().iter().enumerate() {
            let mut velocity = [0.0; invar_abi::MAX_INPUTS];
            velocity[..3].copy_from_slice(&[0.1 * k as f64, -0.2, 0.3]);
            update_row_from_abi(&mut row, r, &velocity, 3);
            assert_eq!(row, row_from_abi(r, &velocity, 3), "frame row {k}");
        }
    }
}
