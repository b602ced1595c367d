//! The host's modules import downward: the graph of `crate::` and `super::` paths between its
//! source files has no circle, and every import between two of its top-level folders is one
//! that ARCHITECTURE.md's table of the host's folders allows (the table is read from the
//! document, so the map and the code cannot drift apart).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The host's source files by module path (`sim::tick`, `scene`, `lib` for the crate root).
fn modules() -> BTreeMap<String, String> {
    fn walk(dir: &Path, root: &Path, out: &mut BTreeMap<String, String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                if path.file_name().is_some_and(|n| n != "bin") {
                    walk(&path, root, out);
                }
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let rel = path.strip_prefix(root).unwrap().with_extension("");
            let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
            if parts.last().is_some_and(|p| p == "mod") {
                parts.pop();
            }
            let text = std::fs::read_to_string(&path).unwrap();
            // Unit tests are not part of the graph.
            let text = match text.find("#[cfg(test)]") {
                Some(i) => text[..i].to_string(),
                None => text,
            };
            out.insert(parts.join("::"), text);
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = BTreeMap::new();
    walk(&root, &root, &mut out);
    out
}

/// Comments and string literals blanked (a path in a doc comment is not an import).
fn code(text: &str) -> String {
    text.lines()
        .map(|l| {
            let l = match l.find("//") {
                Some(i) => &l[..i],
                None => l,
            };
            let mut out = String::new();
            let mut in_str = false;
            let mut prev = ' ';
            for c in l.chars() {
                if c == '"' && prev != '\\' {
                    in_str = !in_str;
                }
                out.push(if in_str { ' ' } else { c });
                prev = c;
            }
            out
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The paths a file names from `prefix` on (`crate::`), with `use prefix::{a::B, c}` groups
/// expanded one level.
fn paths(code: &str, prefix: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let before = rest[..i].chars().last();
        rest = &rest[i + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let mut groups = vec![String::new()];
        if let Some(body) = rest.strip_prefix('{') {
            let mut depth = 1;
            let mut item = String::new();
            for c in body.chars() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    _ => {}
                }
                if depth == 0 {
                    break;
                }
                if c == ',' && depth == 1 {
                    groups.push(std::mem::take(&mut item));
                } else {
                    item.push(c);
                }
            }
            groups.push(item);
        } else {
            groups = vec![
                rest.chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                    .collect(),
            ];
        }
        for g in groups {
            let g: String = g.chars().filter(|c| !c.is_whitespace()).collect();
            let segs: Vec<String> = g
                .split("::")
                .map(|s| {
                    s.chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect::<String>()
                })
                .take_while(|s| !s.is_empty())
                .collect();
            if !segs.is_empty() {
                out.push(segs);
            }
        }
    }
    out
}

/// The module a path names: its longest prefix that is a file.
fn resolve(segs: &[String], files: &BTreeSet<String>) -> Option<String> {
    (1..=segs.len())
        .rev()
        .map(|n| segs[..n].join("::"))
        .find(|m| files.contains(m))
}

/// Edges file → file.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let modules = modules();
    let files: BTreeSet<String> = modules.keys().cloned().collect();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, text) in &modules {
        let code = code(text);
        let own: Vec<String> = if m == "lib" {
            vec![]
        } else {
            m.split("::").map(String::from).collect()
        };
        let mut targets = Vec::new();
        for p in paths(&code, "crate::") {
            targets.extend(resolve(&p, &files));
        }
        // `super::x` in module `a::b` (whether `a/b.rs` or `a/b/mod.rs`) names `a::x`.
        for p in paths(&code, "super::") {
            let mut full: Vec<String> = own[..own.len().saturating_sub(1)].to_vec();
            full.extend(p);
            targets.extend(resolve(&full, &files));
        }
        // A parent naming its own child (`mod x; pub use x::Y;`) is how a folder shows its
        // parts, not an import: only edges to modules outside the file's own subtree count.
        for t in targets {
            if m != "lib" && t != *m && !t.starts_with(&format!("{m}::")) {
                edges.entry(m.clone()).or_default().insert(t);
            }
        }
        edges.entry(m.clone()).or_default();
    }
    edges
}

#[test]
fn the_host_s_files_import_without_a_circle() {
    let edges = graph();
    // Depth-first search for a back edge; the circle is printed from the stack.
    fn visit(
        m: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(m.to_string(), 1);
        stack.push(m.to_string());
        for t in edges.get(m).into_iter().flatten() {
            match state.get(t.as_str()).copied().unwrap_or(0) {
                1 => {
                    let from = stack.iter().position(|s| s == t).unwrap();
                    let mut circle = stack[from..].to_vec();
                    circle.push(t.clone());
                    return Some(circle);
                }
                0 => {
                    if let Some(c) = visit(t, edges, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(m.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in edges.keys() {
        if state.get(m.as_str()).copied().unwrap_or(0) == 0 {
            let mut stack = Vec::new();
            if let Some(circle) = visit(m, &edges, &mut state, &mut stack) {
                panic!("an import circle: {}", circle.join(" → "));
            }
        }
    }
    // The graph is not empty: the search saw the host's files and their imports.
    assert!(
        edges.len() > 20 && edges.values().map(BTreeSet::len).sum::<usize>() > 40,
        "{edges:?}"
    );
}

/// ARCHITECTURE.md's rows `| \`folder/\` | … | \`a/\`, \`b/\` |` under the heading of the host's
/// folders: each top-level folder (or file) and what it may import.
fn allowed() -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../ARCHITECTURE.md")).unwrap();
    let section = text
        .split("\n## ")
        .find(|s| s.starts_with("The host's folders"))
        .expect("ARCHITECTURE.md has a section `## The host's folders`");
    let mut out = BTreeMap::new();
    for line in section.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        let name = |c: &str| {
            c.trim_matches('`')
                .trim_end_matches('/')
                .trim_end_matches(".rs")
                .to_string()
        };
        let folder = name(cells[0]);
        let may: BTreeSet<String> = cells[cells.len() - 1]
            .split(',')
            .map(str::trim)
            .filter(|c| c.starts_with('`'))
            .map(name)
            .collect();
        out.insert(folder, may);
    }
    out
}

#[test]
fn every_import_between_the_host_s_folders_is_one_the_map_allows() {
    let allowed = allowed();
    let top = |m: &str| m.split("::").next().unwrap().to_string();
    let mut wrong = Vec::new();
    for (m, targets) in graph() {
        let from = top(&m);
        if from == "lib" {
            continue;
        }
        let may = allowed
            .get(&from)
            .unwrap_or_else(|| panic!("ARCHITECTURE.md's table of the host's folders has no row for `{from}`"));
        for t in targets {
            let to = top(&t);
            if to != from && !may.contains(&to) {
                wrong.push(format!("{m} imports {t}, but `{from}` may import only {may:?}"));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
