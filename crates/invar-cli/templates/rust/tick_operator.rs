//! `{{name}}`'s tick on hand-made frames, through the entry points `invar` calls (no robot).

use invar_sdk::OperatorPlugin;
use invar_sdk::harness::Harness;
use {{lib}}::{{Type}};

#[test]
fn pulls_toward_the_point_capped_at_max_force() {
    let config = "point = [0.3, 0.25, 0.4]\nstiffness = 20.0\nmax_force = 2.0";
    let mut h = Harness::of::<OperatorPlugin<{{Type}}>>().create(config).unwrap();
    h.frame_mut().tool_position = [0.3, 0.25, 0.35];
    h.tick().unwrap();
    let f = h.frame().operator_force;
    assert!(f[0].abs() < 1e-12 && (f[2] - 1.0).abs() < 1e-12, "{f:?}");
    h.frame_mut().tool_position = [0.3, 0.25, 0.0];
    h.tick().unwrap();
    assert!((h.frame().operator_force[2] - 2.0).abs() < 1e-12);
}
