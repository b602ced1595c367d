//! Recording Invar runs to Rerun (`rerun` 0.36.3): a `.rrd` file, a spawned viewer, or a running
//! viewer over gRPC.
//!
//! A [`Recorder`] observes a [`Simulation`] after each tick; it never runs inside the control
//! phase. Time series are kept in buffers reserved at start and sent in columns
//! (`send_columns`) every [`FLUSH_TICKS`] ticks; the 3D scene (link poses, tool, reference) is
//! logged at a configurable rate of simulated time. Everything is on the timeline `sim_time`.
//!
//! Entity paths:
//! - `world/robot/<link>` — link poses; `.../visual_<k>` — the URDF's visual shapes (static).
//! - `world/tool`, `world/reference`, `world/state` — points; `world/paths/*` — the whole paths, logged once at the end.
//! - `plots/y/<plugin>/<row>` — every constraint output yᵢ as the supervisor saw it (on the
//!   reference coordinates in Fig. 6 scenes); position rows as yᵢ/‖∇hᵢ‖ (m).
//! - `plots/u_nominal/{x,y,z}`, `plots/u_corrected/{x,y,z}`, `plots/tau/<joint>`,
//!   `plots/operator_force/{x,y,z}`, `plots/active_constraints`, `plots/phi_max`.

use invar_host::Simulation;
use invar_robot::Geometry;
use rerun::{RecordingStream, RecordingStreamBuilder};
use std::path::PathBuf;

/// Ticks between two column sends of the time series.
pub const FLUSH_TICKS: usize = 10_000;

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
}

fn rr<E: std::fmt::Display>(e: E) -> RecordError {
    RecordError::Rerun(e.to_string())
}

