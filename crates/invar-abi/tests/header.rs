//! The committed C header `include/invar_plugin.h` is what cbindgen generates from this crate.
//! Run with `INVAR_BLESS=1` to rewrite it after an ABI change.

use std::collections::HashMap;

/// C names of the Rust constants: `INVAR_` and, for the bit and unit modules, the module's
/// role (`fields::TIME` is `INVAR_FIELD_TIME`), so that nothing collides with a plugin's own.
fn renames() -> HashMap<String, String> {
    let mut map = HashMap::new();
    for c in [
        "ABI_VERSION",
        "MAX_DOF",
        "MAX_ROWS",
        "MAX_INPUTS",
        "MAX_BODIES",
        "NAME_BYTES",
        "ERROR_BYTES",
    ] {
        map.insert(c.to_string(), format!("INVAR_{c}"));
    }
    for (_, name) in invar_abi::fields::NAMES {
        let c = name.to_uppercase();
        map.insert(c.clone(), format!("INVAR_FIELD_{c}"));
    }
    map.insert("HOST".into(), "INVAR_FIELD_HOST".into());
    for c in ["NONE", "METRE", "RADIAN", "OTHER"] {
        map.insert(c.to_string(), format!("INVAR_UNIT_{c}"));
    }
    map
}

/// Rust doc links (`[`Frame::rows`]`) as the C names they mean (`InvarFrame.rows`).
fn c_doc_links(text: &str, renames: &HashMap<String, String>) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find("[`") {
        let Some(j) = rest[i..].find("`]") else { break };
        let name = &rest[i + 2..i + j];
        out.push_str(&rest[..i]);
        let c = match name.split_once("::") {
            Some(("Status", code)) => format!("INVAR_STATUS_{code}"),
            Some((ty, field)) => format!("Invar{ty}.{field}"),
            None if renames.contains_key(name) => renames[name].clone(),
            None if name == "fields" => "INVAR_FIELD_*".into(),
            None if name == "units" => "INVAR_UNIT_*".into(),
            None if name.starts_with(char::is_uppercase) => format!("Invar{name}"),
            None => name.to_string(),
        };
        out.push('`');
        out.push_str(&c);
        out.push('`');
        rest = &rest[i + j + 2..];
    }
    out.push_str(rest);
    out
}

