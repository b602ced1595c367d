//! The distance between the robot and the scene's obstacles, and between the arm's own links
//! (`[self_collision]`), measured on the plant's true link poses after every plant step with
//! parry3d, independently of any constraint plugin: per chain body and obstacle, and per pair
//! of links, its minimum over the run; and the deepest contact rapier found. A pair of shapes
//! is queried only when two lower bounds on its distance are below the pair's minimum so far:
//! its bounds' gap, and its last measured distance less how far either shape may have moved
//! since (its [`Floor`]). The minima are those of querying every pair every step. The plant is
//! given as what is measured of it: its time, its bodies' poses and its deepest contact.

use invar_geometry::{BodyShapes, Floor, Obstacle, Placed, SelfPair, closest, gap};
use nalgebra::Isometry3;

/// The geometry measured: the bodies with collision shapes, the obstacles, the arm's pairs.
pub(crate) struct Clearance {
    bodies: BodyShapes,
    obstacles: Vec<Obstacle>,
    /// Per measured pair: (body, obstacle index, the body's first link with shapes).
    pairs: Vec<(usize, usize, String)>,
    /// The arm's own pairs of links (empty without `[self_collision]`).
    self_pairs: Vec<SelfPair>,
    /// Per measured pair, the index of its first shape's [`Floor`] in [`ClearanceStats::floors`].
    floor_start: Vec<usize>,
    /// Per pair of links, the index of its first pair of shapes' [`Floor`] in
    /// [`ClearanceStats::self_floors`].
    self_floor_start: Vec<usize>,
}

/// Lowers `min` (a distance and when) to the distance between `a` and `b` at time `t` where
/// that is below it, querying only when neither their bounds' gap nor `floor` shows that it
/// cannot be; a query renews `floor`.
fn lower(min: &mut (f64, f64), floor: &mut Floor, t: f64, a: &Placed, b: &Placed) {
    if gap(a.bound, &a.at, b.bound, &b.at) >= min.0 || floor.bound(a, b) >= min.0 {
        return;
    }
    // Beyond the queries' reach, the distance is at least that reach.
    let found = closest(a.shape, &a.at, b.shape, &b.at, FAR).map(|w| w.distance);
    floor.renew(found.unwrap_or(FAR), a, b);
    if let Some(d) = found
        && d < min.0
    {
        *min = (d, t);
    }
}

/// The measured figures (part of the run's state, so that snapshots restore them).
#[derive(Debug, Clone, Default)]
pub(crate) struct ClearanceStats {
    /// Per pair of [`Clearance`]: the minimum signed distance so far (m) and when (s).
    pub(crate) min: Vec<(f64, f64)>,
    /// Per pair of the arm's own links: the same.
    pub(crate) self_min: Vec<(f64, f64)>,
    /// Per measured pair and shape of its body, the shape's [`Floor`] against the obstacle.
    pub(crate) floors: Vec<Floor>,
    /// Per pair of links and pair of their shapes, its [`Floor`].
    pub(crate) self_floors: Vec<Floor>,
    /// Plant steps that ended with a link touching or penetrating an obstacle.
    pub(crate) contact_steps: u64,
    /// The deepest penetration rapier reported (m).
    pub(crate) max_penetration: Option<f64>,
}

/// The queries' reach (m): within it a distance is measured exactly.
const FAR: f64 = 1e3;

impl Clearance {
    /// The pairs of every body with collision shapes and every obstacle, and the arm's own
    /// `self_pairs`; `None` with neither.
    pub(crate) fn new(
        bodies: BodyShapes,
        obstacles: Vec<Obstacle>,
        self_pairs: Vec<SelfPair>,
    ) -> Option<(Clearance, ClearanceStats)> {
        if obstacles.is_empty() && self_pairs.is_empty() {
            return None;
        }
        let mut pairs = Vec::new();
        let (mut floor_start, mut floors) = (Vec::new(), 0);
        for (b, shapes) in bodies.bodies.iter().enumerate() {
            if let Some(first) = shapes.first() {
                for o in 0..obstacles.len() {
                    pairs.push((b, o, first.link.clone()));
                    floor_start.push(floors);
                    floors += shapes.len();
                }
            }
        }
        let (mut self_floor_start, mut self_floors) = (Vec::new(), 0);
        for pair in &self_pairs {
            self_floor_start.push(self_floors);
            self_floors += pair.shapes[0].len() * pair.shapes[1].len();
        }
        let stats = ClearanceStats {
            min: vec![(f64::INFINITY, 0.0); pairs.len()],
            self_min: vec![(f64::INFINITY, 0.0); self_pairs.len()],
            floors: vec![Floor::none(); floors],
            self_floors: vec![Floor::none(); self_floors],
            ..ClearanceStats::default()
        };
        Some((
            Clearance {
                bodies,
                obstacles,
                pairs,
                self_pairs,
                floor_start,
                self_floor_start,
            },
            stats,
        ))
    }

