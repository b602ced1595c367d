//! `invar plugins` and `invar plugin inspect`, run as a user would.

mod common;

use common::invar;

#[test]
fn plugins_lists_every_shipped_plugin_with_its_declaration() {
    let (ok, out, err) = invar(&["plugins"]);
    assert!(ok, "{err}");
    for (library, kind, name) in [
        ("invar_plugin_admittance", "nominal", "admittance"),
        ("invar_plugin_box_cosine_floor", "constraint", "box-cosine-floor"),
        ("invar_plugin_cbf_qp", "supervisor", "cbf-qp"),
        ("invar_plugin_cylinder_sector", "constraint", "cylinder-sector"),
        ("invar_plugin_halfspaces", "constraint", "halfspaces"),
        ("invar_plugin_hand", "operator", "hand"),
        ("invar_plugin_invariance", "supervisor", "invariance"),
        ("invar_plugin_joint_limits", "constraint", "joint-limits"),
        ("invar_plugin_joint_pd", "nominal", "joint-pd"),
        ("invar_plugin_operational_space", "nominal", "operational-space"),
        ("invar_plugin_passthrough", "supervisor", "passthrough"),
        ("invar_plugin_pd", "nominal", "pd"),
        ("invar_plugin_spline", "reference", "spline"),
        ("invar_plugin_tool_cone", "constraint", "tool-cone"),
    ] {
        let line = out
            .lines()
            .find(|l| l.split_whitespace().next() == Some(library))
            .unwrap_or_else(|| panic!("{library} not listed:\n{out}"));
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(&words[1..3], [kind, name], "{line}");
        assert!(line.contains("writes:"), "{line}");
    }
}

#[test]
fn inspect_says_why_a_library_is_refused() {
    let (ok, out, err) = invar(&["plugin", "inspect", "invar_plugin_pd"]);
    assert!(
        ok && out.contains("kind      nominal") && out.contains("writes    u_nominal"),
        "{err}\n{out}"
    );
    let (ok, _, err) = invar(&["plugin", "inspect", "invar_plugin_test_bad_version"]);
    assert!(
        !ok && err.contains("ABI version 43, but this host speaks version 2"),
        "{err}"
    );
    let (ok, _, err) = invar(&["plugin", "inspect", "invar_plugin_nope"]);
    assert!(
        !ok && err.contains("library not found") && err.contains("libinvar_plugin_nope"),
        "{err}"
    );
}
