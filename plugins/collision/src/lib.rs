//! `collision`: whole-arm collision avoidance with the scene's `[[obstacles]]`, on the joints
//! (`[control] supervised = "joints"`). One row per (link, obstacle) pair the config names,
//! y = d_safe − d(link, obstacle) ≤ 0 (m), with d the signed distance between the link's
//! collision shapes (their nearest, meshes as convex hulls) and the obstacle, computed by
//! parry3d on the model's link poses (the frame's per-link kinematics) and the obstacle's pose
//! at the frame's time.
//!
//! With n the unit normal from the obstacle's witness point p_O to the link's p_L:
//! ẏ = −nᵀ(J_p q̇ − v_O), ÿ = −nᵀ(J_p q̈ + J̇_p q̇ − a_O) = a·u + b with u = q̈, where J_p is
//! the Jacobian of the link's material point at p_L and v_O, a_O the obstacle's velocity and
//! acceleration. Approximated: the witness points are taken as fixed material points for the
//! instant, so the term from their sliding over curved surfaces (≥ 0 for a relative translation
//! of convex shapes, which makes dropping it conservative there; zero against flat faces) is
//! left out; rotation of the obstacles is not modelled (they translate).
//!
//! The distances come from GJK on the shapes' support maps, a hull's found by hill climbing
//! over its vertex graph (`invar_geometry::closest_convex`), each query started along the
//! normal the same shape's previous query found (kept as the plugin's state, in snapshots
//! too); the host measures them again with parry's own queries on the plant's true poses.
//!
//! A pair farther than `d_safe + activation` writes an inactive row (y = −activation, a = 0), so
//! the row count is fixed and nothing allocates per tick. Each tick computes every body's pose
//! and every obstacle's once, whatever the number of pairs they take part in; a pair whose
//! bounding spheres are out of reach costs those two lookups and one comparison.
//!
//! ```toml
//! [plugins.config]
//! d_safe = 0.03                                # m, the distance to keep
//! gamma = -20.0                                # m/s², negative: braking along the normal
//! activation = 0.2                             # m beyond d_safe (default 0.2)
//! links = ["panda_link5", "panda_hand"]        # default: every moving link with shapes
//! obstacles = ["box", "ball"]                  # default: every obstacle
//! ```

use invar_geometry::{BodyShapes, Obstacle, World, closest, closest_convex, gap};
use invar_sdk::kinematics::{point_jacobian, point_jdot_qdot, prismatic_joints};
use invar_sdk::state::{StateReader, StateWriter};
use invar_sdk::{AbiRow, Constraint, ConstraintPlugin, Context, Frame, MAX_DOF, Supervised, fields};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::cell::RefCell;

/// The largest `d_safe` and `activation` (m): beyond a robot's reach by far.
const MAX_DISTANCE: f64 = 100.0;

/// One supervised pair.
struct Pair {
    /// The link's body in the chain.
    body: usize,
    /// The link's shapes in `shapes.bodies[body]` (indices).
    shapes: Vec<usize>,
    /// Index into the obstacles.
    obstacle: usize,
}

/// An obstacle at the frame's time: pose, velocity and acceleration.
type ObstacleState = (Isometry3<f64>, Vector3<f64>, Vector3<f64>);

/// What a tick computes once and every pair reads: the poses of the bodies and the obstacles.
struct Poses {
    /// Per chain body, whether its pose and its shapes' are this tick's (computed when a pair
    /// first needs them).
    fresh: [bool; invar_sdk::abi::MAX_BODIES],
    /// Per chain body, its shapes' world poses.
    shapes: Vec<Vec<Isometry3<f64>>>,
    /// Per obstacle the set uses, its state at the frame's time.
    obstacles: Vec<ObstacleState>,
    /// Per pair and shape of its link, the normal of its last witness: where the next query's
    /// GJK starts.
    normals: Vec<Vec<Option<Vector3<f64>>>>,
    /// Per shape of the pair at hand, the lower bound on its distance.
    gaps: Vec<f64>,
}

