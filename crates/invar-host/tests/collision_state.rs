//! The collision set keeps state from tick to tick (each query's GJK start, each combination's
//! distance floor, the placements its shapes' motion is measured from). Its rows along a run agree
//! with the same set's rows computed from no state at every tick (every floor unknown, every
//! query cold): the same pairs in reach, the same distances. Its own test binary: the plugin
//! linked as a library brings its allocation counter.

#[path = "support/panda_collision.rs"]
mod panda_collision;

use invar_plugin_collision::Config;
use invar_sdk::Constraint;
use invar_sdk::abi::{AbiRow, Frame, MAX_ROWS};
use panda_collision::{frames, own_links, set};

/// Runs `config`'s set over `frames` twice, with its state and from none at each tick;
/// returns the row-ticks in reach.
fn agree(text: &str, path: &str, frames: &[Frame], config: impl Fn() -> Config, reach: f64) -> usize {
    let (kept, mut cold) = (set(text, path, config()), set(text, path, config()));
    let mut none = Vec::new();
    cold.save_state(&mut none).unwrap();
    let n = kept.row_names().len();
    let (mut a, mut b) = ([AbiRow::EMPTY; MAX_ROWS], [AbiRow::EMPTY; MAX_ROWS]);
    let mut in_reach = 0;
    for (t, f) in frames.iter().enumerate() {
        kept.rows(f, &mut a[..n]).unwrap();
        cold.load_state(&none).unwrap();
        cold.rows(f, &mut b[..n]).unwrap();
        for (r, (x, y)) in a[..n].iter().zip(&b[..n]).enumerate() {
            let active = |row: &AbiRow| row.a.iter().any(|v| *v != 0.0);
            let name = &kept.row_names()[r];
            // y = d_safe − d; at the edge of reach GJK's tolerance may fall either side.
            let d = -y.y[0];
            if active(x) != active(y) && (d + reach).abs() > 1e-8 {
                panic!(
                    "tick {t}, {name}: in reach {} with state, {} without",
                    active(x),
                    active(y)
                );
            }
            if active(x) && active(y) {
                assert!(
                    (x.y[0] - y.y[0]).abs() < 1e-9,
                    "tick {t}, {name}: {} against {}",
                    x.y[0],
                    y.y[0]
                );
                in_reach += 1;
            }
        }
    }
    in_reach
}

#[test]
fn rows_with_the_kept_state_agree_with_rows_from_none() {
    // The ball passing the arm (1.4–1.9 s): pairs come into reach and leave it.
    let (text, path, near) = frames("panda_obstacles", 2800, 1000);
    let config = || Config {
        d_safe: 0.03,
        gamma: -5.0,
        activation: Some(0.25),
        links: None,
        obstacles: None,
        self_collision: None,
    };
    let in_reach = agree(&text, &path, &near, config, 0.28);
    assert!(in_reach > 5000, "only {in_reach} row-ticks in reach");
    // The arm folding onto itself.
    let (text, path, folding) = frames("panda_self_collision", 400, 600);
    let in_reach = agree(&text, &path, &folding, own_links, 0.11);
    assert!(in_reach > 3000, "only {in_reach} row-ticks in reach");
}