    /// Measures the plant as it is now (after a step): at time `t`, chain body `b` at
    /// `body_pose(b)`, its deepest contact with an obstacle `penetration` (if it has one).
    pub(crate) fn measure(
        &self,
        t: f64,
        body_pose: impl Fn(usize) -> Isometry3<f64>,
        penetration: Option<f64>,
        stats: &mut ClearanceStats,
    ) {
        // A shape no nearer the obstacle than the pair's minimum so far, by its bounds or its
        // floor, cannot lower it and is not queried (`lower`).
        for (p, (b, o, _)) in self.pairs.iter().enumerate() {
            let body = body_pose(*b);
            let other = Placed::obstacle(&self.obstacles[*o], t);
            for (k, s) in self.bodies.bodies[*b].iter().enumerate() {
                let floor = &mut stats.floors[self.floor_start[p] + k];
                lower(&mut stats.min[p], floor, t, &Placed::of(s, &body), &other);
            }
        }
        self.measure_self(t, &body_pose, stats);
        if let Some(depth) = penetration {
            stats.contact_steps += 1;
            stats.max_penetration = Some(stats.max_penetration.map_or(depth, |d| d.max(depth)));
        }
    }

    /// The arm's own pairs, on the plant's poses now: a pair of shapes no nearer than the pair's
    /// minimum so far, by its bounds or its floor, cannot lower it and is not queried.
    fn measure_self(&self, t: f64, body_pose: &impl Fn(usize) -> Isometry3<f64>, stats: &mut ClearanceStats) {
        if self.self_pairs.is_empty() {
            return;
        }
        let mut poses: [Option<Isometry3<f64>>; invar_abi::MAX_BODIES] = [None; invar_abi::MAX_BODIES];
        let mut pose = |b: usize| *poses[b].get_or_insert_with(|| body_pose(b));
        for (q, (pair, min)) in self.self_pairs.iter().zip(stats.self_min.iter_mut()).enumerate() {
            let [ba, bb] = pair.bodies;
            let (pa, pb) = (pose(ba), pose(bb));
            let mut floors = stats.self_floors[self.self_floor_start[q]..].iter_mut();
            for &i in &pair.shapes[0] {
                let a = Placed::of(&self.bodies.bodies[ba][i], &pa);
                for &j in &pair.shapes[1] {
                    let floor = floors.next().expect("a floor per pair of shapes");
                    lower(min, floor, t, &a, &Placed::of(&self.bodies.bodies[bb][j], &pb));
                }
            }
        }
    }

    /// The smallest body–obstacle distance so far, with obstacles.
    pub(crate) fn min_obstacle(&self, stats: &ClearanceStats) -> Option<f64> {
        (!self.pairs.is_empty()).then(|| stats.min.iter().map(|m| m.0).fold(f64::INFINITY, f64::min))
    }

    /// The smallest distance between two of the arm's links so far, with `[self_collision]`.
    pub(crate) fn min_self(&self, stats: &ClearanceStats) -> Option<f64> {
        (!self.self_pairs.is_empty()).then(|| stats.self_min.iter().map(|m| m.0).fold(f64::INFINITY, f64::min))
    }

    /// The report's rows for the arm's own pairs.
    pub(crate) fn self_report(&self, stats: &ClearanceStats) -> Vec<crate::report::SelfClearanceReport> {
        self.self_pairs
            .iter()
            .zip(&stats.self_min)
            .map(|(p, (d, t))| crate::report::SelfClearanceReport {
                links: p.links.clone(),
                min_distance_m: *d,
                at_s: *t,
            })
            .collect()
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