/// The set.
pub struct Collision {
    d_safe: f64,
    gamma: f64,
    activation: f64,
    shapes: BodyShapes,
    /// The obstacles the pairs name, each once.
    obstacles: Vec<Obstacle>,
    pairs: Vec<Pair>,
    names: Vec<String>,
    prismatic: [bool; MAX_DOF],
    /// The tick's poses, kept so that no tick allocates.
    poses: RefCell<Poses>,
}

/// The scene's `[plugins.config]` table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The distance to keep (m).
    pub d_safe: f64,
    /// γ (m/s², negative).
    pub gamma: f64,
    /// Beyond `d_safe` by this much (m), a pair's row is inactive.
    pub activation: Option<f64>,
    /// The links, by URDF name (default: every link with collision shapes past the base).
    pub links: Option<Vec<String>>,
    /// The obstacles, by name (default: all).
    pub obstacles: Option<Vec<String>>,
}

/// The world pose of body `b` from the frame.
fn body_pose(f: &Frame, b: usize) -> Isometry3<f64> {
    let r = f.body_rotation[b];
    let m = Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    );
    Isometry3::from_parts(
        Translation3::from(Vector3::from(f.body_position[b])),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m)),
    )
}

impl Collision {
    /// The witness of `pair`'s nearest shape closer than `reach` (m), its body's shapes at
    /// `at` (world) and its obstacle at `obstacle`; `None` when every shape is beyond reach. The shape whose bound is
    /// nearest is queried first; a shape whose bound is no nearer than the best distance found
    /// is not queried at all. `normals` holds each shape's last witness normal (GJK's start);
    /// `gaps` is scratch with a place per shape.
    fn nearest(
        &self,
        pair: &Pair,
        at: &[Isometry3<f64>],
        obstacle: &Isometry3<f64>,
        reach: f64,
        normals: &mut [Option<Vector3<f64>>],
        gaps: &mut [f64],
    ) -> Option<invar_geometry::Witness> {
        let target = &self.obstacles[pair.obstacle];
        let shapes = &self.shapes.bodies[pair.body];
        let mut first = None;
        for (k, (&s, g)) in pair.shapes.iter().zip(gaps.iter_mut()).enumerate() {
            *g = gap(&shapes[s].bound, &at[s], &target.bound, obstacle);
            if *g <= reach && first.is_none_or(|(_, best)| *g < best) {
                first = Some((k, *g));
            }
        }
        let (first, _) = first?;
        let mut nearest: Option<invar_geometry::Witness> = None;
        let order = std::iter::once(first).chain((0..pair.shapes.len()).filter(|&k| k != first));
        for k in order {
            let bound = nearest.map_or(reach, |w| w.distance.min(reach));
            if gaps[k] > bound {
                continue;
            }
            let (shape, at) = (&shapes[pair.shapes[k]], &at[pair.shapes[k]]);
            let w = match (&shape.convex, &target.convex) {
                (Some(a), Some(b)) => closest_convex(a, at, b, obstacle, reach, normals[k].as_ref()),
                _ => closest(&*shape.shape.0, at, &*target.shape.0, obstacle, reach),
            };
            if let Some(w) = w {
                normals[k] = Some(w.normal);
                if nearest.is_none_or(|b| w.distance < b.distance) {
                    nearest = Some(w);
                }
            }
        }
        nearest
    }
}

