//! One plant step of the ViSHaRD3, frictionless as in the scenes, under a joint PD that swings
//! it inside its stops: the multibody's own step (Invar's default) against rapier's whole
//! pipeline with 1 and 4 (rapier's default) solver iterations.

use criterion::{Criterion, criterion_group, criterion_main};
use invar_plant::{Plant, PlantOptions};
use invar_robot::Robot;

fn bench(c: &mut Criterion) {
    let robot = Robot::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/vishard3/vishard3.urdf"
    ))
    .unwrap();
    for (name, iterations, direct_steps) in [
        ("plant/step direct (multibody alone)", 1, true),
        ("plant/step pipeline, 1 solver iteration", 1, false),
        ("plant/step pipeline, rapier default (4 solver iterations)", 4, false),
    ] {
        let options = PlantOptions {
            solver_iterations: iterations,
            friction: Some(vec![0.0; 3]),
            direct_steps,
            ..PlantOptions::default()
        };
        let mut plant = Plant::new(&robot, None, &options).unwrap();
        plant.set_state(&[0.3, 0.5, -1.0], &[0.0; 3]).unwrap();
        let mut k = 0u64;
        c.bench_function(name, |b| {
            b.iter(|| {
                // A slowly swinging target well inside the stops.
                let s = ((k as f64) * 1e-3).sin();
                let target = [0.3 + 0.5 * s, 0.5 - 0.3 * s, -1.0 + 0.8 * s];
                let tau: [f64; 3] = std::array::from_fn(|i| 60.0 * (target[i] - plant.q()[i]) - 4.0 * plant.qd()[i]);
                plant.set_torques(&tau);
                plant.step();
                k += 1;
            })
        });
        assert_eq!(plant.direct_steps() > 0, direct_steps, "{name}: the path benchmarked");
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
