//! Constraint geometry as meshes: each row of a known constraint set (`cylinder-sector`,
//! `box-cosine-floor`, `halfspaces` on a point) drawn as its boundary surface, coloured by
//! whether the row binds.

use crate::{RecordError, rr};
use invar_constraints::{BoxCosineFloor, CylinderSector, Mesh, polytope_faces};
use invar_host::Simulation;
use rerun::RecordingStream;

/// Translucent grey-blue: the row is not binding.
const IDLE: [u8; 4] = [120, 160, 220, 50];
/// Translucent orange: the row binds (the supervisor corrects along it).
const ACTIVE: [u8; 4] = [255, 120, 30, 150];

/// The drawn rows: (frame row index, entity path).
pub(crate) struct Surfaces {
    rows: Vec<(usize, String)>,
    shown: u64,
}

/// Half the side of the cube that closes an open set of planes when drawn (m).
const PLANES_DRAWN_WITHIN: f64 = 1.5;

/// The `halfspaces` plugin's table, as far as drawing needs it.
#[derive(serde::Deserialize)]
struct Planes {
    planes: Vec<[f64; 4]>,
}

fn surfaces_of(plugin: &str, config: &toml::Table) -> Option<Vec<Mesh>> {
    match plugin {
        "cylinder-sector" => config
            .clone()
            .try_into::<CylinderSector>()
            .ok()
            .map(|s| s.surfaces().to_vec()),
        "box-cosine-floor" => config
            .clone()
            .try_into::<BoxCosineFloor>()
            .ok()
            .map(|s| s.surfaces().to_vec()),
        "halfspaces" => config
            .clone()
            .try_into::<Planes>()
            .ok()
            .map(|p| polytope_faces(&p.planes, PLANES_DRAWN_WITHIN)),
        _ => None,
    }
}

fn mesh3d(m: &Mesh) -> rerun::Mesh3D {
    let f = |v: &[f64; 3]| [v[0] as f32, v[1] as f32, v[2] as f32];
    rerun::Mesh3D::new(m.vertices.iter().map(f))
        .with_vertex_normals(m.normals.iter().map(f))
        .with_triangle_indices(m.triangles.iter().map(|t| rerun::TriangleIndices::from(*t)))
        .with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(
            IDLE[0], IDLE[1], IDLE[2], IDLE[3],
        ))
}

impl Surfaces {
    /// Logs the meshes (static) at `world/constraints/<set>/<row>`.
    pub(crate) fn log(rec: &RecordingStream, sim: &Simulation) -> Result<Surfaces, RecordError> {
        let mut rows = Vec::new();
        for set in sim.constraint_sets() {
            let Some(meshes) = surfaces_of(&set.plugin, &set.config) else {
                continue;
            };
            for (k, mesh) in meshes.iter().enumerate().take(set.row_count) {
                if mesh.triangles.is_empty() {
                    continue;
                }
                let row = set.first_row + k;
                let path = format!("world/constraints/{}", sim.row_names()[row]);
                rec.log_static(path.as_str(), &mesh3d(mesh)).map_err(rr)?;
                rows.push((row, path));
            }
        }
        Ok(Surfaces { rows, shown: 0 })
    }

    /// Recolours the rows whose binding state changed since the last 3D frame (at the current
    /// time of `rec`).
    pub(crate) fn update(&mut self, rec: &RecordingStream, binding: u64) -> Result<(), RecordError> {
        for (row, path) in &self.rows {
            let bit = 1u64 << row;
            if (binding ^ self.shown) & bit != 0 {
                let c = if binding & bit != 0 { ACTIVE } else { IDLE };
                let update = rerun::Mesh3D::update_fields()
                    .with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(c[0], c[1], c[2], c[3]));
                rec.log(path.as_str(), &update).map_err(rr)?;
            }
        }
        self.shown = binding;
        Ok(())
    }
}
