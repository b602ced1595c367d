//! `--set PATH=VALUE`: scene values overridden from the command line, applied to the scene's
//! text before it is parsed, so that they are checked exactly as the file's own values and the
//! plugins see the scene as it runs (`CreateInfo::scene`).
//!
//! A path is a dotted key path (`model.mass_scale`, `plant.substeps`); in an array, a
//! component is an index (`initial_q.2`), and in `plugins` also a plugin's `name`
//! (`plugins.pd.config.kp`). VALUE is TOML (`1.1`, `[0.7, 0.8, -1.7]`, `"sampled"`, `true`);
//! text that is not TOML is taken as a string (`mode=sampled`). An existing value is replaced;
//! a missing key is added to its table, and a missing table (`[sensors]`) at the end of the
//! file. Errors in an overridden value name the `--set`; every other location stays the file's
//! own line and column.

use std::str::FromStr;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// One `--set PATH=VALUE`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Override {
    /// The key path, dotted.
    pub path: String,
    /// The value as TOML text.
    pub value: String,
}

impl FromStr for Override {
    type Err = OverrideError;

    fn from_str(s: &str) -> Result<Override, OverrideError> {
        let (path, value) = s
            .split_once('=')
            .ok_or_else(|| refused(s, "expected PATH=VALUE, e.g. plugins.pd.config.kp=150"))?;
        let (path, value) = (path.trim(), value.trim());
        if path.is_empty() || path.split('.').any(str::is_empty) {
            return Err(refused(s, format!("the path `{path}` has an empty component")));
        }
        if value.is_empty() {
            return Err(refused(s, "no value after `=`"));
        }
        // TOML as it is; anything else as a string.
        let value = if toml::from_str::<toml::Table>(&format!("v = {value}")).is_ok() {
            value.to_string()
        } else {
            toml::Value::String(value.to_string()).to_string()
        };
        Ok(Override {
            path: path.to_string(),
            value,
        })
    }
}

impl std::fmt::Display for Override {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}={}", self.path, self.value)
    }
}

/// One edit of the text: bytes `start..end` of the original text became `len` bytes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Patch {
    start: usize,
    end: usize,
    len: usize,
    /// The `--set` it came from.
    pub(crate) label: String,
}

/// The original text and the edits that made the scene's text from it.
#[derive(Debug, Clone, Default)]
pub(crate) struct Patched {
    pub(crate) original: String,
    pub(crate) patches: Vec<Patch>,
    /// The overrides as given, in order.
    pub(crate) given: Vec<String>,
}

impl Patched {
    /// The original offset of `offset` in the patched text, and the patch it falls in.
    pub(crate) fn original_offset(&self, offset: usize) -> (usize, Option<&Patch>) {
        let mut shift: isize = 0;
        for p in &self.patches {
            let start = (p.start as isize + shift) as usize;
            if offset < start {
                break;
            }
            if offset < start + p.len.max(1) {
                return (p.start, Some(p));
            }
            shift += p.len as isize - (p.end - p.start) as isize;
        }
        ((offset as isize - shift).max(0) as usize, None)
    }
}

/// Where an override goes in the current text: a value to replace, or text to insert.
enum Edit {
    Replace(std::ops::Range<usize>),
    Insert(usize, String),
}

/// `text` with `overrides` applied in order, and the record of what changed.
pub(crate) fn apply(text: &str, overrides: &[Override]) -> Result<(String, Patched), OverrideError> {
    let mut current = text.to_string();
    let mut patched = Patched {
        original: text.to_string(),
        patches: Vec::new(),
        given: overrides.iter().map(|o| format!("--set {o}")).collect(),
    };
    for o in overrides {
        let edit = locate(&current, o)?;
        let (range, insert, replaces) = match edit {
            Edit::Replace(r) => (r, o.value.clone(), true),
            Edit::Insert(at, t) => (at..at, t, false),
        };
        // In the original's coordinates; a second override of one value is refused (an
        // insertion where another was inserted goes before it).
        let (start, inside) = patched.original_offset(range.start);
        if replaces && inside.is_some() {
            return Err(refused(o, "that value is already set by an earlier --set"));
        }
        let end = start + (range.end - range.start);
        current.replace_range(range, &insert);
        let p = Patch {
            start,
            end,
            len: insert.len(),
            label: format!("--set {o}"),
        };
        let at = patched.patches.partition_point(|q| q.start < start);
        patched.patches.insert(at, p);
    }
    Ok((current, patched))
}

