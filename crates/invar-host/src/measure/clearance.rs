//! The distance between the robot and the scene's obstacles, measured on the plant's true
//! link poses after every plant step with parry3d, independently of any constraint plugin:
//! per chain body and obstacle its minimum over the run, and the deepest contact rapier found.

use invar_geometry::{BodyShapes, Obstacle, closest};
use invar_plant::Plant;

/// The geometry measured: the bodies with collision shapes, and the obstacles.
pub(crate) struct Clearance {
    bodies: BodyShapes,
    obstacles: Vec<Obstacle>,
    /// Per measured pair: (body, obstacle index, the body's first link with shapes).
    pairs: Vec<(usize, usize, String)>,
}

/// The measured figures (part of the run's state, so that snapshots restore them).
#[derive(Debug, Clone, Default)]
pub(crate) struct ClearanceStats {
    /// Per pair of [`Clearance`]: the minimum signed distance so far (m) and when (s).
    pub(crate) min: Vec<(f64, f64)>,
    /// Plant steps that ended with a link touching or penetrating an obstacle.
    pub(crate) contact_steps: u64,
    /// The deepest penetration rapier reported (m).
    pub(crate) max_penetration: Option<f64>,
}

/// Beyond this distance (m) a pair is still measured exactly: every pair, every step.
const FAR: f64 = 1e3;

impl Clearance {
    /// The pairs of every body with collision shapes and every obstacle; `None` without
    /// obstacles.
    pub(crate) fn new(bodies: BodyShapes, obstacles: Vec<Obstacle>) -> Option<(Clearance, ClearanceStats)> {
        if obstacles.is_empty() {
            return None;
        }
        let mut pairs = Vec::new();
        for (b, shapes) in bodies.bodies.iter().enumerate() {
            if let Some(first) = shapes.first() {
                for o in 0..obstacles.len() {
                    pairs.push((b, o, first.link.clone()));
                }
            }
        }
        let stats = ClearanceStats {
            min: vec![(f64::INFINITY, 0.0); pairs.len()],
            ..ClearanceStats::default()
        };
        Some((
            Clearance {
                bodies,
                obstacles,
                pairs,
            },
            stats,
        ))
    }

    /// Measures the plant as it is now (after a step).
    pub(crate) fn measure(&self, plant: &Plant, stats: &mut ClearanceStats) {
        let t = plant.time();
        for (p, (b, o, _)) in self.pairs.iter().enumerate() {
            let body = plant.body_pose(*b);
            let (pose, _, _) = self.obstacles[*o].at(t);
            let obstacle = &self.obstacles[*o];
            for s in &self.bodies.bodies[*b] {
                let at = body * s.local;
                if let Some(w) = closest(&*s.shape.0, &at, &*obstacle.shape.0, &pose, FAR)
                    && w.distance < stats.min[p].0
                {
                    stats.min[p] = (w.distance, t);
                }
            }
        }
        if let Some(depth) = plant.penetration() {
            stats.contact_steps += 1;
            stats.max_penetration = Some(stats.max_penetration.map_or(depth, |d| d.max(depth)));
        }
    }

    /// The robot's collision shapes per body.
    pub(crate) fn bodies(&self) -> &BodyShapes {
        &self.bodies
    }

    /// The obstacles.
    pub(crate) fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The report's rows: per pair, its link, obstacle, minimum distance and when.
    pub(crate) fn report(&self, stats: &ClearanceStats) -> Vec<crate::report::ClearanceReport> {
        self.pairs
            .iter()
            .zip(&stats.min)
            .map(|((_, o, link), (d, t))| crate::report::ClearanceReport {
                link: link.clone(),
                obstacle: self.obstacles[*o].name.clone(),
                min_distance_m: *d,
                at_s: *t,
            })
            .collect()
    }
}
