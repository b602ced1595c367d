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
    let asset = match &shape.geometry {
        Geometry::Mesh { path: file, uri, .. } => {
            let asset = file
                .as_ref()
                .map_err(String::clone)
                .and_then(|f| rerun::Asset3D::from_file_path(f).map_err(|e| format!("{}: {e}", f.display())));
            match asset {
                Ok(asset) => Some(asset),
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
        Geometry::Mesh { .. } => {
            if let Some(asset) = asset {
                rec.log_static(path, &asset).map_err(rr)?;
            }
        }
    }
    Ok(None)
}
