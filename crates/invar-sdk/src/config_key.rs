//! Which key of a plugin's TOML config an error points at, so that the host can locate it in
//! the scene: ``key `waypoints[2]`: invalid length 2, expected an array of length 4``.

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The key path (`kp`, `gains.kd`, `waypoints[2]`) whose key or value in `text` holds byte
/// `offset`, innermost first found; `None` outside every key.
pub fn key_at(text: &str, offset: usize) -> Option<String> {
    let doc = DeTable::parse(text).ok()?;
    let mut path = String::new();
    in_table(doc.get_ref(), offset, &mut path).then_some(path)
}

fn in_table(table: &DeTable<'_>, offset: usize, path: &mut String) -> bool {
    for (key, value) in table.iter() {
        let (k, v) = (key.span(), value.span());
        if k.contains(&offset) || v.contains(&offset) {
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(key.get_ref());
            in_value(value, offset, path);
            return true;
        }
    }
    // A `[section]` table's span does not cover its lines: look inside every table.
    for (key, value) in table.iter() {
        if let DeValue::Table(t) = value.get_ref() {
            let mut inner = String::new();
            if in_table(t, offset, &mut inner) {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(key.get_ref());
                path.push('.');
                path.push_str(&inner);
                return true;
            }
        }
    }
    false
}

fn in_value(value: &Spanned<DeValue<'_>>, offset: usize, path: &mut String) {
    match value.get_ref() {
        DeValue::Table(t) => {
            in_table(t, offset, path);
        }
        DeValue::Array(a) => {
            if let Some((i, v)) = a.iter().enumerate().find(|(_, v)| v.span().contains(&offset)) {
                path.push_str(&format!("[{i}]"));
                in_value(v, offset, path);
            }
        }
        _ => {}
    }
}

/// The error for a config that does not parse: at its key where the error's span lies within
/// one (shown ``key `PATH`: MESSAGE``), else the message alone. An error about the whole config
/// (a missing field: toml gives it an empty span at the start) names no key: the key it starts
/// with is not at fault.
pub fn config_error(text: &str, e: &toml::de::Error) -> crate::Error {
    match e.span().filter(|s| !s.is_empty()).and_then(|s| key_at(text, s.start)) {
        Some(key) => crate::Error::at_key(key, e.message()),
        None => crate::Error::new(e.message()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_their_key_even_inside_arrays_and_tables() {
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct C {
            kp: f64,
            waypoints: Vec<[f64; 2]>,
            gains: Option<G>,
        }
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct G {
            kd: f64,
        }
        let err = |text: &str| config_error(text, &toml::from_str::<C>(text).unwrap_err()).to_string();
        assert_eq!(
            err("kp = \"200\"\nwaypoints = []\n").split(':').next(),
            Some("key `kp`")
        );
        let e = err("kp = 1.0\nwaypoints = [[1.0, 2.0], [3.0]]\n");
        assert!(e.starts_with("key `waypoints[1]`: invalid length 1"), "{e}");
        let e = err("kp = 1.0\nwaypoints = []\n[gains]\nkd = true\n");
        assert!(e.starts_with("key `gains.kd`: invalid type"), "{e}");
        // The host sends flat TOML (dotted keys, one leaf per line): the same keys come out.
        let e = err("gains.kd = true\nkp = 1.0\nwaypoints = []\n");
        assert!(e.starts_with("key `gains.kd`: invalid type"), "{e}");
        let e = err("kp = 1.0\nwaypoints = []\nkpp = 2.0\n");
        assert!(e.starts_with("key `kpp`: unknown field `kpp`"), "{e}");
        // A missing field is the config's, not its first key's.
        let e = err("kp = 1.0\n");
        assert!(e.starts_with("missing field `waypoints`"), "{e}");
        // Inside a table, the table's.
        let e = err("kp = 1.0\nwaypoints = []\n[gains]\n");
        assert!(!e.contains("key `kp`"), "{e}");
    }
}