impl Constraint for Collision {
    /// The state is where each shape's next GJK query starts (its last witness normal): it
    /// changes a distance only within GJK's tolerance, and a snapshot keeps it so that a
    /// restored run repeats bit for bit.
    fn save_state(&self, out: &mut Vec<u8>) -> Result<(), Option<String>> {
        let poses = self
            .poses
            .try_borrow()
            .map_err(|_| Some("state saved during a tick".to_string()))?;
        let mut w = StateWriter::new(out);
        for n in poses.normals.iter().flatten() {
            match n {
                Some(v) => w.u64(1).f64(v.x).f64(v.y).f64(v.z),
                None => w.u64(0),
            };
        }
        Ok(())
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), Option<String>> {
        let mut r = StateReader::new(bytes);
        let poses = self.poses.get_mut();
        for n in poses.normals.iter_mut().flatten() {
            *n = match r.u64()? {
                0 => None,
                _ => Some(Vector3::new(r.f64()?, r.f64()?, r.f64()?)),
            };
        }
        r.finish()
    }

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"collision";
    const READS: u64 = fields::TIME | fields::ROBOT;

    fn create(c: Config, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if ctx.supervised() != Supervised::Joints {
            return Err("collision rows are on the joints: the scene needs `[control] supervised = \"joints\"`".into());
        }
        if !(c.d_safe.is_finite() && c.d_safe >= 0.0) {
            return Err(invar_sdk::Error::at_key(
                "d_safe",
                format!("{} must be a non-negative distance (m)", c.d_safe),
            ));
        }
        if !(c.gamma.is_finite() && c.gamma < 0.0) {
            return Err(invar_sdk::Error::at_key(
                "gamma",
                format!("{} must be negative (m/s²)", c.gamma),
            ));
        }
        let activation = c.activation.unwrap_or(0.2);
        if !(activation.is_finite() && activation > 0.0 && activation <= MAX_DISTANCE) {
            return Err(invar_sdk::Error::at_key(
                "activation",
                format!("{activation} must be in (0, {MAX_DISTANCE}] m"),
            ));
        }
        let (text, path) = ctx
            .scene_text()
            .zip(ctx.scene_path())
            .ok_or("the host gave no scene: the collision set reads the robot and the obstacles from it")?;
        let world = World::from_scene(text, path).map_err(|e| e.to_string())?;
        if world.obstacles.is_empty() {
            return Err("the scene has no [[obstacles]]".into());
        }
        let bodies = &world.bodies.bodies;
        let all_links: Vec<&str> =
            bodies
                .iter()
                .skip(1)
                .flatten()
                .map(|s| s.link.as_str())
                .fold(Vec::new(), |mut v, l| {
                    if !v.contains(&l) {
                        v.push(l);
                    }
                    v
                });
        let links: Vec<String> = match &c.links {
            Some(l) => l.clone(),
            None => all_links.iter().map(|s| s.to_string()).collect(),
        };
        let obstacle_names: Vec<String> = match &c.obstacles {
            Some(o) => o.clone(),
            None => world.obstacles.iter().map(|o| o.name.clone()).collect(),
        };
        let mut pairs = Vec::new();
        let mut names = Vec::new();
        // The scene's obstacles the pairs use, in first use: pairs index into it.
        let mut used: Vec<usize> = Vec::new();
        for (i, link) in links.iter().enumerate() {
            let body = world.bodies.body_of(link).filter(|&b| b > 0).ok_or_else(|| {
                invar_sdk::Error::at_key(
                    format!("links[{i}]"),
                    format!(
                        "no moving link `{link}` with collision shapes on the chain; there are: {}",
                        all_links.join(", ")
                    ),
                )
            })?;
            let shapes: Vec<usize> = (0..bodies[body].len())
                .filter(|&s| bodies[body][s].link == *link)
                .collect();
            for (j, name) in obstacle_names.iter().enumerate() {
                let obstacle = world.obstacles.iter().position(|o| o.name == *name).ok_or_else(|| {
                    let known: Vec<&str> = world.obstacles.iter().map(|o| o.name.as_str()).collect();
                    invar_sdk::Error::at_key(
                        format!("obstacles[{j}]"),
                        format!("no obstacle `{name}` in the scene; there are: {}", known.join(", ")),
                    )
                })?;
                let obstacle = match used.iter().position(|&o| o == obstacle) {
                    Some(k) => k,
                    None => {
                        used.push(obstacle);
                        used.len() - 1
                    }
                };
                pairs.push(Pair {
                    body,
                    shapes: shapes.clone(),
                    obstacle,
                });
                names.push(format!("{link}/{name}"));
            }
        }
        if pairs.len() > invar_sdk::MAX_ROWS {
            return Err(invar_sdk::error!(
                "{} links × {} obstacles = {} rows; the frame holds {}",
                links.len(),
                obstacle_names.len(),
                pairs.len(),
                invar_sdk::MAX_ROWS
            ));
        }
        let obstacles: Vec<Obstacle> = used.iter().map(|&o| world.obstacles[o].clone()).collect();
        let poses = Poses {
            fresh: [false; invar_sdk::abi::MAX_BODIES],
            shapes: world
                .bodies
                .bodies
                .iter()
                .map(|b| vec![Isometry3::identity(); b.len()])
                .collect(),
            obstacles: vec![(Isometry3::identity(), Vector3::zeros(), Vector3::zeros()); obstacles.len()],
            normals: pairs.iter().map(|p| vec![None; p.shapes.len()]).collect(),
            gaps: vec![0.0; pairs.iter().map(|p| p.shapes.len()).max().unwrap_or(0)],
        };
        Ok(Collision {
            d_safe: c.d_safe,
            gamma: c.gamma,
            activation,
            shapes: world.bodies,
            obstacles,
            pairs,
            names,
            prismatic: prismatic_joints(ctx.info()),
            poses: RefCell::new(poses),
        })
    }

