//! `invar plugins` and `invar plugin inspect`, run as a user would.

use crate::common::invar;

#[test]
fn plugins_lists_a_users_library_whatever_its_name() {
    // A plugin under a name of the user's own (the shipped PD, copied as `libmy_ctl.so`).
    let (ok, out, err) = invar(&["plugin", "inspect", "invar_plugin_pd"]);
    assert!(ok, "{err}");
    // Its first line is the file the lookup found.
    let lib = out.lines().next().unwrap_or_default().trim().to_string();
    let dir = std::env::temp_dir().join(format!("invar-user-plugins-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mine = dir.join(format!(
        "{}my_ctl{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    std::fs::copy(&lib, &mine).unwrap();
    let (ok, out, err) = invar(&["plugins", "--plugin-dir", dir.to_str().unwrap()]);
    assert!(ok, "{err}");
    let line = out
        .lines()
        .find(|l| l.split_whitespace().next() == Some("my_ctl"))
        .unwrap_or_else(|| panic!("my_ctl not listed:\n{out}"));
    assert!(line.contains("nominal") && line.contains("writes:"), "{line}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn plugins_lists_every_shipped_plugin_with_its_declaration() {
    let (ok, out, err) = invar(&["plugins"]);
    assert!(ok, "{err}");
    for (library, kind, name) in [
        ("invar_plugin_admittance", "nominal", "admittance"),
        ("invar_plugin_box_cosine_floor", "constraint", "box-cosine-floor"),
        ("invar_plugin_c_pd", "nominal", "c-pd"),
        ("invar_plugin_cbf_qp", "supervisor", "cbf-qp"),
        ("invar_plugin_collision", "constraint", "collision"),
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
        if library == "invar_plugin_c_pd" && std::env::var_os("INVAR_SKIP_C").is_some() {
            continue; // built only with a C compiler
        }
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
    let (theirs, ours) = (invar_abi::ABI_VERSION + 41, invar_abi::ABI_VERSION);
    assert!(
        !ok && err.contains(&format!("ABI version {theirs}, but this host speaks version {ours}")),
        "{err}"
    );
    let (ok, _, err) = invar(&["plugin", "inspect", "invar_plugin_nope"]);
    assert!(
        !ok && err.contains("library not found") && err.contains("libinvar_plugin_nope"),
        "{err}"
    );
}

#[test]
fn a_closed_stdout_ends_the_output_quietly() {
    // As `invar plugins | head -1` does once head has its line: the reader is gone before invar
    // writes. std's print! would panic; invar ends with success and says nothing.
    for args in [
        &["plugins"][..],
        &[
            "robot",
            "inspect",
            concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/vishard3/vishard3.urdf"),
        ][..],
    ] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_invar"))
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success() && !err.contains("panicked"), "{args:?}: {err}");
    }
}
