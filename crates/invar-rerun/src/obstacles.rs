//! The scene's obstacles (static meshes, moving ones re-posed every 3D frame) and, for every
//! row of a `collision` set, the segment between its link's and its obstacle's (or other
//! link's) closest points on the plant's poses: red while the row binds, amber within reach,
//! not drawn beyond.

use crate::{RecordError, rr, shapes::transform};
use invar_geometry::{closest, trimesh};
use invar_host::Simulation;
use rerun::RecordingStream;

/// Beyond this distance (m) no segment is drawn.
const DRAWN_WITHIN: f64 = 0.25;

/// What a collision row keeps its link from.
enum Other {
    /// An obstacle, by index.
    Obstacle(usize),
    /// Another link of the arm: its body and shapes.
    Link(usize, Vec<usize>),
}

/// One collision row: its index, the body and shapes of its link, what it keeps it from.
struct Segment {
    row: usize,
    body: usize,
    shapes: Vec<usize>,
    other: Other,
}

/// The shapes of `link` in its body.
fn link_shapes(bodies: &invar_geometry::BodyShapes, link: &str) -> Option<(usize, Vec<usize>)> {
    let body = bodies.body_of(link)?;
    let shapes = (0..bodies.bodies[body].len())
        .filter(|&s| bodies.bodies[body][s].link == link)
        .collect();
    Some((body, shapes))
}

/// What is drawn every 3D frame.
pub(crate) struct Obstacles {
    paths: Vec<String>,
    segments: Vec<Segment>,
}

impl Obstacles {
    /// Logs every obstacle's mesh (static) at `world/obstacles/<name>`; `None` without obstacles.
    pub(crate) fn log(rec: &RecordingStream, sim: &Simulation) -> Result<Option<Obstacles>, RecordError> {
        let Some((bodies, obstacles)) = sim.obstacle_geometry() else {
            return Ok(None);
        };
        let mut paths = Vec::new();
        for o in obstacles {
            let path = format!("world/obstacles/{}", o.name);
            if let Some((points, triangles)) = trimesh(&*o.shape.0) {
                let positions: Vec<[f32; 3]> = points.iter().map(|p| p.map(|v| v as f32)).collect();
                let color = if o.halfspace {
                    [150, 140, 120, 90]
                } else {
                    [200, 120, 60, 160]
                };
                let mesh = rerun::Mesh3D::new(positions)
                    .with_triangle_indices(triangles.iter().map(|t| rerun::TriangleIndices::from(*t)))
                    .with_albedo_factor(color);
                rec.log_static(format!("{path}/shape"), &mesh).map_err(rr)?;
            }
            rec.log(path.as_str(), &transform(&o.at(0.0).0)).map_err(rr)?;
            paths.push(path);
        }
        // Rows named `<set>/<link>/<obstacle>` (or `<set>/<link>/<link>`) of the `collision`
        // plugin.
        let mut segments = Vec::new();
        let collision_sets: Vec<String> = sim
            .constraint_sets()
            .into_iter()
            .filter(|s| s.plugin == "collision")
            .map(|s| format!("{}/", s.name))
            .collect();
        for (row, name) in sim.row_names().iter().enumerate() {
            let Some(rest) = collision_sets.iter().find_map(|p| name.strip_prefix(p.as_str())) else {
                continue;
            };
            let Some((link, other)) = rest.split_once('/') else {
                continue;
            };
            let Some((body, shapes)) = link_shapes(bodies, link) else {
                continue;
            };
            let other = match obstacles.iter().position(|o| o.name == other) {
                Some(o) => Other::Obstacle(o),
                None => match link_shapes(bodies, other) {
                    Some((b, s)) => Other::Link(b, s),
                    None => continue,
                },
            };
            segments.push(Segment {
                row,
                body,
                shapes,
                other,
            });
        }
        Ok(Some(Obstacles { paths, segments }))
    }

    /// Moves the moving obstacles and draws the segments, for the plant's state now.
    pub(crate) fn frame(&self, rec: &RecordingStream, sim: &Simulation) -> Result<(), RecordError> {
        let Some((bodies, obstacles)) = sim.obstacle_geometry() else {
            return Ok(());
        };
        let t = sim.plant().time();
        for (o, path) in obstacles.iter().zip(&self.paths) {
            if o.motion.moves() {
                rec.log(path.as_str(), &transform(&o.at(t).0)).map_err(rr)?;
            }
        }
        let binding = sim.frame().supervisor.binding;
        let (mut strips, mut colors) = (Vec::new(), Vec::new());
        for s in &self.segments {
            let body = sim.plant().body_pose(s.body);
            let near = |shape: &invar_geometry::BodyShape| {
                let at = body * shape.local;
                match &s.other {
                    Other::Obstacle(o) => {
                        let o = &obstacles[*o];
                        closest(&*shape.shape.0, &at, &*o.shape.0, &o.at(t).0, DRAWN_WITHIN)
                    }
                    Other::Link(b, others) => {
                        let pose = sim.plant().body_pose(*b);
                        others
                            .iter()
                            .filter_map(|&k| {
                                let other = &bodies.bodies[*b][k];
                                closest(
                                    &*shape.shape.0,
                                    &at,
                                    &*other.shape.0,
                                    &(pose * other.local),
                                    DRAWN_WITHIN,
                                )
                            })
                            .min_by(|a, b| a.distance.total_cmp(&b.distance))
                    }
                }
            };
            let nearest = s
                .shapes
                .iter()
                .filter_map(|&k| near(&bodies.bodies[s.body][k]))
                .min_by(|a, b| a.distance.total_cmp(&b.distance));
            if let Some(w) = nearest {
                strips.push(vec![
                    w.point1.map(|v| v as f32).into(),
                    w.point2.map(|v| v as f32).into(),
                ]);
                let binds = s.row < 64 && binding & (1 << s.row) != 0;
                colors.push(if binds {
                    rerun::Color::from_rgb(230, 30, 30)
                } else {
                    rerun::Color::from_rgb(240, 170, 40)
                });
            }
        }
        let strips: Vec<Vec<[f32; 3]>> = strips;
        rec.log(
            "world/obstacles/closest",
            &rerun::LineStrips3D::new(strips).with_colors(colors).with_radii([0.002]),
        )
        .map_err(rr)
    }
}
