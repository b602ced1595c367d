//! `collision`: whole-arm collision avoidance with the scene's `[[obstacles]]` and, with
//! `self_collision = true`, between the arm's own links, on the joints (`[control] supervised
//! = "joints"`). One row per (link, obstacle) pair the config names, y = d_safe − d(link,
//! obstacle) ≤ 0 (m), with d the signed distance between the link's collision shapes (their
//! nearest, meshes as convex hulls) and the obstacle, computed by parry3d on the model's link
//! poses (the frame's per-link kinematics) and the obstacle's pose at the frame's time; and one
//! row per pair of links the scene's `[self_collision]` leaves to check (`link_a/link_b`: links
//! on bodies neither the same nor adjacent, less its `ignore` list), y = d_safe − d(a, b).
//!
//! With n the unit normal from the obstacle's witness point p_O to the link's p_L:
//! ẏ = −nᵀ(J_p q̇ − v_O), ÿ = −nᵀ(J_p q̈ + J̇_p q̇ − a_O) = a·u + b with u = q̈, where J_p is
//! the Jacobian of the link's material point at p_L and v_O, a_O the obstacle's velocity and
//! acceleration; for a pair of links, v_O = J_O q̇ and a_O = J_O q̈ + J̇_O q̇ at the other
//! link's witness point, so that a = −nᵀ(J_p − J_O). Approximated: the witness points are taken as fixed material points for the
//! instant, so the term from their sliding over curved surfaces (≥ 0 for a relative translation
//! of convex shapes, which makes dropping it conservative there; zero against flat faces) is
//! left out; rotation of the obstacles is not modelled (they translate).
//!
//! The distances come from GJK on the shapes' support maps (`invar_geometry::closest_convex`):
//! a hull's found by hill climbing over its vertex graph from the vertex the previous query
//! ended at, a ball's or capsule's on its core point or segment, each query started from the
//! simplex the same shapes' previous query ended with. The host measures the distances again
//! with parry's own queries on the plant's true poses.
//!
//! A pair farther than `d_safe + activation` writes an inactive row (y = −activation, a = 0), so
//! the row count is fixed and nothing allocates per tick. Each tick computes how far each link's
//! shapes may have moved since the previous tick, from the link's placement in the two frames
//! (`invar_geometry::body_moved`), and every obstacle's pose and motion; each combination of
//! shapes keeps a floor under its distance (its last distance, queried up to 0.1 m beyond
//! reach, or its bounds' gap), lowered each tick by the two shapes' motion. While the floor is
//! beyond reach the combination costs a subtraction and a comparison (and its link's shapes
//! are not even posed); otherwise its bounding volumes are compared before any query. Starts,
//! floors and the placements they are measured from are the plugin's state, kept in snapshots
//! too.
//!
//! ```toml
//! [plugins.config]
//! d_safe = 0.03                                # m, the distance to keep
//! gamma = -20.0                                # m/s², negative: braking along the normal
//! activation = 0.2                             # m beyond d_safe (default 0.2)
//! links = ["panda_link5", "panda_hand"]        # default: every moving link with shapes
//! obstacles = ["box", "ball"]                  # default: every obstacle
//! self_collision = true                        # the scene's [self_collision] pairs too (default false)
//! ```

mod pairs;
mod query;
mod row;

use invar_geometry::{BodyShapes, Obstacle, World};
use invar_sdk::kinematics::{ChainMotion, prismatic_joints};
use invar_sdk::state::{StateReader, StateWriter};
use invar_sdk::{AbiRow, Constraint, ConstraintPlugin, Context, Frame, MAX_DOF, Supervised, fields};
use pairs::{Other, Pair};
use query::Scratch;
use std::cell::RefCell;

/// The largest `d_safe` and `activation` (m): beyond a robot's reach by far.
const MAX_DISTANCE: f64 = 100.0;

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
    /// The tick's poses and each query's start, kept so that no tick allocates.
    scratch: RefCell<Scratch>,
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
    /// Rows for the scene's `[self_collision]` pairs too (default false).
    pub self_collision: Option<bool>,
}

/// `c`'s distances and gain, checked.
fn checked(c: &Config) -> Result<f64, invar_sdk::Error> {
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
    Ok(activation)
}

