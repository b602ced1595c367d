//! The run report: what a headless run measured, as a typed struct and as JSON.

use serde::Serialize;

/// [`ConstraintReport::measured_on`]'s values.
pub(crate) const TRUE_STATE: &str = "true state";
pub(crate) const SENSED: &str = "sensed";
pub(crate) const UNMEASURED: &str = "unmeasured";

/// Percentiles of a duration series (µs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Percentiles {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Maximum.
    pub max: f64,
}

impl Percentiles {
    /// From raw samples (sorted in place).
    pub fn of(samples: &mut [f32]) -> Percentiles {
        if samples.is_empty() {
            return Percentiles::default();
        }
        samples.sort_by(|a, b| a.total_cmp(b));
        let at = |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize] as f64;
        Percentiles {
            p50: at(0.5),
            p99: at(0.99),
            max: at(1.0),
        }
    }
}

/// A loaded plugin.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PluginReport {
    /// Scene entry name.
    pub name: String,
    /// Kind.
    pub kind: String,
    /// The library file.
    pub path: String,
}

/// One constraint row over the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintReport {
    /// `plugin/row`.
    pub name: String,
    /// max yᵢ on the robot's real coordinates and true state, at and (with plant substeps)
    /// between samples; position rows as a distance in metres (y × the row's scale).
    pub max_y: f64,
    /// The same between samples only (`[plant] substeps` > 1).
    pub max_y_between_samples: Option<f64>,
    /// max yᵢ on the reference coordinates, when the supervised system is a reference.
    pub max_y_reference: Option<f64>,
    /// What its y measures: `m`, `rad` or `other` (the figure it counts in).
    pub unit: String,
    /// Where its figure comes from: `true state` (the tick's rows where sensing is exact and
    /// the plant steps once, else the set's `evaluate` after every plant step), `sensed` (the
    /// set offers no `evaluate`: the tick's own rows) or `unmeasured` (see
    /// [`Report::unmeasured`]).
    pub measured_on: String,
    /// The set's declared scale ÷ the host's first-order 1/‖∇h‖ (`measure/scale.rs`), when they
    /// disagreed beyond a factor of 10 at a violation: the figure is then the host's distance.
    pub scale_disagreement: Option<f64>,
    /// Ticks in which the row bound the supervisor's solution.
    pub active_ticks: u64,
    /// Number of separate spans of binding.
    pub activations: u64,
}

/// What a scene's loop idealises and what it models: the figures of an idealised loop are not
/// comparable with hardware.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fidelity {
    /// `true` if any idealisation below is present.
    pub idealised: bool,
    /// The idealisations, e.g. "exact model", "plant stepped once per tick".
    pub idealisations: Vec<String>,
    /// What the loop models of a real one, e.g. "encoders (200000 counts/rev)".
    pub modelled: Vec<String>,
}

impl Fidelity {
    /// One line: `idealised: a, b (models: c)` or `realistic: c`.
    pub fn label(&self) -> String {
        if self.idealised {
            let mut s = format!("idealised: {}", self.idealisations.join(", "));
            if !self.modelled.is_empty() {
                s += &format!(" (models: {})", self.modelled.join(", "));
            }
            s
        } else {
            format!("realistic: {}", self.modelled.join(", "))
        }
    }
}

/// A constraint set whose rows are not measured from some tick on: its figures end there.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unmeasured {
    /// Scene entry name.
    pub set: String,
    /// The first tick not measured.
    pub since_tick: u64,
    /// Why (an `evaluate` that failed or gave a non-finite value, or a faulted set without
    /// `evaluate`).
    pub reason: String,
}

/// One joint against its URDF limits, measured by the host on the plant's true state after
/// every plant step (no plugin involved).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointLimitReport {
    /// The URDF joint.
    pub joint: String,
    /// `rad` (revolute, continuous) or `m` (prismatic).
    pub unit: String,
    /// The largest excess beyond [lower, upper] over the run (negative: the smallest margin
    /// left); absent for a joint without position limits (continuous).
    pub max_position_excess: Option<f64>,
    /// When it was reached (s).
    pub position_at_s: f64,
    /// The largest |q̇| ÷ the URDF speed limit (0 where the URDF gives none).
    pub max_speed_fraction: f64,
    /// When it was reached (s).
    pub speed_at_s: f64,
}

