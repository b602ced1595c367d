//! `{{name}}`'s tick on hand-made frames, through the entry points `invar` calls (no robot).

use invar_sdk::harness::Harness;
use invar_sdk::{AbiRow, SupervisorPlugin};
use {{lib}}::{{Type}};

/// A ceiling row z − 0.4 ≤ 0 at `z`, moving up at `vz`.
fn ceiling(z: f64, vz: f64) -> AbiRow {
    let mut row = AbiRow::EMPTY;
    row.y = [z - 0.4, vz, 0.0];
    row.degree = 2;
    row.gamma = -30.0;
    row.a[2] = 1.0;
    row.scale = 1.0;
    row
}

#[test]
fn passes_the_nominal_through_inside_and_brakes_outside() {
    let mut h = Harness::of::<SupervisorPlugin<{{Type}}>>().create("brake_time = 0.02").unwrap();
    h.frame_mut().row_count = 1;
    h.frame_mut().u_nominal[..3].copy_from_slice(&[1.0, 2.0, 3.0]);
    h.frame_mut().rows[0] = ceiling(0.3, 0.5);
    h.tick().unwrap();
    assert_eq!(&h.frame().u_corrected[..3], &[1.0, 2.0, 3.0]);
    h.frame_mut().rows[0] = ceiling(0.41, 0.5);
    h.tick().unwrap();
    let u = h.frame().u_corrected;
    assert_eq!(&u[..2], &[1.0, 2.0]);
    assert!((u[2] + 0.5 / 0.02).abs() < 1e-9, "{u:?}");
    assert_eq!(h.frame().supervisor.binding, 1);
}
