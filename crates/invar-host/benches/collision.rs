//! The collision set's rows, over 200 consecutive ticks of a scene (0.1 s; the set keeps what
//! one tick's queries found for the next, as in a run):
//!
//! - `scenes/panda_obstacles.toml`, 8 links × 3 obstacles (24 rows): parry3d distances between
//!   the Panda's link hulls and a half-space, a box and a ball, with each active row's Jacobian
//!   terms. Once with the ball near the arm (from t = 1.65 s: pairs within reach, several
//!   active), and once with the same frames lifted 10 m (every pair far: what a pair beyond
//!   reach costs). Goal (#30): ≤ 5 µs per tick with the ball near (3 µs), under 0.1 µs per far
//!   pair.
//! - `scenes/panda_self_collision.toml`, the arm's 36 pairs of its own links, from t = 0.3 s
//!   (the fingers near panda_link2, the rows binding).

#[path = "../tests/support/panda_collision.rs"]
mod panda_collision;

use criterion::{Criterion, criterion_group, criterion_main};
use invar_plugin_collision::{Collision, Config};
use invar_sdk::Constraint;
use invar_sdk::abi::{AbiRow, Frame, MAX_ROWS};
use panda_collision::{frames, own_links, set};
use std::hint::black_box;

/// Benchmarks `set`'s rows over `frames`, cycling.
fn cycle(c: &mut Criterion, label: &str, set: &Collision, frames: &[Frame]) {
    let n = set.row_names().len();
    let mut rows = [AbiRow::EMPTY; MAX_ROWS];
    let mut active = 0;
    for frame in frames {
        set.rows(frame, &mut rows[..n]).unwrap();
        active += rows[..n].iter().filter(|r| r.a.iter().any(|v| *v != 0.0)).count();
    }
    let per_tick = active as f64 / frames.len() as f64;
    let mut k = 0;
    c.bench_function(
        &format!("collision/{label} ({per_tick:.1} of {n} rows in reach)"),
        |b| {
            b.iter(|| {
                k = (k + 1) % frames.len();
                set.rows(black_box(&frames[k]), black_box(&mut rows[..n])).unwrap()
            })
        },
    );
}

fn bench(c: &mut Criterion) {
    let links = [
        "panda_link3",
        "panda_link4",
        "panda_link5",
        "panda_link6",
        "panda_link7",
        "panda_hand",
        "panda_leftfinger",
        "panda_rightfinger",
    ];
    let config = || Config {
        d_safe: 0.03,
        gamma: -5.0,
        activation: Some(0.25),
        links: Some(links.map(String::from).to_vec()),
        obstacles: None,
        self_collision: None,
    };
    let (text, path, near) = frames("panda_obstacles", 3300, 200);
    // The same ticks with the arm 10 m up: every link far from the table, the box and the ball.
    let far: Vec<Frame> = near
        .iter()
        .map(|f| {
            let mut f = *f;
            for p in f.body_position.iter_mut().chain(f.joint_origin.iter_mut()) {
                p[2] += 10.0;
            }
            f
        })
        .collect();
    for (label, frames) in [("ball near the arm", &near), ("the arm 10 m up", &far)] {
        let set = set(&text, &path, config());
        assert_eq!(set.row_names().len(), 24);
        cycle(c, &format!("8 links x 3 obstacles, {label}"), &set, frames);
    }
    let (text, path, folding) = frames("panda_self_collision", 600, 200);
    let set = set(&text, &path, own_links());
    assert_eq!(set.row_names().len(), 36);
    cycle(c, "36 pairs of the arm's own links, folding", &set, &folding);
}

criterion_group!(benches, bench);
criterion_main!(benches);
