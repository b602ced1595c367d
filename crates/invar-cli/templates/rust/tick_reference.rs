//! `{{name}}`'s tick on hand-made frames, through the entry points `invar` calls (no robot).

use invar_sdk::ReferencePlugin;
use invar_sdk::harness::Harness;
use {{lib}}::{{Type}};

#[test]
fn the_velocity_is_the_derivative_of_the_position() {
    let config = "center = [0.2, 0.24, 0.37]\nradius = 0.08\nperiod = 4.0";
    let mut h = Harness::of::<ReferencePlugin<{{Type}}>>().create(config).unwrap();
    let dt = h.frame().dt;
    h.tick().unwrap();
    let (x0, v0) = (h.frame().reference_position, h.frame().reference_velocity);
    h.tick().unwrap();
    let x1 = h.frame().reference_position;
    for i in 0..3 {
        let fd = (x1[i] - x0[i]) / dt;
        assert!((fd - v0[i]).abs() < 1e-3, "axis {i}: {fd} against {}", v0[i]);
    }
    // It starts on the circle's rightmost point.
    assert!((x0[0] - 0.28).abs() < 1e-12, "{x0:?}");
}

#[test]
fn refuses_a_bad_radius_naming_it() {
    let e = Harness::of::<ReferencePlugin<{{Type}}>>()
        .create("center = [0.0, 0.0, 0.0]\nradius = 0.0\nperiod = 1.0")
        .err()
        .unwrap();
    assert_eq!(e.key(), Some("radius"), "{e}");
}
