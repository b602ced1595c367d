//! Scene values checked at load, each refusal located at its value (file:line:column): ranges,
//! finiteness, integer bounds, and dt against duration and the tick budget.

use crate::error::{HostError, Location};
use crate::scene::{PlantKind, Scene, SceneFile};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// Most ticks a run may take (about 5.8 days at 2 kHz): beyond it `duration / dt` is a typo.
pub const MAX_TICKS: u64 = 1_000_000_000;

/// Longest tick (s).
pub const MAX_DT: f64 = 1.0;

/// Largest value of any `[limits]` entry.
pub const MAX_LIMIT: f64 = 1e12;

/// Most rapier solver iterations per step.
pub const MAX_SOLVER_ITERATIONS: usize = 64;

/// Most plant steps per control tick (`[plant] substeps`).
pub const MAX_SUBSTEPS: u32 = 1000;

/// Longest actuation delay (`[control] delay_ticks`).
pub const MAX_DELAY_TICKS: u32 = 64;

/// The byte offset of the value at `path` (table keys; array indices as numbers) in a parsed
/// document, if it is written there.
fn offset_in(doc: &Spanned<DeTable<'_>>, path: &[&str]) -> Option<usize> {
    let mut value: Option<&Spanned<DeValue<'_>>> = None;
    let mut table = doc.get_ref();
    for (i, key) in path.iter().enumerate() {
        let v = match value.map(|v| v.get_ref()) {
            Some(DeValue::Array(a)) => a.get(key.parse::<usize>().ok()?)?,
            Some(DeValue::Table(t)) => {
                table = t;
                table.iter().find(|(k, _)| k.get_ref() == key)?.1
            }
            Some(_) => return None,
            None if i == 0 => table.iter().find(|(k, _)| k.get_ref() == key)?.1,
            None => return None,
        };
        value = Some(v);
    }
    value.map(|v| v.span().start)
}

/// Checks a scene's values, locating each refusal.
struct Checker<'a> {
    scene: &'a Scene,
    doc: Option<Spanned<DeTable<'a>>>,
}

impl Checker<'_> {
    fn at(&self, path: &[&str]) -> Location {
        self.scene.location_in(self.doc.as_ref(), path)
    }

    /// `ok(v)` or an error at `path` saying what was expected.
    fn value(&self, path: &[&str], v: f64, ok: impl Fn(f64) -> bool, expected: &str) -> Result<(), HostError> {
        if ok(v) {
            return Ok(());
        }
        Err(HostError::Scene {
            at: self.at(path),
            message: format!("{} = {v} is out of range: expected {expected}", path.join(".")),
        })
    }

    /// An integer `n` (at `path`) in [lo, hi].
    fn integer(&self, path: &[&str], n: u64, lo: u64, hi: u64) -> Result<(), HostError> {
        let expected = format!("an integer in [{lo}, {hi}]");
        self.value(path, n as f64, within(lo as f64, hi as f64), &expected)
    }

    /// Every entry of `v` (at `path`), as [`Checker::value`].
    fn values(&self, path: &[&str], v: &[f64], ok: impl Fn(f64) -> bool, expected: &str) -> Result<(), HostError> {
        for (i, x) in v.iter().enumerate() {
            let index = i.to_string();
            let mut p = path.to_vec();
            p.push(&index);
            self.value(&p, *x, &ok, expected)?;
        }
        Ok(())
    }
}

fn within(lo: f64, hi: f64) -> impl Fn(f64) -> bool {
    move |v| v >= lo && v <= hi
}

fn above(lo: f64, hi: f64) -> impl Fn(f64) -> bool {
    move |v| v > lo && v <= hi
}

impl Scene {
    /// Where the value at `path` (table keys; array indices as numbers, e.g.
    /// `["plant", "friction", "1"]`) is written; the file alone if it is not.
    pub fn locate(&self, path: &[&str]) -> Location {
        self.location_in(DeTable::parse(&self.text).ok().as_ref(), path)
    }

