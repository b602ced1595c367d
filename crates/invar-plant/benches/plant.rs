//! One plant step of the ViSHaRD3 under torque, for rapier's default and Invar's chosen settings.

use criterion::{Criterion, criterion_group, criterion_main};
use invar_plant::{Plant, PlantOptions};
use invar_robot::Robot;

fn bench(c: &mut Criterion) {
    let robot = Robot::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/vishard3/vishard3.urdf"
    ))
    .unwrap();
    for (name, iterations) in [
        ("plant/step chosen (1 solver iteration)", 1),
        ("plant/step rapier default (4 solver iterations)", 4),
    ] {
        let options = PlantOptions {
            solver_iterations: iterations,
            ..PlantOptions::default()
        };
        let mut plant = Plant::new(&robot, None, &options).unwrap();
        plant.set_state(&[0.3, 0.5, -1.0], &[0.0; 3]).unwrap();
        let mut k = 0u64;
        c.bench_function(name, |b| {
            b.iter(|| {
                // A slowly varying torque keeps the arm moving without leaving its limits.
                let s = ((k as f64) * 1e-3).sin();
                plant.set_torques(&[0.5 * s, 5.0 + s, 1.5 - 0.5 * s]);
                plant.step();
                k += 1;
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
