//! Resolution of resource URIs (`package://`, `file://`, relative paths) to existing files.
//!
//! `urdf_rs::utils::expand_package_path` panics on unresolvable packages and shells out to
//! `rospack`; this module does neither.

use std::path::{Path, PathBuf};

/// Why a resource reference did not resolve.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ResolveError {
    /// The path it names is not a file.
    #[error("file {} does not exist", .0.display())]
    NoFile(PathBuf),
    /// `package://NAME` without a path after the name.
    #[error("a package URI needs a path after the package name")]
    NoPackagePath,
    /// `package:////…`: no package name (after the one empty host `package:///` may have).
    #[error("the package name is empty")]
    EmptyPackage,
    /// No candidate directory of the package holds the file.
    #[error(
        "package `{package}` with file `{file}` not found (searched {})",
        if searched.is_empty() { "nowhere: no URDF directory and no ROS_PACKAGE_PATH".to_string() } else { searched.join(", ") }
    )]
    PackageNotFound {
        /// The package's name.
        package: String,
        /// The path inside it.
        file: String,
        /// The directories looked in.
        searched: Vec<String>,
    },
    /// A scheme other than `package://` and `file://`.
    #[error("only package://, file:// and plain paths are supported")]
    Scheme,
}

/// Resolves a URDF resource reference to a path that exists.
///
/// - `package://NAME/rest` (or `package:///NAME/rest`): `NAME` is looked for as a directory
///   among the ancestors of `base` (the URDF's directory) and their children, then in each
///   entry of `ROS_PACKAGE_PATH`.
/// - `file:///abs/path` and absolute paths are taken as they are.
/// - Relative paths are relative to `base` (or the working directory without one).
///
/// Fails with why it did not resolve.
pub fn resolve_resource(uri: &str, base: Option<&Path>) -> Result<PathBuf, ResolveError> {
    let exists = |p: PathBuf| {
        if p.is_file() {
            Ok(p)
        } else {
            Err(ResolveError::NoFile(p))
        }
    };
    if let Some(rest) = uri.strip_prefix("package://") {
        // `package:///NAME/rest` (an empty host, as the published Talos writes it) is
        // `package://NAME/rest`, as Pinocchio reads it.
        let rest = rest.strip_prefix('/').unwrap_or(rest);
        let (package, inner) = rest.split_once('/').ok_or(ResolveError::NoPackagePath)?;
        if package.is_empty() {
            return Err(ResolveError::EmptyPackage);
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
        return Err(ResolveError::PackageNotFound {
            package: package.to_string(),
            file: inner.to_string(),
            searched,
        });
    }
    if let Some(rest) = uri.strip_prefix("file://") {
        return exists(PathBuf::from(rest));
    }
    if uri.contains("://") {
        return Err(ResolveError::Scheme);
    }
    let p = Path::new(uri);
    if p.is_absolute() {
        exists(p.to_path_buf())
    } else {
        exists(base.unwrap_or(Path::new(".")).join(p))
    }
}
