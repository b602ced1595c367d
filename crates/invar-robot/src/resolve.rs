//! Resolution of resource URIs (`package://`, `file://`, relative paths) to existing files.
//!
//! `urdf_rs::utils::expand_package_path` panics on unresolvable packages and shells out to
//! `rospack`; this module does neither.

use std::path::{Path, PathBuf};

/// Resolves a URDF resource reference to a path that exists.
///
/// - `package://NAME/rest`: `NAME` is looked for as a directory among the ancestors of `base`
///   (the URDF's directory) and their children, then in each entry of `ROS_PACKAGE_PATH`.
/// - `file:///abs/path` and absolute paths are taken as they are.
/// - Relative paths are relative to `base` (or the working directory without one).
///
/// Returns a human-readable reason on failure.
pub fn resolve_resource(uri: &str, base: Option<&Path>) -> Result<PathBuf, String> {
    let exists = |p: PathBuf| {
        if p.is_file() {
            Ok(p)
        } else {
            Err(format!("file {} does not exist", p.display()))
        }
    };
    if let Some(rest) = uri.strip_prefix("package://") {
        let (package, inner) = rest
            .split_once('/')
            .ok_or_else(|| "a package URI needs a path after the package name".to_string())?;
        if package.is_empty() {
            return Err("the package name is empty".into());
        }
        let mut searched = Vec::new();
        let mut candidates: Vec<PathBuf> = Vec::new();
        if let Some(base) = base {
            for dir in base.ancestors() {
                let dir = if dir.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    dir
                };
                if dir.file_name().is_some_and(|n| n == package) {
                    candidates.push(dir.to_path_buf());
                }
                candidates.push(dir.join(package));
            }
        }
        if let Some(paths) = std::env::var_os("ROS_PACKAGE_PATH") {
            for dir in std::env::split_paths(&paths) {
                candidates.push(dir.join(package));
            }
        }
        for root in candidates {
            let p = root.join(inner);
            if p.is_file() {
                return Ok(p);
            }
            searched.push(root.display().to_string());
        }
        return Err(format!(
            "package `{package}` with file `{inner}` not found (searched {})",
            if searched.is_empty() {
                "nowhere: no URDF directory and no ROS_PACKAGE_PATH".to_string()
            } else {
                searched.join(", ")
            }
        ));
    }
    if let Some(rest) = uri.strip_prefix("file://") {
        return exists(PathBuf::from(rest));
    }
    if uri.contains("://") {
        return Err("only package://, file:// and plain paths are supported".into());
    }
    let p = Path::new(uri);
    if p.is_absolute() {
        exists(p.to_path_buf())
    } else {
        exists(base.unwrap_or(Path::new(".")).join(p))
    }
}
