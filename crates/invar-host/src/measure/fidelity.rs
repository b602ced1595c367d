//! What a scene's loop idealises and what it models of a real one (the report's `fidelity`,
//! the label of every figure it prints), read from the scene as the host builds it.

use crate::report::Fidelity;
use crate::scene::{PlantCommand, PlantKind, SceneFile, VelocitySensing};

/// The chain's URDF values the label compares with: each joint's dry friction and viscous
/// damping.
pub(crate) struct UrdfJoints<'a> {
    pub(crate) friction: &'a [f64],
    pub(crate) damping: &'a [f64],
}

/// The loop of scene `f`, built with `velocity` sensing; `operator`: an operator plugin acts
/// on the arm.
pub(crate) fn fidelity(f: &SceneFile, velocity: VelocitySensing, urdf: &UrdfJoints<'_>, operator: bool) -> Fidelity {
    let mut idealisations = Vec::new();
    let mut modelled = Vec::new();
    let m = &f.model;
    // The damping the model assumes (the URDF's, scaled) against the plant's (the scene's, else
    // the URDF's): one figure for both, so that equal values are no error.
    let damping_scale = m.damping_scale.unwrap_or(1.0);
    let plant_damping = f.plant.damping.as_deref().unwrap_or(urdf.damping);
    let damping_gap = plant_damping
        .iter()
        .zip(urdf.damping)
        .map(|(p, u)| (p - u * damping_scale).abs())
        .fold(0.0, f64::max);
    let scales = [
        ("mass", m.mass_scale.unwrap_or(1.0)),
        ("inertia", m.inertia_scale.unwrap_or(1.0)),
    ];
    let mut errors: Vec<String> = scales
        .iter()
        .filter(|(_, s)| *s != 1.0)
        .map(|(what, s)| format!("model {what} ×{s}"))
        .collect();
    // The model's own factors on the URDF, for an external plant's label.
    let mut factors = errors.clone();
    if damping_scale != 1.0 {
        factors.push(format!("model damping ×{damping_scale}"));
    }
    let model_factors = factors.join(", ");
    let friction = f.plant.friction.as_deref().unwrap_or(urdf.friction);
    if let Some(worst) = friction.iter().copied().reduce(f64::max).filter(|v| *v > 0.0) {
        errors.push(format!("dry friction up to {worst} N·m not in the model"));
    }
    if damping_gap > 0.0 {
        errors.push(if f.plant.damping.is_some() {
            format!("plant damping differs from the model's (by up to {damping_gap} N·m·s/rad)")
        } else {
            format!("model damping ×{damping_scale}")
        });
    }
    if m.armature.is_some() && m.armature != f.plant.armature {
        errors.push("armature differs from the model's".into());
    }
    let external = f.plant.kind == PlantKind::External;
    if external && let Some(c @ (PlantCommand::Position | PlantCommand::Velocity)) = f.plant.command {
        modelled.push(format!(
            "{} commands: the torques integrated over one tick through the model (semi-implicit Euler)",
            if c == PlantCommand::Position {
                "position"
            } else {
                "velocity"
            }
        ));
    }
    if external {
        // Nothing is known of another plant's dynamics: no claim of an exact model.
        modelled.push(format!(
            "an external plant at {}: its dynamics, integrator and contacts are its own, the model's error unknown{}",
            f.plant.address.as_deref().unwrap_or("?"),
            if model_factors.is_empty() {
                String::new()
            } else {
                format!(" (the model's own: {model_factors})")
            }
        ));
    } else if errors.is_empty() {
        idealisations.push("exact model".to_string());
    } else {
        modelled.push(errors.join(", "));
    }
    match f.sensors.encoder_counts_per_rev {
        Some(c) => modelled.push(format!("encoders ({c} counts/rev)")),
        None => idealisations.push("exact joint angles".into()),
    }
    match velocity {
        VelocitySensing::Exact => idealisations.push("true joint velocity".into()),
        VelocitySensing::Difference => modelled.push("velocity by difference".into()),
        VelocitySensing::Observer => modelled.push(format!(
            "velocity by observer (model acceleration error {} rad/s² assumed)",
            f.sensors
                .observer_accel_error
                .unwrap_or(crate::scene::OBSERVER_ACCEL_ERROR)
        )),
        VelocitySensing::Filtered => modelled.push(format!(
            "velocity filtered at {} Hz",
            f.sensors.velocity_cutoff_hz.unwrap_or(crate::scene::VELOCITY_CUTOFF_HZ)
        )),
    }
    match f.control.delay_ticks.unwrap_or(0) {
        0 => idealisations.push("no actuation delay".into()),
        d => modelled.push(format!(
            "{d} tick(s) actuation delay{}",
            if f.control.predict_delay { ", predicted" } else { "" }
        )),
    }
    match f.plant.substeps.unwrap_or(1) {
        _ if external => modelled
            .push("the true state as the plant reports it, at its states only (nothing measured between)".into()),
        1 => idealisations.push(
            "plant stepped once per tick (a prediction can copy its integrator; nothing measured between samples)"
                .into(),
        ),
        k => modelled.push(format!("{k} plant steps per tick, measured at each")),
    }
    if operator {
        modelled.push("operator force on the true state at every plant step".into());
    }
    if f.sensors.force_noise_std.is_some() || f.sensors.force_bias.is_some() {
        modelled.push("F/T noise and bias".into());
    }
    // The F/T sensor's own dynamics matter where its reading is used or an operator pushes.
    if operator || f.control.force_compensation {
        match f.sensors.force_cutoff_hz {
            Some(fc) => modelled.push(format!("F/T bandwidth {fc} Hz")),
            None => idealisations.push("F/T sensor of unlimited bandwidth".into()),
        }
        match f.sensors.force_handle_mass.filter(|m| *m > 0.0) {
            Some(m) => modelled.push(format!("a {m} kg handle beyond the F/T sensor")),
            None => idealisations.push("no handle mass beyond the F/T sensor".into()),
        }
    }
    Fidelity {
        idealised: !idealisations.is_empty(),
        idealisations,
        modelled,
    }
}
