//! A short scene recorded to `.rrd` and read back with Rerun's own decoder: entity paths, rows
//! per time series, and a value that must equal the run report's.

use invar_host::{RunOptions, Scene, Simulation};
use invar_rerun::{Recorder, Sink};
use re_chunk::external::re_log_types::LogMsg;
use std::collections::HashMap;

#[test]
fn recording_reads_back_with_the_report_values() {
    let scene = Scene::load(format!(
        "{}/../../scenes/trajectory_supervision.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut sim = Simulation::new(
        &scene,
        &RunOptions {
            duration: Some(3.0),
            ..Default::default()
        },
    )
    .unwrap();
    let path = std::env::temp_dir().join(format!("invar-recording-{}.rrd", std::process::id()));
    let mut rec = Recorder::new(&sim, &Sink::File(path.clone()), 60.0).unwrap();
    let ticks = sim.total_ticks();
    for _ in 0..ticks {
        sim.step();
        rec.tick(&sim).unwrap();
    }
    rec.finish().unwrap();
    let report = sim.report(0.0);

    // Decode: rows per entity and every scalar value per entity.
    let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
    let mut rows: HashMap<String, usize> = HashMap::new();
    let mut values: HashMap<String, Vec<f64>> = HashMap::new();
    let scalar = rerun::Scalars::descriptor_scalars().component;
    for msg in re_log_encoding::Decoder::<LogMsg>::decode_lazy(file) {
        let LogMsg::ArrowMsg(_, arrow) = msg.unwrap() else {
            continue;
        };
        let chunk = re_chunk::Chunk::from_arrow_msg(&arrow).unwrap();
        let entity = chunk.entity_path().to_string();
        *rows.entry(entity.clone()).or_default() += chunk.num_rows();
        for slice in chunk.iter_slices::<f64>(scalar) {
            values.entry(entity.clone()).or_default().extend_from_slice(slice);
        }
    }
    for entity in [
        "/world/robot/base_link/visual_0",
        "/world/robot/forearm",
        "/world/tool",
        "/plots/u_corrected/z",
        "/plots/tau/elbow",
    ] {
        assert!(
            rows.contains_key(entity),
            "{entity} missing; have {:?}",
            rows.keys().collect::<Vec<_>>()
        );
    }
    // One row per tick in every time series.
    assert_eq!(rows["/plots/y/sector/top_wall"], ticks as usize);
    assert_eq!(rows["/plots/tau/shoulder"], ticks as usize);
    // 3D at 60 Hz of simulated time: 3 s → 180 frames (± the first).
    let frames = rows["/world/robot/forearm"];
    assert!((180..=181).contains(&frames), "{frames} 3D frames");
    // A known value: the largest recorded y of a row equals the report's max_y.
    for c in &report.constraints {
        let recorded = values[&format!("/plots/y/{}", c.name)]
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(recorded, c.max_y, "{}", c.name);
    }
    std::fs::remove_file(&path).ok();
}