/// A plugin fault.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fault {
    /// Tick of the fault.
    pub tick: u64,
    /// Scene entry name.
    pub plugin: String,
    /// What happened and what the host did.
    pub message: String,
}

/// Work of the corrective input u_cor − u_nom on the supervised reference (reference mode):
/// m (u_cor − u_nom) · Δx_d summed over ticks. Passivity: net ≤ 0, positive part small.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CorrectiveWork {
    /// Net work (J).
    pub net_j: f64,
    /// Sum of the ticks with positive work (J).
    pub positive_j: f64,
}

/// One published figure beside the run's value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperComparison {
    /// What is compared.
    pub quantity: String,
    /// The published value.
    pub paper: f64,
    /// This run's value.
    pub ours: f64,
}

/// Pacing statistics of a `--realtime` run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RealtimeReport {
    /// Ticks that started after their deadline.
    pub deadline_misses: u64,
    /// Lateness of tick starts against the schedule (µs).
    pub jitter_us: Percentiles,
    /// Tick starts by lateness: how many were at most `le_us` late, for bounds from 1 µs to
    /// 10 ms (cumulative; the rest of `ticks` were later than 10 ms).
    pub lateness_histogram: Vec<LatenessBin>,
    /// What the system granted the loop (memory locking, CPU, priority, timer slack).
    pub granted: Granted,
}

