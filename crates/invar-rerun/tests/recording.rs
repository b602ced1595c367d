//! Short scenes recorded to `.rrd` and read back with Rerun's own decoder: entity paths, rows
//! per time series, the blueprint, and values that must equal the run report's.

use invar_host::{Report, RunOptions, Scene, Simulation};
use invar_rerun::{Recorder, Sink};
use re_chunk::external::re_log_types::{LogMsg, StoreKind};
use std::collections::HashMap;

/// What a recording holds, decoded.
struct Decoded {
    /// Rows per entity in the recording store.
    rows: HashMap<String, usize>,
    /// Every scalar value per entity, in order.
    values: HashMap<String, Vec<f64>>,
    /// Entities of the blueprint store.
    blueprint_entities: usize,
}

/// Records `duration` s of a shipped scene and decodes the file.
fn record(scene: &str, duration: f64, ghost: bool) -> (Report, u64, Decoded) {
    record_file(
        &format!("{}/../../scenes/{scene}", env!("CARGO_MANIFEST_DIR")),
        duration,
        ghost,
    )
}

/// Records `duration` s of the scene file at `path` and decodes the recording.
fn record_file(path: &str, duration: f64, ghost: bool) -> (Report, u64, Decoded) {
    let scene = Scene::load(path).unwrap();
    let options = RunOptions {
        duration: Some(duration),
        ..Default::default()
    };
    let mut sim = Simulation::new(&scene, &options).unwrap();
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "invar-recording-{}-{}.rrd",
        scene.name(),
        std::process::id()
    ));
    let mut rec = Recorder::new(&sim, &Sink::File(path.clone()), 60.0).unwrap();
    if ghost {
        let samples = invar_rerun::ghost_samples(&scene.ghost().unwrap().unwrap(), &options, 60.0).unwrap();
        assert_eq!(samples.len(), (duration * 60.0).round() as usize + 1);
        rec.set_ghost(samples).unwrap();
    }
    let ticks = sim.total_ticks();
    for _ in 0..ticks {
        sim.step();
        rec.tick(&sim).unwrap();
    }
    rec.finish().unwrap();
    let report = sim.report(0.0);

    let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
    let mut decoded = Decoded {
        rows: HashMap::new(),
        values: HashMap::new(),
        blueprint_entities: 0,
    };
    let scalar = rerun::Scalars::descriptor_scalars().component;
    for msg in re_log_encoding::Decoder::<LogMsg>::decode_lazy(file) {
        let LogMsg::ArrowMsg(store, arrow) = msg.unwrap() else {
            continue;
        };
        let chunk = re_chunk::Chunk::from_arrow_msg(&arrow).unwrap();
        if store.kind() == StoreKind::Blueprint {
            decoded.blueprint_entities += 1;
            continue;
        }
        let entity = chunk.entity_path().to_string();
        *decoded.rows.entry(entity.clone()).or_default() += chunk.num_rows();
        for slice in chunk.iter_slices::<f64>(scalar) {
            decoded
                .values
                .entry(entity.clone())
                .or_default()
                .extend_from_slice(slice);
        }
    }
    std::fs::remove_file(&path).ok();
    (report, ticks, decoded)
}

