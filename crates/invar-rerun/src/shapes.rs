//! The robot's URDF visual shapes, logged once as static data under each link's entity.

use crate::{RecordError, rr};
use invar_host::Simulation;
use invar_robot::Geometry;
use rerun::RecordingStream;

/// A pose as a Rerun transform.
pub(crate) fn transform(p: &nalgebra::Isometry3<f64>) -> rerun::Transform3D {
    let (t, q) = (p.translation.vector, p.rotation);
    rerun::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

/// Logs every link's visual shapes at `<link path>/visual_<k>` (static). A link none of whose
/// visuals can be drawn (a mesh that did not resolve, or a format the viewer does not read, such
/// as COLLADA) shows its collision shapes instead, at `<link path>/collision_<k>`.
pub(crate) fn log_robot(rec: &RecordingStream, sim: &Simulation, links: &[String]) -> Result<(), RecordError> {
    // Links drawn by their collision shapes instead, and the first reason (one warning in all).
    let (mut replaced, mut first_reason): (Vec<&str>, Option<String>) = (Vec::new(), None);
    for (l, link) in sim.robot().links.iter().enumerate() {
        let mut drawn = link.visuals.is_empty();
        let mut missing = Vec::new();
        for (k, shape) in link.visuals.iter().enumerate() {
            match log_shape(rec, &format!("{}/visual_{k}", links[l]), shape)? {
                None => drawn = true,
                Some(why) => missing.push(why),
            }
        }
        if drawn {
            continue;
        }
        let mut fallback = false;
        for (k, shape) in link.collisions.iter().enumerate() {
            fallback |= log_shape(rec, &format!("{}/collision_{k}", links[l]), shape)?.is_none();
        }
        tracing::debug!("link `{}`: visual not drawn: {}", link.name, missing.join("; "));
        if fallback {
            replaced.push(link.name.as_str());
        }
        first_reason = first_reason.or(missing.into_iter().next());
    }
    if let Some(reason) = first_reason {
        tracing::warn!(
            "{} link(s) drawn by their collision shapes, their visuals not shown ({}); the first: {reason}",
            replaced.len(),
            replaced.join(", ")
        );
    }
    Ok(())
}

/// Logs one shape at `path` (static); `Some(reason)` if the viewer cannot show it.
fn log_shape(rec: &RecordingStream, path: &str, shape: &invar_robot::Shape) -> Result<Option<String>, RecordError> {
    // A mesh is read first: nothing is logged under `path` for a shape that cannot be shown.
    let drawn = match &shape.geometry {
        Geometry::Mesh { path: file, uri, scale } => {
            match file.as_ref().map_err(ToString::to_string).and_then(|f| mesh(f, scale)) {
                Ok(m) => Some(m),
                Err(e) => return Ok(Some(format!("`{uri}`: {e}"))),
            }
        }
        _ => None,
    };
    rec.log_static(path, &transform(&shape.origin)).map_err(rr)?;
    let color = shape.color.map_or(rerun::Color::from_rgb(160, 160, 170), |c| {
        rerun::Color::from_unmultiplied_rgba(
            (c[0] * 255.0) as u8,
            (c[1] * 255.0) as u8,
            (c[2] * 255.0) as u8,
            (c[3] * 255.0) as u8,
        )
    });
    match &shape.geometry {
        Geometry::Box { size } => {
            let half = [size.x as f32 / 2.0, size.y as f32 / 2.0, size.z as f32 / 2.0];
            let boxes = rerun::Boxes3D::from_half_sizes([half])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid);
            rec.log_static(path, &boxes).map_err(rr)?;
        }
        Geometry::Sphere { radius } => {
            let sphere = rerun::Ellipsoids3D::from_radii([*radius as f32])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid);
            rec.log_static(path, &sphere).map_err(rr)?;
        }
        Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
            let cylinder = rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid);
            rec.log_static(path, &cylinder).map_err(rr)?;
        }
        Geometry::Mesh { .. } => match drawn {
            Some(Drawn::Asset(asset)) => rec.log_static(path, asset.as_ref()).map_err(rr)?,
            Some(Drawn::Parts(parts)) => {
                for (k, part) in parts.into_iter().enumerate() {
                    rec.log_static(format!("{path}/part_{k}"), &part).map_err(rr)?;
                }
            }
            None => {}
        },
    }
    Ok(None)
}

/// A mesh as the viewer takes it.
enum Drawn {
    /// A file it reads itself (STL, OBJ, glTF).
    Asset(Box<rerun::Asset3D>),
    /// Triangles read here (COLLADA, which it does not read).
    Parts(Vec<rerun::Mesh3D>),
}

/// The mesh file `file` at `scale`, for the viewer.
fn mesh(file: &std::path::Path, scale: &nalgebra::Vector3<f64>) -> Result<Drawn, String> {
    let is_dae = file.extension().is_some_and(|e| e.eq_ignore_ascii_case("dae"));
    if !is_dae {
        // (A scale other than 1 is not applied to assets the viewer reads itself.)
        return rerun::Asset3D::from_file_path(file)
            .map(|a| Drawn::Asset(Box::new(a)))
            .map_err(|e| format!("{}: {e}", file.display()));
    }
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let parts = invar_robot::collada_parts(&text).map_err(|e| format!("{}: {e}", file.display()))?;
    // A mirroring scale (an odd number of negative components) turns the faces inside out:
    // reversing each triangle's winding turns them back.
    let mirrored = scale.x * scale.y * scale.z < 0.0;
    Ok(Drawn::Parts(
        parts
            .into_iter()
            .map(|mut p| {
                if mirrored {
                    for t in &mut p.triangles {
                        t.swap(1, 2);
                    }
                }
                let positions: Vec<[f32; 3]> = p
                    .positions
                    .iter()
                    .map(|v| [(v.x * scale.x) as f32, (v.y * scale.y) as f32, (v.z * scale.z) as f32])
                    .collect();
                // Smooth normals: each vertex the sum of its faces' (area-weighted) normals.
                let mut normals = vec![nalgebra::Vector3::<f32>::zeros(); positions.len()];
                for t in &p.triangles {
                    let [a, b, c] = t.map(|i| nalgebra::Vector3::from(positions[i as usize]));
                    let n = (b - a).cross(&(c - a));
                    for i in t {
                        normals[*i as usize] += n;
                    }
                }
                let normals: Vec<[f32; 3]> = normals
                    .iter()
                    .map(|n| n.try_normalize(0.0).unwrap_or(*n).into())
                    .collect();
                let color: [u8; 4] = p.color.map_or([200, 200, 205, 255], |c| c.map(|v| (v * 255.0) as u8));
                rerun::Mesh3D::new(positions)
                    .with_triangle_indices(p.triangles.iter().map(|t| rerun::TriangleIndices::from(*t)))
                    .with_vertex_normals(normals)
                    .with_albedo_factor(color)
            })
            .collect(),
    ))
}
