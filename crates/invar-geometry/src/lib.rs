//! Scene geometry for Invar, in `parry3d-f64`: the scene's obstacles ([`Obstacle`]: a convex
//! shape, a pose and a motion known at every time), the robot's collision shapes per chain
//! body ([`BodyShapes`]), and the distance between a body's shape and an obstacle with its
//! witness points ([`closest`]), and the arm's own pairs of links that may collide
//! ([`self_pairs`]).
//!
//! The plant (contacts), the host (the distance measured on the plant's true poses), the
//! `collision` constraint plugin (rows on the model's poses) and the recorder (drawing) build
//! their geometry here, from the same scene text, so that all four agree.

mod body;
mod bound;
mod convert;
mod convex;
mod distance;
mod error;
mod floor;
mod hull;
mod mesh;
mod motion;
mod obstacle;
mod self_pairs;
mod shape;
mod travel;
mod world;

pub use body::{BodyShape, BodyShapes};
pub use bound::{Bound, gap, may_reach};
pub use convert::{pose_from_parry, pose_to_parry, vec_from_parry, vec_to_parry};
pub use convex::{Convex, Warm, closest_convex, is_convex};
pub use distance::{Witness, closest};
pub use error::{GeometryError, LinkShapeError, ShapeError, WorldError};
pub use floor::{FLOOR_MARGIN, Floor, Placed};
pub use hull::Hull;
pub use mesh::{HALFSPACE_DRAWN_HALF_SIDE, TriMesh, trimesh};
pub use motion::Motion;
pub use obstacle::{Obstacle, ObstacleSpec};
pub use parry3d_f64 as parry;
pub use self_pairs::{SelfCollisionSpec, SelfPair, self_pairs};
pub use shape::shape_for;
pub use travel::{body_moved, moved, reach_from_origin};
pub use world::{World, WorldTables};