impl Constraint for Collision {
    /// The state is where each pair's next GJK queries start (their last simplices, normals
    /// and hull vertices), each combination's distance floor, and the placements its shapes'
    /// motion is measured from: it changes a distance only within GJK's tolerance, and a snapshot
    /// keeps it so that a restored run repeats bit for bit.
    fn save_state(&self, out: &mut Vec<u8>) -> Result<(), Option<String>> {
        let scratch = self
            .scratch
            .try_borrow()
            .map_err(|_| Some("state saved during a tick".to_string()))?;
        scratch.save(&mut StateWriter::new(out));
        Ok(())
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), Option<String>> {
        let mut r = StateReader::new(bytes);
        self.scratch.get_mut().load(&mut r)?;
        r.finish()
    }

    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"collision";
    const READS: u64 = fields::TIME | fields::ROBOT;

    fn create(c: Config, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        if ctx.supervised() != Supervised::Joints {
            return Err("collision rows are on the joints: the scene needs `[control] supervised = \"joints\"`".into());
        }
        let activation = checked(&c)?;
        let (text, path) = ctx
            .scene_text()
            .zip(ctx.scene_path())
            .ok_or("the host gave no scene: the collision set reads the robot and the obstacles from it")?;
        let world = World::from_scene(text, path).map_err(|e| e.to_string())?;
        let self_collision = c.self_collision.unwrap_or(false);
        if world.obstacles.is_empty() && !self_collision {
            return Err("the scene has no [[obstacles]] (and `self_collision` is not set)".into());
        }
        let mut set = pairs::obstacle_pairs(&world, c.links.as_deref(), c.obstacles.as_deref())?;
        if self_collision {
            for (pair, name) in pairs::self_pairs(&world)? {
                set.pairs.push(pair);
                set.names.push(name);
            }
        }
        if set.pairs.len() > invar_sdk::MAX_ROWS {
            return Err(invar_sdk::error!(
                "{} rows (link–obstacle and link–link pairs); the frame holds {}: name fewer `links`, or ignore pairs in [self_collision]",
                set.pairs.len(),
                invar_sdk::MAX_ROWS
            ));
        }
        let scratch = Scratch::new(&world.bodies, set.obstacles.len(), &set.pairs);
        Ok(Collision {
            d_safe: c.d_safe,
            gamma: c.gamma,
            activation,
            shapes: world.bodies,
            obstacles: set.obstacles,
            pairs: set.pairs,
            names: set.names,
            prismatic: prismatic_joints(ctx.info()),
            scratch: RefCell::new(scratch),
        })
    }

    fn row_names(&self) -> Vec<String> {
        self.names.clone()
    }

    fn rows(&self, f: &Frame, out: &mut [AbiRow]) -> Result<(), invar_sdk::Error> {
        let reach = self.d_safe + self.activation;
        let mut scratch = self.scratch.try_borrow_mut().map_err(|_| "rows re-entered")?;
        scratch.start(f, &self.obstacles);
        // The chain's motion, once the first row in reach needs it.
        let mut motion = None;
        for (p, (pair, row)) in self.pairs.iter().zip(out.iter_mut()).enumerate() {
            // Every field a supervisor reads (the Hessian is not: `has_hessian` is 0); out of
            // reach, the row stays inactive.
            row.degree = 2;
            row.has_hessian = 0;
            row.a = [0.0; invar_sdk::abi::MAX_INPUTS];
            row.b = 0.0;
            row.unit = invar_sdk::abi::units::METRE;
            row.gamma = self.gamma;
            row.scale = 1.0;
            row.y = [-self.activation, 0.0, 0.0];
            let Some(w) = scratch.nearest(f, &self.shapes, &self.obstacles, pair, p, reach) else {
                continue;
            };
            let other = match &pair.other {
                Other::Obstacle(o) => {
                    let (_, v, a) = scratch.obstacles[*o];
                    row::Motion::Given(v, a)
                }
                Other::Link { body, .. } => row::Motion::Body(*body),
            };
            let motion = motion.get_or_insert_with(|| ChainMotion::new(f, &self.prismatic));
            row::write(row, f, motion, self.d_safe, &w, pair.body, other);
        }
        Ok(())
    }
}

invar_sdk::export_plugin!(ConstraintPlugin<Collision>);
