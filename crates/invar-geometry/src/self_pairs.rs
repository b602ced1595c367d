//! The arm's own pairs of links that may collide (`[self_collision]` in a scene): every two
//! links with collision shapes on bodies of the chain that are neither the same body nor
//! adjacent (one joint apart), less the pairs the scene ignores, as an SRDF's disabled pairs.
//!
//! ```toml
//! [self_collision]
//! ignore = [["panda_link0", "panda_link2"]]   # pairs never checked (default none)
//! ```

use crate::{BodyShapes, GeometryError};

/// `[self_collision]` as written.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelfCollisionSpec {
    /// Pairs of links never checked (either order).
    #[serde(default)]
    pub ignore: Vec<[String; 2]>,
}

/// One pair of the arm's links checked against each other.
#[derive(Debug, Clone, PartialEq)]
pub struct SelfPair {
    /// The two links, the one nearer the base first.
    pub links: [String; 2],
    /// Their chain bodies (`bodies[0] + 2 ≤ bodies[1]`).
    pub bodies: [usize; 2],
    /// Each link's shapes, as indices into its body's in [`BodyShapes::bodies`].
    pub shapes: [Vec<usize>; 2],
}

impl SelfPair {
    /// The pair's name: `link_a/link_b`.
    pub fn name(&self) -> String {
        format!("{}/{}", self.links[0], self.links[1])
    }
}

/// The links of `shapes` with collision shapes: (body, link, its shapes' indices), base first.
fn links(shapes: &BodyShapes) -> Vec<(usize, &str, Vec<usize>)> {
    let mut out: Vec<(usize, &str, Vec<usize>)> = Vec::new();
    for (b, body) in shapes.bodies.iter().enumerate() {
        for (s, shape) in body.iter().enumerate() {
            match out.iter_mut().find(|(ob, l, _)| *ob == b && *l == shape.link) {
                Some((_, _, v)) => v.push(s),
                None => out.push((b, shape.link.as_str(), vec![s])),
            }
        }
    }
    out
}

/// The pairs `spec` leaves to check among `shapes`' links; a link in `ignore` that has no
/// collision shape on the chain is an error at its key.
pub fn self_pairs(shapes: &BodyShapes, spec: &SelfCollisionSpec) -> Result<Vec<SelfPair>, GeometryError> {
    let links = links(shapes);
    for (i, pair) in spec.ignore.iter().enumerate() {
        for (k, name) in pair.iter().enumerate() {
            if !links.iter().any(|(_, l, _)| l == name) {
                let known: Vec<&str> = links.iter().map(|(_, l, _)| *l).collect();
                return Err(GeometryError {
                    key: vec!["self_collision".into(), "ignore".into(), i.to_string(), k.to_string()],
                    message: format!(
                        "no link `{name}` with collision shapes on the chain; there are: {}",
                        known.join(", ")
                    ),
                });
            }
        }
    }
    let ignored = |a: &str, b: &str| {
        spec.ignore
            .iter()
            .any(|[x, y]| (x == a && y == b) || (x == b && y == a))
    };
    let mut out = Vec::new();
    for (i, (ba, la, sa)) in links.iter().enumerate() {
        for (bb, lb, sb) in &links[i + 1..] {
            if *bb < ba + 2 || ignored(la, lb) {
                continue;
            }
            out.push(SelfPair {
                links: [la.to_string(), lb.to_string()],
                bodies: [*ba, *bb],
                shapes: [sa.clone(), sb.clone()],
            });
        }
    }
    Ok(out)
}