/// The edit that sets `o` in `text`.
fn locate(text: &str, o: &Override) -> Result<Edit, OverrideError> {
    let doc = DeTable::parse(text).map_err(|e| OverrideError::Scene(e.message().to_string()))?;
    let parts: Vec<&str> = o.path.split('.').collect();
    let mut table: &DeTable<'_> = doc.get_ref();
    // Whether every table so far is a plain table reachable by a `[a.b]` header.
    let mut plain = true;
    let mut i = 0;
    while i < parts.len() {
        let key = parts[i];
        let last = i + 1 == parts.len();
        let Some((_, v)) = table.iter().find(|(k, _)| k.get_ref() == key) else {
            return insert(text, table, &parts, i, &o.value, plain).ok_or_else(|| {
                refused(
                    o,
                    format!(
                        "cannot add `{key}` here (no table `{}` to add it to)",
                        parts[..i].join(".")
                    ),
                )
            });
        };
        if last {
            return Ok(Edit::Replace(v.span()));
        }
        match v.get_ref() {
            DeValue::Table(t) => table = t,
            DeValue::Array(a) => {
                plain = false;
                let next = parts[i + 1];
                let element = element(a, next).ok_or_else(|| {
                    let names: Vec<String> = a.iter().filter_map(name_of).collect();
                    refused(
                        o,
                        if names.is_empty() {
                            format!("`{key}` has no element `{next}` (it has {})", a.len())
                        } else {
                            format!(
                                "no {key} entry named or numbered `{next}`; the names are: {}",
                                names.join(", ")
                            )
                        },
                    )
                })?;
                i += 1;
                if i + 1 == parts.len() {
                    return Ok(Edit::Replace(element.span()));
                }
                match element.get_ref() {
                    DeValue::Table(t) => table = t,
                    _ => return Err(refused(o, format!("`{}` is not a table", parts[..=i].join(".")))),
                }
            }
            _ => {
                return Err(refused(
                    o,
                    format!("`{}` is a value, not a table", parts[..=i].join(".")),
                ));
            }
        }
        i += 1;
    }
    Err(refused(o, "empty path"))
}

/// Why a `--set` cannot be applied.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OverrideError {
    /// The override itself: ill-formed, or naming a path the scene cannot take.
    #[error("--set {given}: {reason}")]
    Refused {
        /// The override as given (`PATH=VALUE`).
        given: String,
        /// What is wrong.
        reason: String,
    },
    /// The scene's text (before the overrides) does not parse.
    #[error("the scene does not parse: {0}")]
    Scene(String),
}

/// [`OverrideError::Refused`].
fn refused(given: impl std::fmt::Display, reason: impl Into<String>) -> OverrideError {
    OverrideError::Refused {
        given: given.to_string(),
        reason: reason.into(),
    }
}

/// Element `which` (an index, or the `name` of a table in it) of array `a`.
fn element<'a>(a: &'a [Spanned<DeValue<'a>>], which: &str) -> Option<&'a Spanned<DeValue<'a>>> {
    if let Ok(i) = which.parse::<usize>() {
        return a.get(i);
    }
    a.iter().find(|v| name_of(v).as_deref() == Some(which))
}

/// A table's `name` value.
fn name_of(v: &Spanned<DeValue<'_>>) -> Option<String> {
    match v.get_ref() {
        DeValue::Table(t) => t
            .iter()
            .find(|(k, _)| k.get_ref() == "name")
            .and_then(|(_, v)| match v.get_ref() {
                DeValue::String(s) => Some(s.to_string()),
                _ => None,
            }),
        _ => None,
    }
}