    fn row_names(&self) -> Vec<String> {
        self.names.clone()
    }

    fn rows(&self, f: &Frame, out: &mut [AbiRow]) -> Result<(), invar_sdk::Error> {
        let n = f.dof as usize;
        let reach = self.d_safe + self.activation;
        let mut poses = self.poses.try_borrow_mut().map_err(|_| "rows re-entered")?;
        poses.fresh = [false; invar_sdk::abi::MAX_BODIES];
        for (state, obstacle) in poses.obstacles.iter_mut().zip(&self.obstacles) {
            *state = obstacle.at(f.time);
        }
        let Poses {
            fresh,
            shapes,
            obstacles,
            normals,
            gaps,
        } = &mut *poses;
        for ((pair, row), normals) in self.pairs.iter().zip(out.iter_mut()).zip(normals.iter_mut()) {
            // Every field a supervisor reads (the Hessian is not: `has_hessian` is 0).
            row.degree = 2;
            row.has_hessian = 0;
            row.a = [0.0; invar_sdk::abi::MAX_INPUTS];
            row.b = 0.0;
            row.unit = invar_sdk::abi::units::METRE;
            row.gamma = self.gamma;
            row.scale = 1.0;
            row.y = [-self.activation, 0.0, 0.0];
            if !fresh[pair.body] {
                let body = body_pose(f, pair.body);
                for (at, shape) in shapes[pair.body].iter_mut().zip(&self.shapes.bodies[pair.body]) {
                    *at = body * shape.local;
                }
                fresh[pair.body] = true;
            }
            let (pose, v_o, a_o) = obstacles[pair.obstacle];
            let nearest = self.nearest(pair, &shapes[pair.body], &pose, reach, normals, gaps);
            let Some(w) = nearest else { continue };
            let p: [f64; 3] = w.point1.into();
            let j = point_jacobian(f, pair.body, &p, &self.prismatic);
            let jdqd = Vector3::from(point_jdot_qdot(f, pair.body, &p, &self.prismatic));
            let mut v_p = Vector3::zeros();
            for k in 0..n {
                let col = Vector3::new(j[0][k], j[1][k], j[2][k]);
                v_p += col * f.qd[k];
                row.a[k] = -w.normal.dot(&col);
            }
            row.y = [self.d_safe - w.distance, -w.normal.dot(&(v_p - v_o)), 0.0];
            row.b = -w.normal.dot(&(jdqd - a_o));
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(ConstraintPlugin<Collision>);