/// A pose as a Rerun transform.
fn transform(p: &nalgebra::Isometry3<f64>) -> rerun::Transform3D {
    let (t, q) = (p.translation.vector, p.rotation);
    rerun::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

/// One buffered scalar time series.
struct Series {
    path: String,
    values: Vec<f64>,
}

/// Records a simulation to Rerun.
pub struct Recorder {
    rec: RecordingStream,
    every_3d: u64,
    times: Vec<f64>,
    series: Vec<Series>,
    tool_path: Vec<[f32; 3]>,
    reference_path: Vec<[f32; 3]>,
    links: Vec<String>,
    rows: usize,
    dof: usize,
}

impl Recorder {
    /// Opens the sink and logs what does not change: the robot's visual shapes.
    /// `rate_3d_hz` is the 3D frame rate in simulated time (60 by default in the CLI).
    pub fn new(sim: &Simulation, sink: &Sink, rate_3d_hz: f64) -> Result<Recorder, RecordError> {
        let builder = RecordingStreamBuilder::new("invar").recording_name(sim.name());
        let rec = match sink {
            Sink::File(path) => builder.save(path).map_err(rr)?,
            Sink::Spawn => builder.spawn().map_err(rr)?,
            Sink::Connect(None) => builder.connect_grpc().map_err(rr)?,
            Sink::Connect(Some(url)) => builder.connect_grpc_opts(url.clone()).map_err(rr)?,
        };
        let every_3d = ((1.0 / rate_3d_hz.max(1e-6)) / sim.dt()).round().max(1.0) as u64;
        let links: Vec<String> = sim
            .robot()
            .links
            .iter()
            .map(|l| format!("world/robot/{}", l.name))
            .collect();
        let mut series = Vec::new();
        for name in sim.row_names() {
            series.push(format!("plots/y/{name}"));
        }
        for axis in ["x", "y", "z"] {
            series.push(format!("plots/u_nominal/{axis}"));
        }
        for axis in ["x", "y", "z"] {
            series.push(format!("plots/u_corrected/{axis}"));
        }
        for j in sim.joint_names() {
            series.push(format!("plots/tau/{j}"));
        }
        for axis in ["x", "y", "z"] {
            series.push(format!("plots/operator_force/{axis}"));
        }
        series.push("plots/active_constraints".into());
        series.push("plots/phi_max".into());
        let capacity = FLUSH_TICKS;
        let recorder = Recorder {
            rec,
            every_3d,
            times: Vec::with_capacity(capacity),
            series: series
                .into_iter()
                .map(|path| Series {
                    path,
                    values: Vec::with_capacity(capacity),
                })
                .collect(),
            tool_path: Vec::new(),
            reference_path: Vec::new(),
            links,
            rows: sim.row_names().len(),
            dof: sim.joint_names().len(),
        };
        recorder.log_robot_shapes(sim)?;
        Ok(recorder)
    }

    fn log_robot_shapes(&self, sim: &Simulation) -> Result<(), RecordError> {
        for (l, link) in sim.robot().links.iter().enumerate() {
            for (k, shape) in link.visuals.iter().enumerate() {
                let path = format!("{}/visual_{k}", self.links[l]);
                self.rec
                    .log_static(path.clone(), &transform(&shape.origin))
                    .map_err(rr)?;
                let color = shape.color.map_or(rerun::Color::from_rgb(160, 160, 170), |c| {
                    rerun::Color::from_unmultiplied_rgba(
                        (c[0] * 255.0) as u8,
                        (c[1] * 255.0) as u8,
                        (c[2] * 255.0) as u8,
                        (c[3] * 255.0) as u8,
                    )
                });
                match &shape.geometry {
                    Geometry::Box { size } => {
                        let half = [size.x as f32 / 2.0, size.y as f32 / 2.0, size.z as f32 / 2.0];
                        self.rec
                            .log_static(
                                path,
                                &rerun::Boxes3D::from_half_sizes([half])
                                    .with_colors([color])
                                    .with_fill_mode(rerun::FillMode::Solid),
                            )
                            .map_err(rr)?;
                    }
                    Geometry::Sphere { radius } => {
                        self.rec
                            .log_static(
                                path,
                                &rerun::Ellipsoids3D::from_radii([*radius as f32])
                                    .with_colors([color])
                                    .with_fill_mode(rerun::FillMode::Solid),
                            )
                            .map_err(rr)?;
                    }
                    Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
                        self.rec
                            .log_static(
                                path,
                                &rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                                    .with_colors([color])
                                    .with_fill_mode(rerun::FillMode::Solid),
                            )
                            .map_err(rr)?;
                    }
                    Geometry::Mesh { path: file, .. } => {
                        self.rec
                            .log_static(path, &rerun::Asset3D::from_file_path(file).map_err(rr)?)
                            .map_err(rr)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// Records the state after a tick (call after [`Simulation::step`]).
    pub fn tick(&mut self, sim: &Simulation) -> Result<(), RecordError> {
        let f = sim.frame();
        let t = f.time;
        self.times.push(t);
        let mut k = 0;
        let mut push = |v: f64| {
            self.series[k].values.push(v);
            k += 1;
        };
        for i in 0..self.rows {
            let r = &f.rows[i];
            let n = (r.a[0] * r.a[0] + r.a[1] * r.a[1] + r.a[2] * r.a[2]).sqrt();
            push(if r.has_hessian == 1 && n > 0.0 {
                r.y[0] / n
            } else {
                r.y[0]
            });
        }
        for v in f.u_nominal {
            push(v);
        }
        for v in f.u_corrected {
            push(v);
        }
        for v in &sim.torques()[..self.dof] {
            push(*v);
        }
        for v in f.operator_force {
            push(v);
        }
        push(f.supervisor.binding.count_ones() as f64);
        push(f.supervisor.phi_max);

        if f.tick.is_multiple_of(self.every_3d) {
            self.rec.set_duration_secs("sim_time", t);
            for (l, path) in self.links.iter().enumerate() {
                self.rec
                    .log(path.as_str(), &transform(&sim.plant().link_pose(l)))
                    .map_err(rr)?;
            }
            let point = |v: [f64; 3]| [v[0] as f32, v[1] as f32, v[2] as f32];
            self.tool_path.push(point(f.tool_position));
            self.rec
                .log(
                    "world/tool",
                    &rerun::Points3D::new([point(f.tool_position)]).with_radii([0.006]),
                )
                .map_err(rr)?;
            self.rec
                .log(
                    "world/state",
                    &rerun::Points3D::new([point(f.state_position)]).with_radii([0.004]),
                )
                .map_err(rr)?;
            if f.reference_position != [0.0; 3] {
                self.reference_path.push(point(f.reference_position));
                self.rec
                    .log(
                        "world/reference",
                        &rerun::Points3D::new([point(f.reference_position)]).with_radii([0.005]),
                    )
                    .map_err(rr)?;
            }
        }
        if self.times.len() == FLUSH_TICKS {
            self.flush()?;
        }
        Ok(())
    }

    /// Sends the buffered time series as columns.
    fn flush(&mut self) -> Result<(), RecordError> {
        if self.times.is_empty() {
            return Ok(());
        }
        let time = rerun::TimeColumn::new_duration_secs("sim_time", self.times.iter().copied());
        for s in &mut self.series {
            let columns = rerun::Scalars::new(s.values.iter().copied())
                .columns_of_unit_batches()
                .map_err(rr)?;
            self.rec
                .send_columns(s.path.as_str(), [time.clone()], columns)
                .map_err(rr)?;
            s.values.clear();
        }
        self.times.clear();
        Ok(())
    }

    /// Sends what is buffered, logs the whole tool and reference paths (static, as in the
    /// paper's Fig. 3), and closes the recording.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.flush()?;
        self.rec
            .log_static("world/paths/tool", &rerun::LineStrips3D::new([self.tool_path.clone()]))
            .map_err(rr)?;
        if !self.reference_path.is_empty() {
            self.rec
                .log_static(
                    "world/paths/reference",
                    &rerun::LineStrips3D::new([self.reference_path.clone()]),
                )
                .map_err(rr)?;
        }
        self.rec.flush_blocking().map_err(rr)?;
        Ok(())
    }
}