    /// [`Scene::locate`] in an already parsed document of this scene's text.
    fn location_in(&self, doc: Option<&Spanned<DeTable<'_>>>, path: &[&str]) -> Location {
        doc.and_then(|d| offset_in(d, path))
            .map_or_else(|| Location::file(&self.path), |o| self.location(o))
    }

    /// Every value in range, located at its line and column; dt consistent with the duration.
    pub(crate) fn check_values(&self) -> Result<(), HostError> {
        let c = Checker {
            scene: self,
            doc: DeTable::parse(&self.text).ok(),
        };
        let f = &self.file;
        check_top(&c, f)?;
        check_chain(&c, f)?;
        check_plant(&c, f)?;
        check_model(&c, f)?;
        check_sensors(&c, f)?;
        check_control(&c, f)?;
        check_paper_and_limits(&c, f)?;
        Ok(())
    }
}

/// The top-level values: dt, the duration, the initial state, torque limits, in range.
fn check_top(c: &Checker<'_>, f: &SceneFile) -> Result<(), HostError> {
    c.value(
        &["dt"],
        f.dt,
        above(0.0, MAX_DT),
        &format!("a tick length in (0, {MAX_DT}] s"),
    )?;
    c.value(
        &["duration"],
        f.duration,
        above(0.0, f64::MAX),
        "a positive, finite duration (s)",
    )?;
    check_duration(f.duration, f.dt, c.at(&["duration"]))?;
    c.values(
        &["initial_q"],
        f.initial_q.get_ref(),
        f64::is_finite,
        "finite joint positions",
    )?;
    if let Some(qd) = &f.initial_qd {
        c.values(
            &["initial_qd"],
            qd,
            within(-1e3, 1e3),
            "joint velocities within ±1000 rad/s (m/s)",
        )?;
    }
    if let Some(t) = &f.torque_limits {
        c.values(
            &["torque_limits"],
            t.get_ref(),
            above(0.0, f64::MAX),
            "positive, finite torques (N·m)",
        )?;
    }
    if let Some(t) = &f.torque_rate_limits {
        c.values(
            &["torque_rate_limits"],
            t.get_ref(),
            above(0.0, f64::MAX),
            "positive, finite torque rates (N·m/s)",
        )?;
    }
    Ok(())
}

/// The chain: offsets, mounting, locked joints, one tool link, in range.
fn check_chain(c: &Checker<'_>, f: &SceneFile) -> Result<(), HostError> {
    let ch = &f.chain;
    for (key, v) in [("tool_offset", ch.tool_offset), ("mount_xyz", ch.mount_xyz)] {
        if let Some(v) = v {
            c.values(&["chain", key], &v, within(-1e3, 1e3), "lengths within ±1000 m")?;
        }
    }
    for (key, v) in [("tool_rpy", ch.tool_rpy), ("mount_rpy", ch.mount_rpy)] {
        if let Some(v) = v {
            c.values(&["chain", key], &v, within(-1e3, 1e3), "angles within ±1000 rad")?;
        }
    }
    for (name, v) in &ch.lock {
        c.value(&["chain", "lock", name], *v, f64::is_finite, "a finite joint position")?;
    }
    if let (Some(_), Some(_)) = (&f.tool_frame, &ch.tool) {
        return Err(HostError::Scene {
            at: c.at(&["chain", "tool"]),
            message: "the tool link is given twice (`tool_frame` and `[chain] tool`); keep one".into(),
        });
    }
    Ok(())
}

/// `[plant]`, in range.
fn check_plant(c: &Checker<'_>, f: &SceneFile) -> Result<(), HostError> {
    let p = &f.plant;
    for (key, v) in [
        ("damping", &p.damping),
        ("friction", &p.friction),
        ("armature", &p.armature),
    ] {
        if let Some(v) = v {
            c.values(&["plant", key], v, within(0.0, 1e6), "values in [0, 1e6]")?;
        }
    }
    if let Some(n) = p.solver_iterations {
        c.integer(
            &["plant", "solver_iterations"],
            n as u64,
            1,
            MAX_SOLVER_ITERATIONS as u64,
        )?;
    }
    if let Some(n) = p.substeps {
        c.integer(&["plant", "substeps"], n.into(), 1, MAX_SUBSTEPS.into())?;
    }
    check_external(c, f)
}

