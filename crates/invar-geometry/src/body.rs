//! The robot's collision shapes, per body of its chain (a body is the links merged over fixed
//! and locked joints, as the plant and the model see them).

use invar_robot::{Robot, SerialChain};
use nalgebra::Isometry3;
use parry3d_f64::shape::SharedShape;

/// One collision shape of a body.
#[derive(Clone)]
pub struct BodyShape {
    /// The URDF link it comes from.
    pub link: String,
    /// Its pose in the body's frame.
    pub local: Isometry3<f64>,
    /// The convex shape (a mesh's convex hull).
    pub shape: SharedShape,
    /// Its bounding sphere, for skipping far pairs.
    pub bound: crate::Bound,
    /// Its form for the fast queries ([`crate::closest_convex`]).
    pub convex: Option<crate::Convex>,
}

/// Every body's collision shapes: `bodies[b]` for body b (0 the base, k + 1 after joint k).
#[derive(Clone, Default)]
pub struct BodyShapes {
    /// Per body, its shapes.
    pub bodies: Vec<Vec<BodyShape>>,
}

impl BodyShapes {
    /// The collision shapes of `chain`'s bodies; a mesh that does not resolve or has no hull
    /// is an error naming its link.
    pub fn new(robot: &Robot, chain: &SerialChain) -> Result<BodyShapes, crate::LinkShapeError> {
        let n = chain.dof();
        let mut bodies = vec![Vec::new(); n + 1];
        for (b, shapes) in bodies.iter_mut().enumerate() {
            for (l, in_body) in chain.body_links(b) {
                let link = &robot.links[l];
                for c in &link.collisions {
                    let (shape, turn) = crate::shape_for(&c.geometry).map_err(|source| crate::LinkShapeError {
                        link: link.name.clone(),
                        source,
                    })?;
                    shapes.push(BodyShape {
                        link: link.name.clone(),
                        local: in_body * c.origin * turn,
                        bound: crate::Bound::of(&*shape.0),
                        convex: crate::Convex::of(&shape),
                        shape,
                    });
                }
            }
        }
        Ok(BodyShapes { bodies })
    }

    /// The body holding `link`'s shapes, if it has any.
    pub fn body_of(&self, link: &str) -> Option<usize> {
        self.bodies
            .iter()
            .position(|shapes| shapes.iter().any(|s| s.link == link))
    }
}
