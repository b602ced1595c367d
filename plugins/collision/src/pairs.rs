//! The set's pairs, from its config and the scene's world: each named link against each named
//! obstacle, and with `self_collision` the arm's own pairs of links the scene's
//! `[self_collision]` leaves to check.

use invar_geometry::{Obstacle, World};

/// What a link is kept away from.
pub(crate) enum Other {
    /// An obstacle (index into the set's obstacles).
    Obstacle(usize),
    /// Another link of the arm: its chain body and its shapes there.
    Link {
        /// The body.
        body: usize,
        /// Its shapes in `shapes.bodies[body]` (indices).
        shapes: Vec<usize>,
    },
}

/// One supervised pair: a row.
pub(crate) struct Pair {
    /// The link's body in the chain.
    pub(crate) body: usize,
    /// The link's shapes in `shapes.bodies[body]` (indices).
    pub(crate) shapes: Vec<usize>,
    /// What it is kept away from.
    pub(crate) other: Other,
}

impl Pair {
    /// How many shapes the other side has.
    pub(crate) fn other_shapes(&self) -> usize {
        match &self.other {
            Other::Obstacle(_) => 1,
            Other::Link { shapes, .. } => shapes.len(),
        }
    }
}

/// The pairs with their row names, and the obstacles they use.
pub(crate) struct Pairs {
    /// The pairs, in row order.
    pub(crate) pairs: Vec<Pair>,
    /// Each pair's row name.
    pub(crate) names: Vec<String>,
    /// The obstacles the pairs name, each once.
    pub(crate) obstacles: Vec<Obstacle>,
}

/// The moving links with collision shapes, in chain order.
fn moving_links(world: &World) -> Vec<&str> {
    world
        .bodies
        .bodies
        .iter()
        .skip(1)
        .flatten()
        .map(|s| s.link.as_str())
        .fold(Vec::new(), |mut v, l| {
            if !v.contains(&l) {
                v.push(l);
            }
            v
        })
}

/// Every `links` × `obstacles` pair (defaults: every moving link with shapes, every obstacle);
/// a name that does not exist is an error at its key.
pub(crate) fn obstacle_pairs(
    world: &World,
    links: Option<&[String]>,
    obstacles: Option<&[String]>,
) -> Result<Pairs, invar_sdk::Error> {
    let all_links = moving_links(world);
    let links: Vec<String> = match links {
        Some(l) => l.to_vec(),
        None => all_links.iter().map(|s| s.to_string()).collect(),
    };
    let obstacle_names: Vec<String> = match obstacles {
        Some(o) => o.to_vec(),
        None => world.obstacles.iter().map(|o| o.name.clone()).collect(),
    };
    let bodies = &world.bodies.bodies;
    let mut out = Pairs {
        pairs: Vec::new(),
        names: Vec::new(),
        obstacles: Vec::new(),
    };
    // The scene's obstacles the pairs use, in first use: pairs index into `out.obstacles`.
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
            let index = match used.iter().position(|&o| o == obstacle) {
                Some(k) => k,
                None => {
                    used.push(obstacle);
                    used.len() - 1
                }
            };
            out.pairs.push(Pair {
                body,
                shapes: shapes.clone(),
                other: Other::Obstacle(index),
            });
            out.names.push(format!("{link}/{name}"));
        }
    }
    out.obstacles = used.iter().map(|&o| world.obstacles[o].clone()).collect();
    Ok(out)
}

/// The arm's own pairs the scene's `[self_collision]` leaves to check, the link farther from
/// the base first in each (its body moves with more joints).
pub(crate) fn self_pairs(world: &World) -> Result<Vec<(Pair, String)>, invar_sdk::Error> {
    let pairs = world.self_pairs.as_ref().ok_or(
        "self_collision = true needs the scene's [self_collision] table (its ignore list, which the host's measurement shares)",
    )?;
    Ok(pairs
        .iter()
        .map(|p| {
            (
                Pair {
                    body: p.bodies[1],
                    shapes: p.shapes[1].clone(),
                    other: Other::Link {
                        body: p.bodies[0],
                        shapes: p.shapes[0].clone(),
                    },
                },
                p.name(),
            )
        })
        .collect())
}
