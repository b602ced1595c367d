//! Recording Invar runs to Rerun (`rerun` 0.36.3): a `.rrd` file, a spawned viewer, or a running
//! viewer over gRPC.
//!
//! A [`Recorder`] observes a [`Simulation`] after each tick; it never runs inside the control
//! phase. Time series are kept in buffers reserved at start and sent in columns
//! (`send_columns`) every [`FLUSH_TICKS`] ticks; the 3D scene (link poses, tool, reference,
//! constraint colours) is logged at a configurable rate of simulated time. Everything is on the
//! timeline `sim_time`. A blueprint puts the 3D view beside the paper's plots.
//!
//! Entity paths:
//! - `world/robot/<link>` — link poses; `.../visual_<k>` — the URDF's visual shapes (static).
//! - `world/constraints/<set>/<row>` — each row's boundary surface (static mesh; orange while
//!   the row binds), for the constraint sets the recorder knows (`cylinder-sector`,
//!   `box-cosine-floor`).
//! - `world/tool_frame` — the tool frame's pose (axes).
//! - `world/tool`, `world/reference`, `world/state`, `world/ghost` — points;
//!   `world/paths/{tool,reference,ghost}` — the whole paths (static, at the end);
//!   `world/phases` — labelled markers where each invariance-control phase starts and ends.
//! - `events` — a text line at each phase's start and end.
//! - `plots/y/<set>/<row>` — every constraint output yᵢ on the robot's real coordinates;
//!   `plots/y_reference/<set>/<row>` — on the supervised reference (Fig. 6 scenes only);
//!   `plots/phi/<set>/<row>` — Φᵢ; position rows as yᵢ/‖∇hᵢ‖ and Φᵢ/‖∇hᵢ‖ (m).
//! - `plots/u_nominal/{x,y,z}`, `plots/u_corrected/{x,y,z}`, `plots/tau/<joint>`,
//!   `plots/tau_limits/<joint>/{upper,lower}`, `plots/operator_force/{x,y,z}`,
//!   `plots/active_constraints`, `plots/phi_max`, `plots/supervisor_us`.

mod geometry;
mod ghost;
mod layout;
mod obstacles;
mod phases;
mod series;
mod shapes;

pub use ghost::ghost_samples;
pub use phases::MERGE_GAP_S;
pub use series::FLUSH_TICKS;

use invar_abi::AbiRow;
use invar_host::{Kind, Simulation, in_units};
use rerun::{RecordingStream, RecordingStreamBuilder};
use std::path::PathBuf;

/// Where the recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Sink {
    /// Write an `.rrd` file.
    File(PathBuf),
    /// Start a viewer (`rerun` on `PATH`) and stream to it.
    Spawn,
    /// Stream to a running viewer at this gRPC URL (`None`: the default loopback address).
    Connect(Option<String>),
}

/// Why recording failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The Rerun SDK refused.
    #[error("rerun: {0}")]
    Rerun(String),
    /// A viewer did not take the recording in time (not running, or not reachable).
    #[error(
        "the viewer did not take the recording within {0:?} (is one running? `rerun` starts one; without a viewer, record to a file)"
    )]
    ViewerTimeout(std::time::Duration),
}

/// How long [`Recorder::finish`] waits for a viewer (spawned or connected) to take the rest of
/// the recording. Files are flushed without a limit.
pub const VIEWER_FLUSH_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);

pub(crate) fn rr<E: std::fmt::Display>(e: E) -> RecordError {
    RecordError::Rerun(e.to_string())
}

/// Ticks between two 3D frames at `rate_hz` of simulated time.
pub(crate) fn frames_every(rate_hz: f64, dt: f64) -> u64 {
    ((1.0 / rate_hz.max(1e-6)) / dt).round().max(1.0) as u64
}

fn phi(r: &AbiRow) -> f64 {
    let degree = r.degree.clamp(1, 3) as u8;
    in_units(r, invar_supervisor::phi::phi(degree, &r.y, r.gamma))
}

