//! `{{name}}`'s tick on hand-made frames, through the entry points `invar` calls (no robot).

use invar_sdk::NominalPlugin;
use invar_sdk::harness::Harness;
use {{lib}}::{{Type}};

#[test]
fn pulls_the_state_toward_the_reference() {
    let mut h = Harness::of::<NominalPlugin<{{Type}}>>().create("kp = 100.0\nkd = 0.0").unwrap();
    h.frame_mut().state_position[..3].copy_from_slice(&[0.1, 0.2, 0.3]);
    h.frame_mut().reference_position[..3].copy_from_slice(&[0.2, 0.2, 0.2]);
    h.tick().unwrap();
    let u = &h.frame().u_nominal[..h.inputs()];
    for (got, want) in u.iter().zip([10.0, 0.0, -10.0]) {
        assert!((got - want).abs() < 1e-9, "{u:?}");
    }
}

#[test]
fn refuses_a_bad_gain_naming_it() {
    let e = Harness::of::<NominalPlugin<{{Type}}>>().create("kp = -1.0").err().unwrap();
    assert_eq!(e.key(), Some("kp"), "{e}");
}
