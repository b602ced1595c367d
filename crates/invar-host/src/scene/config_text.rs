//! The config text a plugin's `create` receives: the scene's `[plugins.config]` table as flat
//! TOML, one line per leaf, `dotted.key = value`, the value inline (`kp = 200.0`,
//! `gains.kd = 28.0`, `waypoints = [[0.0, 0.288], [2.0, 0.479]]`, `mode = "sampled"`).
//!
//! It is valid TOML, so a Rust plugin deserialises it as any table; and a C plugin finds a key
//! by scanning lines for `key = `, without a TOML parser (`include/invar_config.h`).

/// `table` as flat TOML: depth first, keys in the table's (sorted) order, one `path = value` line per
/// non-table value (an empty table is a leaf, `{}`).
pub fn flat_toml(table: &toml::Table) -> String {
    let mut out = String::new();
    for (key, value) in table {
        leaf(&bare_or_quoted(key), value, &mut out);
    }
    out
}

fn leaf(path: &str, value: &toml::Value, out: &mut String) {
    match value {
        toml::Value::Table(t) if !t.is_empty() => {
            for (key, value) in t {
                leaf(&format!("{path}.{}", bare_or_quoted(key)), value, out);
            }
        }
        _ => {
            out.push_str(path);
            out.push_str(" = ");
            out.push_str(&value.to_string());
            out.push('\n');
        }
    }
}

/// A key as TOML writes it: bare when it may be, else a quoted string.
fn bare_or_quoted(key: &str) -> String {
    if !key.is_empty() && key.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-') {
        key.to_string()
    } else {
        toml::Value::String(key.to_string()).to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_text_parses_back_to_the_same_table() {
        let text = r#"
kp = 200.0
mode = "sampled"
"odd key" = 1
waypoints = [[0.0, 0.288], [2.0, 0.479]]
empty = {}
[gains]
kd = 28.0
[gains.inner]
on = true
"#;
        let table: toml::Table = toml::from_str(text).unwrap();
        let flat = flat_toml(&table);
        assert_eq!(
            flat,
            "empty = {}\ngains.inner.on = true\ngains.kd = 28.0\nkp = 200.0\nmode = \"sampled\"\n\
             \"odd key\" = 1\nwaypoints = [[0.0, 0.288], [2.0, 0.479]]\n"
        );
        let back: toml::Table = toml::from_str(&flat).unwrap();
        assert_eq!(back, table);
    }
}
