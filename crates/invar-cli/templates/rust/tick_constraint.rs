//! `{{name}}`'s rows on hand-made frames, through the entry points `invar` calls (no robot).

use invar_sdk::ConstraintPlugin;
use invar_sdk::harness::Harness;
use {{lib}}::{{Type}};

const CONFIG: &str = "normal = [0.0, 0.0, 2.0]\noffset = 0.42\ngamma = -30.0";

#[test]
fn the_row_is_the_signed_distance_to_the_plane() {
    let mut h = Harness::of::<ConstraintPlugin<{{Type}}>>().create(CONFIG).unwrap();
    assert_eq!(h.row_names(), ["plane"]);
    h.frame_mut().state_position[..3].copy_from_slice(&[0.3, 0.2, 0.40]);
    h.frame_mut().state_velocity[..3].copy_from_slice(&[0.0, 0.0, 0.5]);
    h.tick().unwrap();
    let row = h.rows()[0];
    assert!((row.y[0] - (0.40 - 0.42)).abs() < 1e-12, "{:?}", row.y);
    assert!((row.y[1] - 0.5).abs() < 1e-12, "{:?}", row.y);
    assert_eq!(row.degree, 2);
    assert_eq!(&row.a[..3], &[0.0, 0.0, 1.0]);
}

#[test]
fn refuses_a_zero_normal_naming_it() {
    let e = Harness::of::<ConstraintPlugin<{{Type}}>>()
        .create("normal = [0.0, 0.0, 0.0]\noffset = 0.0\ngamma = -1.0")
        .err()
        .unwrap();
    assert_eq!(e.key(), Some("normal"), "{e}");
}
