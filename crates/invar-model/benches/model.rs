//! Model evaluation cost: FK, J, J̇q̇, M, n and g in one call, and resolved acceleration control.

use criterion::{Criterion, criterion_group, criterion_main};
use invar_model::rac::{RacOptions, RacOutput, resolve};
use invar_model::{Dynamics, Model, ModelOptions};
use invar_robot::Robot;
use nalgebra::Vector3;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = Robot::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/vishard3/vishard3.urdf"
    ))
    .unwrap();
    let model = Model::new(&robot, None, &ModelOptions::default()).unwrap();
    let mut d = Dynamics::default();
    let (q, qd) = ([0.2, 0.4, -1.0], [0.1, -0.3, 0.5]);
    c.bench_function("model/evaluate (FK, J, Jdot qdot, M, n, g)", |b| {
        b.iter(|| model.evaluate(black_box(&q), black_box(&qd), &mut d))
    });
    let mut tau = [0.0; 8];
    c.bench_function("model/inverse_dynamics (RNEA)", |b| {
        b.iter(|| model.inverse_dynamics(black_box(&q), black_box(&qd), black_box(&[1.0, 2.0, 3.0]), &mut tau))
    });
    model.evaluate(&q, &qd, &mut d);
    let options = RacOptions::default();
    let mut out = RacOutput::default();
    c.bench_function("model/rac resolve", |b| {
        b.iter(|| {
            resolve(
                &model,
                &d,
                &qd,
                black_box(&Vector3::new(0.1, 0.2, 0.3)),
                None,
                &options,
                &mut out,
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