fn point(v: [f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

/// The first three entries of a frame vector as a point.
fn point3(v: &[f64]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

/// Records a simulation to Rerun.
pub struct Recorder {
    rec: RecordingStream,
    /// How long `finish` may wait for the sink.
    flush_timeout: std::time::Duration,
    every_3d: u64,
    series: series::SeriesBuffer,
    surfaces: geometry::Surfaces,
    obstacles: Option<obstacles::Obstacles>,
    phases: phases::Phases,
    tool_path: Vec<[f32; 3]>,
    reference_path: Vec<[f32; 3]>,
    ghost: Vec<(f64, [f32; 3])>,
    ghost_next: usize,
    links: Vec<String>,
    joints: Vec<String>,
    torque_limits: Vec<f64>,
    rows: usize,
    reference: bool,
    last_time: f64,
}

impl Recorder {
    /// Opens the sink and logs what does not change: the blueprint, the robot's visual shapes
    /// and the constraint surfaces. `rate_3d_hz` is the 3D frame rate in simulated time (60 by
    /// default in the CLI).
    pub fn new(sim: &Simulation, sink: &Sink, rate_3d_hz: f64) -> Result<Recorder, RecordError> {
        let builder = RecordingStreamBuilder::new("invar").recording_name(sim.name());
        let rec = match sink {
            Sink::File(path) => builder.save(path).map_err(rr)?,
            Sink::Spawn => builder.spawn().map_err(rr)?,
            Sink::Connect(None) => builder.connect_grpc().map_err(rr)?,
            Sink::Connect(Some(url)) => builder.connect_grpc_opts(url.clone()).map_err(rr)?,
        };
        let links: Vec<String> = sim
            .robot()
            .links
            .iter()
            .map(|l| format!("world/robot/{}", l.name))
            .collect();
        let reference = sim.supervises_reference();
        let names = sim.row_names();
        let mut paths: Vec<String> = names.iter().map(|n| format!("plots/y/{n}")).collect();
        if reference {
            paths.extend(names.iter().map(|n| format!("plots/y_reference/{n}")));
        }
        paths.extend(names.iter().map(|n| format!("plots/phi/{n}")));
        // The supervised system's inputs: Cartesian axes, or the joints.
        let axes: Vec<String> = if sim.frame().supervised == invar_abi::Supervised::Joints as u32 {
            sim.joint_names().to_vec()
        } else {
            ["x", "y", "z"].map(String::from).to_vec()
        };
        for prefix in ["u_nominal", "u_corrected"] {
            paths.extend(axes.iter().map(|a| format!("plots/{prefix}/{a}")));
        }
        paths.extend(sim.joint_names().iter().map(|j| format!("plots/tau/{j}")));
        paths.extend(["x", "y", "z"].map(|a| format!("plots/operator_force/{a}")));
        paths.extend(["active_constraints", "phi_max", "supervisor_us"].map(|s| format!("plots/{s}")));
        layout::Layout {
            reference,
            operator: sim.plugin_reports().iter().any(|p| p.kind == Kind::Operator.name()),
        }
        .send(&rec)?;
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(rr)?;
        // What the loop idealises, first in the events: every figure of the recording is of it.
        rec.set_duration_secs("sim_time", 0.0);
        rec.log(
            "events",
            &rerun::TextLog::new(format!("loop {}", sim.fidelity().label())).with_level(rerun::TextLogLevel::INFO),
        )
        .map_err(rr)?;
        shapes::log_robot(&rec, sim, &links)?;
        rec.log_static("world/tool_frame", &rerun::TransformAxes3D::new(0.05))
            .map_err(rr)?;
        let surfaces = geometry::Surfaces::log(&rec, sim)?;
        let obstacles = obstacles::Obstacles::log(&rec, sim)?;
        Ok(Recorder {
            rec,
            flush_timeout: match sink {
                Sink::File(_) => std::time::Duration::MAX,
                Sink::Spawn | Sink::Connect(_) => VIEWER_FLUSH_TIMEOUT,
            },
            every_3d: frames_every(rate_3d_hz, sim.dt()),
            series: series::SeriesBuffer::new(paths),
            surfaces,
            obstacles,
            phases: phases::Phases::new(names.to_vec()),
            tool_path: Vec::new(),
            reference_path: Vec::new(),
            ghost: Vec::new(),
            ghost_next: 0,
            links,
            joints: sim.joint_names().to_vec(),
            torque_limits: sim.torque_limits().to_vec(),
            rows: names.len(),
            reference,
            last_time: 0.0,
        })
    }

    /// Draws a ghost path beside the tool's: (time, position) samples, e.g. from
    /// [`ghost_samples`]. The whole path is logged now (static); the ghost's point moves with
    /// the 3D frames.
    pub fn set_ghost(&mut self, samples: Vec<(f64, [f32; 3])>) -> Result<(), RecordError> {
        let path: Vec<[f32; 3]> = samples.iter().map(|(_, p)| *p).collect();
        let strip = rerun::LineStrips3D::new([path])
            .with_colors([rerun::Color::from_unmultiplied_rgba(150, 150, 150, 160)])
            .with_radii([0.0015]);
        self.rec.log_static("world/paths/ghost", &strip).map_err(rr)?;
        self.ghost = samples;
        self.ghost_next = 0;
        Ok(())
    }

    /// Records the state after a tick (call after [`Simulation::step`]).
    pub fn tick(&mut self, sim: &Simulation) -> Result<(), RecordError> {
        let f = sim.frame();
        let t = f.time;
        self.last_time = t;
        let s = &mut self.series;
        s.start(t);
        let rows = &f.rows[..self.rows];
        let real = sim.real_rows().unwrap_or(rows);
        for r in real {
            s.push(in_units(r, r.y[0]));
        }
        if self.reference {
            for r in rows {
                s.push(in_units(r, r.y[0]));
            }
        }
        for r in rows {
            s.push(phi(r));
        }
        let m = f.inputs as usize;
        for v in f.u_nominal[..m].iter().chain(&f.u_corrected[..m]) {
            s.push(*v);
        }
        for v in &sim.torques()[..self.joints.len()] {
            s.push(*v);
        }
        for v in f.operator_force {
            s.push(v);
        }
        s.push(f.supervisor.binding.count_ones() as f64);
        s.push(f.supervisor.phi_max);
        s.push(sim.last_supervisor_us() as f64);
        let binding = f.supervisor.binding;
        self.phases.tick(&self.rec, t, binding, point(f.tool_position))?;

        if f.tick.is_multiple_of(self.every_3d) {
            self.frame_3d(sim)?;
        }
        if self.series.full() {
            self.series.flush(&self.rec)?;
        }
        Ok(())
    }

    /// One 3D frame: link poses, points, constraint colours.
    fn frame_3d(&mut self, sim: &Simulation) -> Result<(), RecordError> {
        let f = sim.frame();
        let rec = &self.rec;
        rec.set_duration_secs("sim_time", f.time);
        for (l, path) in self.links.iter().enumerate() {
            rec.log(path.as_str(), &shapes::transform(&sim.plant().link_pose(l)))
                .map_err(rr)?;
        }
        rec.log("world/tool_frame", &shapes::transform(&sim.plant().tool_pose()))
            .map_err(rr)?;
        let tool = point(f.tool_position);
        self.tool_path.push(tool);
        rec.log(
            "world/tool",
            &rerun::Points3D::new([tool])
                .with_radii([0.006])
                .with_colors([rerun::Color::from_rgb(20, 90, 220)]),
        )
        .map_err(rr)?;
        rec.log(
            "world/state",
            &rerun::Points3D::new([if f.supervised == invar_abi::Supervised::Joints as u32 {
                tool
            } else {
                point3(&f.state_position)
            }])
            .with_radii([0.004]),
        )
        .map_err(rr)?;
        if f.reference_position[..3] != [0.0; 3] && f.supervised != invar_abi::Supervised::Joints as u32 {
            let reference = point3(&f.reference_position);
            self.reference_path.push(reference);
            rec.log(
                "world/reference",
                &rerun::Points3D::new([reference])
                    .with_radii([0.005])
                    .with_colors([rerun::Color::from_rgb(30, 170, 60)]),
            )
            .map_err(rr)?;
        }
        while self.ghost_next < self.ghost.len() && self.ghost[self.ghost_next].0 <= f.time + 1e-12 {
            let (_, p) = self.ghost[self.ghost_next];
            rec.log(
                "world/ghost",
                &rerun::Points3D::new([p])
                    .with_radii([0.005])
                    .with_colors([rerun::Color::from_unmultiplied_rgba(150, 150, 150, 200)]),
            )
            .map_err(rr)?;
            self.ghost_next += 1;
        }
        if let Some(o) = &self.obstacles {
            o.frame(rec, sim)?;
        }
        self.surfaces.update(rec, f.supervisor.binding)
    }

    /// Sends what is buffered, logs the whole tool and reference paths (static, as in the
    /// paper's Fig. 3), the phase markers and the torque limits, and closes the recording;
    /// waits at most [`VIEWER_FLUSH_TIMEOUT`] for a viewer to take it.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.series.flush(&self.rec)?;
        let rec = &self.rec;
        let strip = rerun::LineStrips3D::new([self.tool_path.clone()])
            .with_colors([rerun::Color::from_rgb(20, 90, 220)])
            .with_radii([0.0015]);
        rec.log_static("world/paths/tool", &strip).map_err(rr)?;
        if !self.reference_path.is_empty() {
            let strip = rerun::LineStrips3D::new([self.reference_path.clone()])
                .with_colors([rerun::Color::from_rgb(30, 170, 60)])
                .with_radii([0.001]);
            rec.log_static("world/paths/reference", &strip).map_err(rr)?;
        }
        self.phases.finish(rec)?;
        let time = rerun::TimeColumn::new_duration_secs("sim_time", [0.0, self.last_time]);
        for (j, limit) in self.joints.iter().zip(&self.torque_limits) {
            for (side, v) in [("upper", *limit), ("lower", -*limit)] {
                let columns = rerun::Scalars::new([v, v]).columns_of_unit_batches().map_err(rr)?;
                rec.send_columns(format!("plots/tau_limits/{j}/{side}"), [time.clone()], columns)
                    .map_err(rr)?;
            }
        }
        match rec.flush_with_timeout(self.flush_timeout) {
            Ok(()) => Ok(()),
            Err(rerun::sink::SinkFlushError::Timeout) => {
                // Dropping the stream would wait for the viewer forever (its threads join the
                // blocked sender): abandon it; its threads end with the process.
                let timeout = self.flush_timeout;
                std::mem::forget(self);
                Err(RecordError::ViewerTimeout(timeout))
            }
            Err(e) => Err(rr(e)),
        }
    }
}