fn max(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn trajectory_recording_reads_back_with_the_report_values() {
    let (report, ticks, d) = record("trajectory_supervision.toml", 3.0, true);
    let (rows, values) = (&d.rows, &d.values);
    for entity in [
        "/world/robot/base_link/visual_0",
        "/world/robot/forearm",
        "/world/tool",
        "/world/tool_frame",
        "/plots/u_corrected/z",
        "/plots/tau/elbow",
        "/plots/tau_limits/elbow/upper",
        "/plots/phi/sector/outer_radius",
        "/plots/supervisor_us",
        "/world/constraints/sector/left_wall",
        "/world/constraints/sector/outer_radius",
        "/world/paths/tool",
        "/world/paths/ghost",
        "/world/ghost",
        "/world/phases",
        "/events",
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
        let recorded = max(&values[&format!("/plots/y/{}", c.name)]);
        assert_eq!(recorded, c.max_y, "{}", c.name);
    }
    // The first 3 s hold IC1 (the outer radius): its surface turns orange and back.
    assert!(
        rows["/world/constraints/sector/outer_radius"] >= 3,
        "mesh, then recoloured on and off"
    );
    // The loop's fidelity line at the start, then the phases.
    assert!(rows["/events"] >= 2, "the loop line and an IC phase within 3 s");
    assert!(
        !rows.contains_key("/plots/y_reference/sector/top_wall"),
        "a robot-supervised scene"
    );
    // The supervisor's max Φ bounds every plane row's Φ (unit gradients: no rescaling), and
    // the outer radius, which binds in IC1, reaches Φ ≥ 0.
    let phi_max = &values["/plots/phi_max"];
    assert_eq!(phi_max.len(), ticks as usize);
    for wall in ["left_wall", "right_wall", "top_wall", "bottom_wall"] {
        let phi = &values[&format!("/plots/phi/sector/{wall}")];
        assert!(phi.iter().zip(phi_max).all(|(p, m)| *p <= *m + 1e-12), "{wall}");
    }
    assert!(max(&values["/plots/phi/sector/outer_radius"]) >= 0.0);
    assert!(d.blueprint_entities > 0, "the blueprint is in the file");
}

#[test]
fn haptic_recording_has_both_coordinates_of_the_floor() {
    let (report, ticks, d) = record("haptic_rendering.toml", 4.0, false);
    for c in &report.constraints {
        let real = max(&d.values[&format!("/plots/y/{}", c.name)]);
        let reference = max(&d.values[&format!("/plots/y_reference/{}", c.name)]);
        assert_eq!(real, c.max_y, "{} on the real coordinates", c.name);
        assert_eq!(Some(reference), c.max_y_reference, "{} on the reference", c.name);
    }
    assert_eq!(d.rows["/plots/operator_force/z"], ticks as usize);
    assert!(d.rows.contains_key("/world/constraints/box/cosine_floor"));
    // The hand presses the floor within 4 s: the floor row binds, so its surface is recoloured.
    assert!(d.rows["/world/constraints/box/cosine_floor"] >= 2);
}

/// A scene of `urdf` (a path) on its joints, held by `joint-pd` at `q0`, unsupervised.
fn joint_scene(name: &str, urdf: &str, tool: &str, q0: &str) -> String {
    let text = format!(
        r#"robot = "{urdf}"
dt = 0.0005
duration = 0.05
initial_q = {q0}
[chain]
tool = "{tool}"
[control]
supervised = "joints"
[[plugins]]
kind = "nominal"
path = "invar_plugin_joint_pd"
[plugins.config]
kp = 25.0
target = {q0}
[[plugins]]
kind = "supervisor"
path = "invar_plugin_passthrough"
"#
    );
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn collada_visuals_are_drawn_as_meshes() {
    // The Panda's visuals are COLLADA files, which the viewer does not read: the recorder reads
    // them (invar_robot::collada_parts) and logs their triangles, one Mesh3D per part.
    let urdf = format!(
        "{}/../../robots/example-robot-data/robots/panda_description/urdf/panda.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let path = joint_scene(
        "panda",
        &urdf,
        "panda_hand",
        "[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]",
    );
    let (_, _, d) = record_file(&path, 0.05, false);
    let link1: Vec<&String> = d.rows.keys().filter(|k| k.contains("panda_link1/")).collect();
    assert!(link1.iter().any(|k| k.ends_with("/visual_0/part_0")), "{link1:?}");
    assert!(!link1.iter().any(|k| k.contains("/collision_")), "{link1:?}");
}

#[test]
fn a_link_whose_visual_cannot_be_shown_is_drawn_by_its_collision_shapes() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fallback-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("arm.urdf");
    let inertial =
        r#"<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#;
    std::fs::write(
        &urdf,
        format!(
            r#"<robot name="a"><link name="base"/>
  <link name="arm">{inertial}<visual><geometry><mesh filename="missing.dae"/></geometry></visual>
    <collision><origin xyz="0 0 0.1"/><geometry><box size="0.05 0.05 0.2"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/></joint></robot>"#
        ),
    )
    .unwrap();
    let path = joint_scene("fallback", urdf.to_str().unwrap(), "arm", "[0.3]");
    let (_, _, d) = record_file(&path, 0.05, false);
    let arm: Vec<&String> = d.rows.keys().filter(|k| k.contains("/arm/")).collect();
    assert!(
        arm.iter().any(|k| k.ends_with("/collision_0")) && !arm.iter().any(|k| k.contains("/visual_")),
        "{arm:?}"
    );
}