/// The insertion of `parts[i..] = value` into `table` (where `parts[i]` is missing): after the
/// line of the table's last key, or at the top for the root, or as a new `[section]` at the
/// end of the file when every table on the way is a plain one.
fn insert(text: &str, table: &DeTable<'_>, parts: &[&str], i: usize, value: &str, plain: bool) -> Option<Edit> {
    let rest = &parts[i..];
    let dotted = rest.join(".");
    let line = format!("{dotted} = {value}\n");
    if i == 0 {
        return Some(Edit::Insert(0, line));
    }
    // The table's last `key = value` line; a sub-table written under its own `[header]`
    // (a plugin entry's `[plugins.config]`) is not one: a key added after it would land in
    // that header's table, or inside the header itself.
    let under_header = |key_start: usize| {
        let line_start = text[..key_start].rfind('\n').map_or(0, |n| n + 1);
        text[line_start..key_start].trim_start().starts_with('[')
    };
    if let Some((last_key, last)) = table
        .iter()
        .map(|(k, v)| (k.span().start, v.span().end))
        .filter(|&(key, _)| !under_header(key))
        .max_by_key(|(_, end)| *end)
    {
        let end = text[last..].find('\n').map_or(text.len(), |n| last + n + 1);
        let newline = if end == text.len() && !text.ends_with('\n') {
            "\n"
        } else {
            ""
        };
        // Written as that key is: under a `[table]` header by its own name, or, for a table of
        // dotted keys (`model.mass_scale = 0.9`), with the same prefix.
        let line_start = text[..last_key].rfind('\n').map_or(0, |n| n + 1);
        let written = text[line_start..last_key].trim();
        return Some(Edit::Insert(end, format!("{newline}{written}{line}")));
    }
    if plain {
        let header = parts[..i].join(".");
        let sep = if text.ends_with('\n') { "" } else { "\n" };
        return Some(Edit::Insert(text.len(), format!("{sep}\n[{header}]\n{line}")));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(text: &str, sets: &[&str]) -> Result<String, OverrideError> {
        let o: Vec<Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
        apply(text, &o).map(|(t, _)| t)
    }

    const SCENE: &str = "dt = 0.0005\ninitial_q = [0.7, 0.8, -1.8]\n\n[plant]\nfriction = [0.0]\n\n[[plugins]]\nname = \"pd\"\nkind = \"nominal\"\n[plugins.config]\nkp = 200.0\n\n[[plugins]]\nname = \"sup\"\n[plugins.config]\nmode = \"sampled\"\n";

    #[test]
    fn values_are_replaced_added_and_tables_made() {
        let t = set(SCENE, &["plugins.pd.config.kp=150", "initial_q.2=-1.7", "mode_free=1"]).unwrap();
        let v: toml::Table = toml::from_str(&t).unwrap();
        assert_eq!(v["plugins"][0]["config"]["kp"].as_integer(), Some(150));
        assert_eq!(v["initial_q"][2].as_float(), Some(-1.7));
        assert_eq!(v["mode_free"].as_integer(), Some(1));
        let t = set(
            SCENE,
            &[
                "plugins.1.config.mode=exact",
                "plant.substeps=10",
                "sensors.seed=3",
                "plugins.sup.config.extra=[1, 2]",
                "model.mass_scale=1.1",
                "model.inertia_scale=0.9",
            ],
        )
        .unwrap();
        let v: toml::Table = toml::from_str(&t).unwrap();
        assert_eq!(v["plugins"][1]["config"]["mode"].as_str(), Some("exact"));
        assert_eq!(v["plant"]["substeps"].as_integer(), Some(10));
        assert_eq!(v["sensors"]["seed"].as_integer(), Some(3));
        assert_eq!(v["model"]["mass_scale"].as_float(), Some(1.1));
        assert_eq!(
            v["model"]["inertia_scale"].as_float(),
            Some(0.9),
            "a second key of a table added by --set"
        );
        assert_eq!(v["plugins"][1]["config"]["extra"].as_array().map(|a| a.len()), Some(2));
        // The rest of the file is as it was.
        assert_eq!(v["plugins"][0]["config"]["kp"].as_float(), Some(200.0));
    }

    #[test]
    fn a_key_is_added_to_a_plugin_entry_with_a_sub_table() {
        // The entry's `[plugins.config]` comes after its keys: the new key goes before it, by
        // name and by index.
        for path in ["plugins.sup.isolation=process", "plugins.1.isolation=process"] {
            let t = set(SCENE, &[path]).unwrap();
            let v: toml::Table = toml::from_str(&t).unwrap_or_else(|e| panic!("{path}: {e}\n{t}"));
            assert_eq!(v["plugins"][1]["isolation"].as_str(), Some("process"), "{path}");
            assert!(v["plugins"][1]["config"].get("isolation").is_none(), "{path}");
            assert_eq!(v["plugins"][1]["config"]["mode"].as_str(), Some("sampled"), "{path}");
        }
        // Two keys, one into the entry and one into its sub-table.
        let t = set(SCENE, &["plugins.pd.isolation=process", "plugins.pd.config.kd=3.0"]).unwrap();
        let v: toml::Table = toml::from_str(&t).unwrap();
        assert_eq!(v["plugins"][0]["isolation"].as_str(), Some("process"));
        assert_eq!(v["plugins"][0]["config"]["kd"].as_float(), Some(3.0));
        assert_eq!(v["plugins"][0]["config"]["kp"].as_float(), Some(200.0));
    }

    #[test]
    fn bad_paths_are_errors_naming_them() {
        // The override and the reason as data, the text as the user reads it.
        let reason = |e: OverrideError| match e {
            OverrideError::Refused { reason, .. } => reason,
            e => panic!("{e}"),
        };
        let e = set(SCENE, &["plugins.pid.config.kp=1"]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--set plugins.pid.config.kp=1: no plugins entry named or numbered `pid`; the names are: pd, sup"
        );
        let e = set(SCENE, &["dt.x=1"]).unwrap_err();
        assert_eq!(reason(e), "`dt` is a value, not a table");
        let e = set(SCENE, &["kp=1", "kp=2"]).unwrap_err();
        assert!(reason(e).contains("already set"));
        assert!("novalue".parse::<Override>().is_err());
        assert!("a..b=1".parse::<Override>().is_err());
    }

    #[test]
    fn locations_map_back_to_the_file() {
        let o: Vec<Override> = ["plant.substeps=10", "dt=0.001"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        let (t, p) = apply(SCENE, &o).unwrap();
        // `kp` after both edits is where it was in the file.
        let at = t.find("kp = 200.0").unwrap();
        assert_eq!(p.original_offset(at), (SCENE.find("kp = 200.0").unwrap(), None));
        // The new value is inside its patch.
        let at = t.find("substeps").unwrap();
        assert!(
            p.original_offset(at)
                .1
                .is_some_and(|q| q.label == "--set plant.substeps=10")
        );
    }
}