/// What the system granted the paced loop (the report's `realtime.granted`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Granted {
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)` succeeded: no page faults from swapping.
    pub memory_locked: bool,
    /// The CPU the loop thread was pinned to.
    pub cpu: Option<usize>,
    /// The `SCHED_FIFO` priority granted to the loop thread.
    pub fifo_priority: Option<i32>,
    /// The timer slack set for the loop thread (ns; Linux' default is 50 000).
    pub timer_slack_ns: Option<u64>,
    /// Why a request was refused, one line each (e.g. `SCHED_FIFO: Operation not permitted`).
    pub refused: Vec<String>,
}

/// One bound of [`RealtimeReport::lateness_histogram`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LatenessBin {
    /// The bound (µs).
    pub le_us: f64,
    /// Tick starts at most this late.
    pub count: u64,
}

/// The report of a run (the `--report` JSON; the schema is documented in docs/report.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The `--set` overrides the scene ran with (`--set PATH=VALUE`), in order.
    pub overrides: Vec<String>,
    /// Scene name.
    pub scene: String,
    /// Tick length (s).
    pub dt_s: f64,
    /// Ticks run.
    pub ticks: u64,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall-clock time of the tick loop (s).
    pub wall_time_s: f64,
    /// sim_time / wall_time.
    pub realtime_factor: f64,
    /// Whole-tick time (sense to plant step), µs.
    pub tick_us: Percentiles,
    /// Supervisor plugin call time, µs.
    pub supervisor_us: Percentiles,
    /// Plugins in tick order.
    pub plugins: Vec<PluginReport>,
    /// Every constraint row.
    pub constraints: Vec<ConstraintReport>,
    /// The run's violation in metres, on the plant's true state at every plant step: the
    /// largest of the metre rows' `max_y`, the obstacle penetration ([`Report::min_clearance_m`]
    /// below 0), the links' own ([`Report::min_self_distance_m`] below 0) and a prismatic
    /// joint's excess beyond its URDF limits (0 if none).
    pub max_violation_m: f64,
    /// The metre rows' part of it (max(0, their `max_y`)).
    pub max_violation_rows_m: f64,
    /// The same at the sampling instants only.
    pub max_violation_at_samples_m: f64,
    /// The same between samples only (`[plant] substeps` > 1; else absent).
    pub max_violation_between_samples_m: Option<f64>,
    /// The run's violation in radians: the largest of the radian rows' `max_y` (joint
    /// positions, axes against cones) and a revolute joint's excess beyond its URDF limits
    /// (0 if none).
    pub max_violation_rad: f64,
    /// The radian rows' part of it.
    pub max_violation_rows_rad: f64,
    /// max(0, the `max_y` of rows in other units: velocity limits, rows that declare no
    /// distance), each in its own unit: never dropped, never mixed into the two above.
    pub max_violation_other: f64,
    /// Sets whose rows were not measured from some tick on (their figures stop there).
    pub unmeasured: Vec<Unmeasured>,
    /// Rows counted on the sensed state, not the true state (their set has no `evaluate`
    /// while the loop senses through encoders, estimates, prediction or substeps).
    pub sensed_rows: Vec<String>,
    /// Every chain joint against its URDF limits, measured by the host.
    pub joint_limits: Vec<JointLimitReport>,
    /// The largest revolute joint's excess beyond its URDF position limits (rad, ≥ 0).
    pub max_joint_excess_rad: f64,
    /// The largest prismatic joint's excess (m, ≥ 0).
    pub max_joint_excess_m: f64,
    /// The largest |q̇| ÷ URDF speed limit of any joint.
    pub max_joint_speed_fraction: f64,
    /// With `[[obstacles]]`: the smallest body–obstacle distance over the run (negative:
    /// penetration), on the plant's true poses (`clearance`).
    pub min_clearance_m: Option<f64>,
    /// With `[self_collision]`: the smallest distance between two of the arm's links over the
    /// run (negative: they pass through each other; the plant has no self-contacts), on the
    /// plant's true poses (`self_clearance`).
    pub min_self_distance_m: Option<f64>,
    /// What the loop idealises (or models): the label of every figure in this report.
    pub fidelity: Fidelity,
    /// RMS distance of the tool from the reference (when a reference plugin runs).
    pub tracking_rmse_m: Option<f64>,
    /// Ticks in which the supervisor's problem was infeasible.
    pub infeasible_ticks: u64,
    /// Ticks whose supervisor said its answer was knowingly short of the rows (a sampled
    /// supervisor's refinement passes ran out with some predicted Φ(x⁺) > 0).
    pub unsettled_ticks: u64,
    /// Ticks in which resolved acceleration control saturated a joint.
    pub saturated_ticks: u64,
    /// The corrected input's largest change per second, max over ticks and entries of
    /// |Δu_corrected|/dt (m/s³ or rad/s³: a jerk): what a real arm's interface limits.
    pub max_input_rate: f64,
    /// The applied torques' largest change per second, max over ticks and joints of |Δτ|/dt
    /// (N·m/s; N/s for a prismatic joint).
    pub max_torque_rate: f64,
    /// Ticks near a kinematic singularity (damped least squares used).
    pub singular_ticks: u64,
    /// Largest number of rows binding at once.
    pub max_active_constraints: u32,
    /// Plugin faults.
    pub faults: Vec<Fault>,
    /// Whether any fault happened.
    pub faulted: bool,
    /// RMS distance between the tool and the supervised reference x_d (reference mode): the
    /// inner position loop's error.
    pub inner_loop_rmse_m: Option<f64>,
    /// The scene's `[paper]` figures beside this run's.
    pub paper: Vec<PaperComparison>,
    /// Where the paper's figures come from.
    pub paper_source: Option<String>,
    /// Corrective work on the reference, for `supervised = "reference"` scenes.
    pub corrective_work: Option<CorrectiveWork>,
    /// Pacing, for `--realtime` runs.
    pub realtime: Option<RealtimeReport>,
    /// The session with an external plant (`[plant] kind = "external"`); `None` for rapier in
    /// the host's process.
    pub plant: Option<ExternalPlantReport>,
    /// With `[[obstacles]]`: per chain body (named by its first link with collision shapes)
    /// and obstacle, the minimum distance over the run, measured on the plant's true poses
    /// after every plant step (parry3d; negative when they penetrated).
    pub clearance: Vec<ClearanceReport>,
    /// With `[self_collision]`: per pair of the arm's links it checks, the minimum distance
    /// over the run, measured as `clearance` is.
    pub self_clearance: Vec<SelfClearanceReport>,
    /// Plant steps that ended with a link touching or penetrating an obstacle (rapier's
    /// contacts).
    pub contact_steps: u64,
    /// The deepest link–obstacle penetration rapier reported (m), if any contact.
    pub max_penetration_m: Option<f64>,
}

/// A run's session with an external plant: what arrived, what did not, how long a round
/// took. `round_trip_us` and `waits` are timings; the rest holds for any run of the session.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExternalPlantReport {
    /// The plant's address (`unix:…`, `udp:…`).
    pub address: String,
    /// What the host sent it: `torque`, `position` or `velocity` (the last two integrated
    /// from the torques through the model over one tick).
    pub command: String,
    /// What its states carry besides q (`velocity`, `effort`, `force`, `poses`); poses it does
    /// not send are the URDF's at its q.
    pub carries: Vec<String>,
    /// States received, the first included.
    pub states: u64,
    /// States the plant sent that never arrived (its sequence numbers jumped).
    pub missed_states: u64,
    /// Deadlines (`deadline_ms`) that passed while the host waited for a state.
    pub waits: u64,
    /// States older than the last one received, dropped.
    pub stale_states: u64,
    /// The deadline on each state (ms).
    pub deadline_ms: f64,
    /// From sending a command to receiving the next state (µs).
    pub round_trip_us: Percentiles,
    /// From a state received to the command answering it sent: the host's own part of a
    /// tick (µs).
    pub response_us: Percentiles,
    /// The largest difference between the plant's first joint positions and the scene's
    /// `initial_q` (rad or m); the run starts where the plant is.
    pub start_offset: f64,
    /// Position or velocity commands with some joint held at the URDF's speed limit or
    /// position range before they were sent.
    pub clamped_commands: u64,
    /// The tick from which the host braked for missed states, if it did.
    pub braked_from_tick: Option<u64>,
    /// Why the session ended before the run's duration, if it did.
    pub ended: Option<String>,
}

/// One robot body against one obstacle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClearanceReport {
    /// The body's first link with collision shapes.
    pub link: String,
    /// The obstacle's name.
    pub obstacle: String,
    /// The minimum signed distance over the run (m).
    pub min_distance_m: f64,
    /// When it was reached (s).
    pub at_s: f64,
}

/// Two of the arm's links against each other.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelfClearanceReport {
    /// The links, the one nearer the base first.
    pub links: [String; 2],
    /// The minimum signed distance over the run (m).
    pub min_distance_m: f64,
    /// When it was reached (s).
    pub at_s: f64,
}

impl Report {
    /// The report as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("reports serialise")
    }

    /// The safety figures, every one the host measured, on one or two lines: violations in
    /// metres (rows, obstacle penetration, prismatic joints) and radians (rows, revolute
    /// joints), rows in other units, the URDF joint limits, the obstacle clearance, what is
    /// sensed or unmeasured, the faults.
    pub fn headline(&self) -> String {
        let mut s = format!(
            "max violation {:.3e} m and {:.3e} rad",
            self.max_violation_m, self.max_violation_rad
        );
        let sensed = !self.sensed_rows.is_empty() || !self.unmeasured.is_empty();
        s += if sensed {
            " (true state, except as marked"
        } else {
            " (true state"
        };
        match self.max_violation_between_samples_m {
            Some(b) => {
                s += &format!(
                    "; rows at samples {:.3e} m, between {b:.3e} m)",
                    self.max_violation_at_samples_m
                )
            }
            None => s += ")",
        }
        if self.max_violation_other > 0.0 {
            s += &format!(", rows in other units {:.3e}", self.max_violation_other);
        }
        s += &format!("; URDF joint limits exceeded by {:.3e} rad", self.max_joint_excess_rad);
        if self.joint_limits.iter().any(|j| j.unit == "m") {
            s += &format!(" and {:.3e} m", self.max_joint_excess_m);
        }
        s += &format!(", speed up to {:.2} of its limit", self.max_joint_speed_fraction);
        if let Some(c) = self.min_clearance_m {
            s += &format!(
                "; obstacle clearance {c:.3e} m{}",
                if c < 0.0 { " (penetrating)" } else { "" }
            );
        }
        if let Some(c) = self.min_self_distance_m {
            s += &format!(
                "; self-distance {c:.3e} m{}",
                if c < 0.0 { " (links through each other)" } else { "" }
            );
        }
        s += "\n";
        let mut marks = Vec::new();
        if !self.sensed_rows.is_empty() {
            marks.push(format!(
                "on the sensed state (no evaluate): {}",
                self.sensed_rows.join(", ")
            ));
        }
        for u in &self.unmeasured {
            marks.push(format!(
                "{} unmeasured since tick {} ({})",
                u.set, u.since_tick, u.reason
            ));
        }
        for c in self.constraints.iter().filter(|c| c.scale_disagreement.is_some()) {
            marks.push(format!(
                "{}: declared scale {:.1e} × the host's first-order distance; the host's is counted",
                c.name,
                c.scale_disagreement.unwrap_or(1.0)
            ));
        }
        if !self.faults.is_empty() {
            marks.push(format!("{} fault(s), listed below", self.faults.len()));
        }
        if !marks.is_empty() {
            s += &format!("  marked: {}\n", marks.join("; "));
        }
        s
    }

    /// A one-screen summary.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "scene {}: {} ticks of {} ms, {:.3} s simulated in {:.3} s (realtime ×{:.1})\n",
            self.scene,
            self.ticks,
            self.dt_s * 1e3,
            self.sim_time_s,
            self.wall_time_s,
            self.realtime_factor
        );
        s += &format!(
            "tick p50 {:.2} µs, p99 {:.2} µs, max {:.1} µs; supervisor p50 {:.2} µs, p99 {:.2} µs\n",
            self.tick_us.p50, self.tick_us.p99, self.tick_us.max, self.supervisor_us.p50, self.supervisor_us.p99
        );
        if let Some(p) = &self.plant {
            s += &format!(
                "plant: external at {}, {} states ({} missed, {} deadlines of {} ms passed); round trip p50 {:.1} µs, \
                 p99 {:.1} µs (in the tick's time); the host's response p50 {:.1} µs, p99 {:.1} µs\n",
                p.address,
                p.states,
                p.missed_states,
                p.waits,
                p.deadline_ms,
                p.round_trip_us.p50,
                p.round_trip_us.p99,
                p.response_us.p50,
                p.response_us.p99
            );
        }
        if !self.overrides.is_empty() {
            s += &format!("overrides: {}\n", self.overrides.join(", "));
        }
        s += &format!("loop {}\n", self.fidelity.label());
        s += &self.headline();
        if let Some(t) = self.tracking_rmse_m {
            s += &format!("tracking RMSE {t:.3e} m, ");
        }
        s += &format!(
            "up to {} constraints active, {} infeasible, {} unsettled, {} saturated, {} singular ticks\n",
            self.max_active_constraints,
            self.infeasible_ticks,
            self.unsettled_ticks,
            self.saturated_ticks,
            self.singular_ticks
        );
        if !self.constraints.is_empty() {
            s += &format!(
                "  {:<32} {:>12} {:>12} {:>5} {:>9} {:>6}\n",
                "constraint", "max_y", "max_y_ref", "unit", "active", "spans"
            );
            for c in &self.constraints {
                let r = c.max_y_reference.map_or("-".to_string(), |v| format!("{v:.3e}"));
                s += &format!(
                    "  {:<32} {:>12.3e} {:>12} {:>5} {:>9} {:>6}\n",
                    c.name, c.max_y, r, c.unit, c.active_ticks, c.activations
                );
            }
        }
        if !self.paper.is_empty() {
            s += &format!(
                "  {:<44} {:>12} {:>12}\n",
                format!(
                    "vs the paper ({}, hardware)",
                    self.paper_source.as_deref().unwrap_or("published")
                ),
                "paper",
                "ours"
            );
            for c in &self.paper {
                s += &format!("  {:<44} {:>12.3e} {:>12.3e}\n", c.quantity, c.paper, c.ours);
            }
            if self.fidelity.idealised {
                s += "  (ours from an idealised loop: not like for like with the hardware)\n";
            }
        }
        if !self.clearance.is_empty() {
            let worst = self
                .clearance
                .iter()
                .min_by(|a, b| a.min_distance_m.total_cmp(&b.min_distance_m))
                .expect("not empty");
            s += &format!(
                "closest to an obstacle {:.3e} m ({} to {} at {:.3} s, true poses); {} contact steps",
                worst.min_distance_m, worst.link, worst.obstacle, worst.at_s, self.contact_steps
            );
            if let Some(p) = self.max_penetration_m {
                s += &format!(", deepest penetration {p:.3e} m");
            }
            s += "\n";
        }
        if let Some(w) = self.corrective_work {
            s += &format!(
                "corrective work on the reference: net {:.3e} J, positive part {:.3e} J\n",
                w.net_j, w.positive_j
            );
        }
        for f in &self.faults {
            s += &format!("FAULT at tick {}: {}: {}\n", f.tick, f.plugin, f.message);
        }
        s
    }
}