/// `[plant]`'s external-plant keys: with `kind = "external"` an address of the protocol's form;
/// the deadline, misses and timeout in range whatever the kind (with `"rapier"` they are not
/// used, so that a scene written for an external plant runs in process by `--set
/// plant.kind="rapier"` alone; the build says so).
fn check_external(c: &Checker<'_>, f: &SceneFile) -> Result<(), HostError> {
    let p = &f.plant;
    if let Some(v) = p.deadline_ms {
        c.value(&["plant", "deadline_ms"], v, above(0.0, 1e4), "a time in (0, 10000] ms")?;
    }
    if let Some(n) = p.max_missed {
        c.integer(&["plant", "max_missed"], n.into(), 1, 1_000_000)?;
    }
    if let Some(v) = p.timeout_s {
        c.value(&["plant", "timeout_s"], v, above(0.0, 3600.0), "a time in (0, 3600] s")?;
    }
    if p.kind == PlantKind::Rapier {
        return Ok(());
    }
    match &p.address {
        None => {
            return Err(HostError::Scene {
                at: c.at(&["plant", "kind"]),
                message: "an external plant needs plant.address (`unix:PATH` or `udp:HOST:PORT`)".into(),
            });
        }
        Some(a) => {
            if let Err(e) = a.parse::<invar_plant_link::EndpointAddress>() {
                return Err(HostError::Scene {
                    at: c.at(&["plant", "address"]),
                    message: format!("plant.address: {e}"),
                });
            }
        }
    }
    Ok(())
}

/// `[model]`, in range.
fn check_model(c: &Checker<'_>, f: &SceneFile) -> Result<(), HostError> {
    let m = &f.model;
    for (key, v) in [("mass_scale", m.mass_scale), ("inertia_scale", m.inertia_scale)] {
        if let Some(v) = v {
            c.value(&["model", key], v, above(0.0, 1e3), "a factor in (0, 1000]")?;
        }
    }
    if let Some(v) = m.damping_scale {
        c.value(
            &["model", "damping_scale"],
            v,
            within(0.0, 1e3),
            "a factor in [0, 1000]",
        )?;
    }
    if let Some(v) = &m.armature {
        c.values(&["model", "armature"], v, within(0.0, 1e6), "values in [0, 1e6]")?;
    }
    Ok(())
}

/// `[sensors]` (a velocity cut-off below half the tick rate), in range.
fn check_sensors(c: &Checker<'_>, f: &SceneFile) -> Result<(), HostError> {
    let s = &f.sensors;
    if let Some(v) = s.encoder_counts_per_rev {
        c.value(
            &["sensors", "encoder_counts_per_rev"],
            v,
            within(1.0, 1e12),
            "counts in [1, 1e12]",
        )?;
    }
    if let Some(v) = s.force_noise_std {
        c.value(
            &["sensors", "force_noise_std"],
            v,
            within(0.0, 1e6),
            "a standard deviation in [0, 1e6] N",
        )?;
    }
    if let Some(v) = &s.force_bias {
        c.values(&["sensors", "force_bias"], v, within(-1e6, 1e6), "a bias within ±1e6 N")?;
    }
    if let Some(v) = s.force_cutoff_hz {
        c.value(
            &["sensors", "force_cutoff_hz"],
            v,
            |x| x > 0.0 && x <= 1e9,
            "a cut-off in (0, 1e9] Hz",
        )?;
    }
    if let Some(v) = s.force_handle_mass {
        c.value(
            &["sensors", "force_handle_mass"],
            v,
            within(0.0, 1e3),
            "a mass in [0, 1000] kg",
        )?;
    }
    if let Some(v) = s.velocity_cutoff_hz {
        c.value(
            &["sensors", "velocity_cutoff_hz"],
            v,
            above(0.0, 0.5 / f.dt),
            &format!("a cut-off in (0, {}] Hz (half the tick rate)", 0.5 / f.dt),
        )?;
    }
    if let Some(v) = s.observer_accel_error {
        c.value(
            &["sensors", "observer_accel_error"],
            v,
            above(0.0, 1e6),
            "a standard deviation in (0, 1e6] rad/s²",
        )?;
    }
    Ok(())
}

