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

/// Logs every link's visual shapes at `<link path>/visual_<k>` (static).
pub(crate) fn log_robot(rec: &RecordingStream, sim: &Simulation, links: &[String]) -> Result<(), RecordError> {
    for (l, link) in sim.robot().links.iter().enumerate() {
        for (k, shape) in link.visuals.iter().enumerate() {
            let path = format!("{}/visual_{k}", links[l]);
            rec.log_static(path.clone(), &transform(&shape.origin)).map_err(rr)?;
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
                Geometry::Mesh { path: file, uri, .. } => {
                    // A visual the viewer cannot show is left out with a warning: the run and its
                    // figures do not depend on it.
                    match file
                        .as_ref()
                        .map_err(String::clone)
                        .and_then(|f| rerun::Asset3D::from_file_path(f).map_err(|e| format!("{}: {e}", f.display())))
                    {
                        Ok(asset) => rec.log_static(path, &asset).map_err(rr)?,
                        Err(e) => tracing::warn!("visual mesh `{uri}` not drawn: {e}"),
                    }
                }
            }
        }
    }
    Ok(())
}
