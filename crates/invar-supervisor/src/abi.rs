//! Conversions between [`Row`]/[`Report`] and the plugin ABI's frame (feature `abi`).

use crate::{DoubleIntegratorTerms, MAX_INPUTS, Report, Row};
use invar_abi::{AbiRow, Frame, SupervisorStatus};

/// A frame row as a supervisor row; position rows get their double-integrator terms with the
/// frame's supervised velocity.
pub fn row_from_abi(r: &AbiRow, velocity: &[f64; 3]) -> Row {
    let mut row = Row {
        y: r.y,
        degree: r.degree as u8,
        gamma: r.gamma,
        a: [0.0; MAX_INPUTS],
        b: r.b,
        double_integrator: None,
    };
    row.a[..invar_abi::MAX_INPUTS.min(MAX_INPUTS)].copy_from_slice(&r.a[..invar_abi::MAX_INPUTS.min(MAX_INPUTS)]);
    if r.has_hessian == 1 {
        let mut hessian = [[0.0; MAX_INPUTS]; MAX_INPUTS];
        let mut v = [0.0; MAX_INPUTS];
        for i in 0..3 {
            v[i] = velocity[i];
            hessian[i][..3].copy_from_slice(&r.hessian[i]);
        }
        row.double_integrator = Some(DoubleIntegratorTerms { velocity: v, hessian });
    }
    row
}

/// A supervisor row as a frame row (the Hessian's first 3 × 3 block, if any).
pub fn row_to_abi(r: &Row) -> AbiRow {
    let mut out = AbiRow {
        y: r.y,
        degree: r.degree as u32,
        has_hessian: 0,
        gamma: r.gamma,
        a: [0.0; invar_abi::MAX_INPUTS],
        b: r.b,
        hessian: [[0.0; 3]; 3],
    };
    let m = invar_abi::MAX_INPUTS.min(MAX_INPUTS);
    out.a[..m].copy_from_slice(&r.a[..m]);
    if let Some(di) = &r.double_integrator {
        out.has_hessian = 1;
        for i in 0..3 {
            out.hessian[i].copy_from_slice(&di.hessian[i][..3]);
        }
    }
    out
}

/// The frame's rows in use, converted into `out` (capacity [`crate::MAX_ROWS`]); returns the count.
pub fn rows_from_frame(frame: &Frame, out: &mut [Row; crate::MAX_ROWS]) -> usize {
    let n = (frame.row_count as usize).min(crate::MAX_ROWS);
    for i in 0..n {
        out[i] = row_from_abi(&frame.rows[i], &frame.state_velocity);
    }
    n
}

/// A step's report in the frame's form.
pub fn status(report: &Report) -> SupervisorStatus {
    SupervisorStatus {
        considered: report.considered,
        binding: report.binding,
        feasible: report.feasible as u32,
        proposition1: report.proposition1 as u32,
        iterations: report.iterations,
        _reserved: 0,
        phi_max: report.phi_max,
    }
}