/// `[control]`, in range.
fn check_control(c: &Checker<'_>, f: &SceneFile) -> Result<(), HostError> {
    let k = &f.control;
    if let Some(d) = k.delay_ticks {
        c.integer(&["control", "delay_ticks"], d.into(), 0, MAX_DELAY_TICKS.into())?;
    }
    if let Some(v) = k.inner_kp {
        c.value(
            &["control", "inner_kp"],
            v,
            above(0.0, 1e8),
            "a stiffness in (0, 1e8] 1/s²",
        )?;
    }
    if let Some(v) = k.inner_kd {
        c.value(
            &["control", "inner_kd"],
            v,
            within(0.0, 1e6),
            "a damping in [0, 1e6] 1/s",
        )?;
    }
    if let Some(v) = k.reference_mass {
        c.value(
            &["control", "reference_mass"],
            v,
            above(0.0, 1e6),
            "a mass in (0, 1e6] kg",
        )?;
    }
    Ok(())
}

/// `[paper]` and `[limits]`, in range.
fn check_paper_and_limits(c: &Checker<'_>, f: &SceneFile) -> Result<(), HostError> {
    if let Some(paper) = &f.paper {
        for (key, v) in [
            ("overshoot_m", paper.overshoot_m),
            ("reference_chatter_m", paper.reference_chatter_m),
            ("steady_state_error_m", paper.steady_state_error_m),
        ] {
            if let Some(v) = v {
                c.value(&["paper", key], v, within(0.0, f64::MAX), "a finite figure ≥ 0")?;
            }
        }
    }
    // A limit itself must keep the host's arithmetic on a limited value far from overflow
    // (a row limit of 1e308 would let y = 1e301 through again).
    for (key, v) in f.limits.entries() {
        c.value(
            &["limits", key],
            v,
            above(0.0, MAX_LIMIT),
            "a positive, finite bound of at most 1e12",
        )?;
    }
    for (key, budget) in [
        ("call_budget_ms", f.limits.call_budget_ms),
        ("create_budget_ms", f.limits.create_budget_ms),
    ] {
        c.value(
            &["limits", key],
            budget,
            above(0.0, 3.6e6),
            "a budget in (0, 3600000] ms",
        )?;
    }
    Ok(())
}

/// `duration` (located at `at`: the scene's value or the command line's override) fits the tick budget and holds
/// at least one tick of `dt`.
pub(crate) fn check_duration(duration: f64, dt: f64, at: Location) -> Result<(), HostError> {
    let bad = |message: String| {
        Err(HostError::Scene {
            at: at.clone(),
            message,
        })
    };
    if !(duration.is_finite() && duration > 0.0) {
        return bad(format!(
            "duration = {duration} is out of range: expected a positive, finite duration (s)"
        ));
    }
    if duration < dt {
        return bad(format!(
            "duration = {duration} s is shorter than one tick (dt = {dt} s)"
        ));
    }
    let ticks = (duration / dt).round();
    if ticks > MAX_TICKS as f64 {
        return bad(format!(
            "duration / dt = {ticks:e} ticks is beyond the limit of {MAX_TICKS:e} ticks (a longer dt, or a shorter run)"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_follow_tables_arrays_and_inline_tables() {
        let text =
            "dt = 0.1\n[plant]\nfriction = [1.0, -2.0]\n[[plugins]]\nkind = \"x\"\n[[plugins]]\nconfig = { kp = 5 }\n";
        let doc = DeTable::parse(text).unwrap();
        let at = |p: &[&str]| offset_in(&doc, p).map(|o| &text[o..o + 3]);
        assert_eq!(at(&["dt"]), Some("0.1"));
        assert_eq!(at(&["plant", "friction", "1"]), Some("-2."));
        assert_eq!(at(&["plugins", "1", "config", "kp"]), Some("5 }"));
        assert_eq!(at(&["plugins", "0", "kind"]), Some("\"x\""));
        assert_eq!(at(&["plant", "damping"]), None);
        assert_eq!(at(&["plugins", "7"]), None);
    }
}