/// cbindgen writes a `Status` constant as a C compound literal, which C++ cannot use: the
/// header gives the codes as plain integers instead (`INVAR_STATUS_OK 0`).
fn integer_status_codes(text: &str) -> String {
    text.lines()
        .map(|line| match line.strip_prefix("#define InvarStatus_") {
            Some(rest) => {
                let (name, value) = rest.split_once(' ').expect("a status constant");
                let code = value
                    .trim_start_matches("(InvarStatus){ .code = ")
                    .trim_end_matches(" }");
                format!("#define INVAR_STATUS_{name} {code}")
            }
            None => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

#[test]
fn c_header_is_current() {
    let crate_dir = env!("CARGO_MANIFEST_DIR");
    let read = |f: &str| std::fs::read_to_string(format!("{crate_dir}/include/{f}")).unwrap();
    let mut config = cbindgen::Config {
        language: cbindgen::Language::C,
        // The guard by hand, so that the trailer's closing `extern "C"` brace is inside it.
        header: Some(format!(
            "{}\n\n#ifndef INVAR_PLUGIN_H\n#define INVAR_PLUGIN_H",
            read("preamble.txt").trim_end()
        )),
        // The rows' 64-byte alignment (`#[repr(align(64))]`), for GCC, Clang and MSVC.
        after_includes: Some(
            "\n#if defined(_MSC_VER)\n#define INVAR_ALIGNED(n) __declspec(align(n))\n#else\n\
             #define INVAR_ALIGNED(n) __attribute__((aligned(n)))\n#endif\n\n\
             #if defined(__cplusplus)\nextern \"C\" {\n#endif"
                .into(),
        ),
        trailer: Some(format!(
            "{}\n\n#endif  /* INVAR_PLUGIN_H */",
            read("trailer.txt").trim_end()
        )),
        documentation: true,
        cpp_compat: true,
        usize_is_size_t: true,
        ..Default::default()
    };
    // Every ABI type, whether or not a function in this crate mentions it; all names get the
    // `Invar` prefix so that C plugins do not collide with other headers.
    config.export.include = [
        "PluginDeclaration",
        "Frame",
        "AbiRow",
        "CreateInfo",
        "CreateResult",
        "RowSlot",
        "Status",
        "SupervisorStatus",
        "PluginKind",
        "LogLevel",
        "LogFn",
        "CreateFn",
        "TickFn",
        "EvaluateFn",
        "DestroyFn",
        "SaveStateFn",
        "LoadStateFn",
        "AllocationsFn",
        "DeclarationFn",
    ]
    .map(String::from)
    .to_vec();
    // The host's checks (`check`, feature `check`) are Rust only, not ABI.
    config.export.exclude = vec!["OutputLimits".into()];
    config.export.prefix = Some("Invar".into());
    config.layout.aligned_n = Some("INVAR_ALIGNED".into());
    let renames = renames();
    config.export.rename = renames.clone();
    config.export.renaming_overrides_prefixing = true;
    // Enum constants carry their type's name (`InvarPluginKind_Nominal`), so that they do not
    // collide with a C plugin's own names.
    config.enumeration.prefix_with_name = true;
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen parses invar-abi")
        .write(&mut generated);
    let generated = integer_status_codes(&c_doc_links(&String::from_utf8(generated).unwrap(), &renames));
    let path = format!("{crate_dir}/include/invar_plugin.h");
    if std::env::var_os("INVAR_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
        eprintln!("INVAR_BLESS: include/invar_plugin.h rewritten; its staleness is not checked in this run");
    } else {
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == generated,
            "include/invar_plugin.h is stale: rerun with INVAR_BLESS=1"
        );
    }
    // It is valid C and C++ for plugin authors, both headers included twice.
    let probe = std::env::temp_dir().join(format!("invar-header-probe-{}.c", std::process::id()));
    std::fs::write(
        &probe,
        "#include \"invar_config.h\"\n#include \"invar_plugin.h\"\n#include \"invar_config.h\"\n\
         INVAR_EXPORT const InvarPluginDeclaration *invar_plugin_declaration(void);\n\
         int probe(void) { return INVAR_STATUS_OK + INVAR_ABI_VERSION; }\n",
    )
    .unwrap();
    for (compiler, lang) in [("cc", "c"), ("c++", "c++")] {
        let status = std::process::Command::new(compiler)
            .args(["-fsyntax-only", "-Wall", "-Wextra", "-Werror", "-x", lang])
            .arg(format!("-I{crate_dir}/include"))
            .arg(&probe)
            .status();
        match status {
            Ok(status) => assert!(status.success(), "the headers do not compile as {lang}"),
            Err(e) if std::env::var_os("INVAR_SKIP_C").is_some() => {
                eprintln!("SKIPPED (INVAR_SKIP_C): the headers are not checked as {lang}: no `{compiler}` ({e})")
            }
            Err(e) => panic!(
                "no `{compiler}` to check the headers as {lang} ({e}): install a C/C++ compiler, or set \
                 INVAR_SKIP_C=1 to skip the C tests"
            ),
        }
    }
    let _ = std::fs::remove_file(&probe);
    // What the preamble promises is there, under the names it uses.
    let symbol = std::str::from_utf8(invar_abi::DECLARATION_SYMBOL)
        .unwrap()
        .trim_end_matches('\0');
    assert!(generated.contains(&format!("#define INVAR_DECLARATION_SYMBOL \"{symbol}\"")));
    for (name, status) in [
        ("OK", invar_abi::Status::OK),
        ("ERROR", invar_abi::Status::ERROR),
        ("BAD_CONFIG", invar_abi::Status::BAD_CONFIG),
        ("PANIC", invar_abi::Status::PANIC),
    ] {
        let line = format!("#define INVAR_STATUS_{name} {}", status.code);
        assert!(generated.contains(&line), "{line} missing from the header");
    }
    for name in [
        "InvarPluginDeclaration",
        "InvarFrame",
        "InvarAbiRow",
        "InvarCreateInfo",
        "InvarCreateResult",
        "INVAR_ABI_VERSION",
        "INVAR_MAX_ROWS",
        "INVAR_FIELD_STATE",
        "INVAR_UNIT_METRE",
        "InvarLogLevel_Error",
        "InvarPluginKind_Nominal",
        "INVAR_EXPORT",
    ] {
        assert!(generated.contains(name), "{name} missing from the header");
    }
    assert!(!generated.contains("[`"), "a Rust doc link is left in the header");
}
