//! The sensors between the plant and the controller (`[sensors]`): encoders, the joint
//! velocity the controller sees, the force/torque sensor.

use super::state::Start;
use crate::error::HostError;
use crate::scene::{OBSERVER_ACCEL_ERROR, Scene, VELOCITY_CUTOFF_HZ, VelocitySensing};
use invar_plant::sensors::{Encoder, ForceSensor, JointVelocity, VelocityEstimator, VelocityObserver};
use nalgebra::Vector3;

/// The scene's sensors.
pub(super) struct Sensors {
    pub(super) encoder: Option<Encoder>,
    /// How the controller gets q̇.
    pub(super) velocity_sensing: VelocitySensing,
    /// The estimator, unless q̇ is the plant's.
    pub(super) velocity: Option<JointVelocity>,
    pub(super) force: Option<ForceSensor>,
}

/// Builds the sensors, their estimators started from `start`.
pub(super) fn build(scene: &Scene, start: &Start) -> Result<Sensors, HostError> {
    let f = &scene.file;
    let encoder = f.sensors.encoder_counts_per_rev.map(|c| Encoder { counts_per_rev: c });
    // With encoders the controller estimates q̇ from the readings unless told otherwise.
    let velocity_sensing = f.sensors.velocity.unwrap_or(if encoder.is_some() {
        VelocitySensing::Filtered
    } else {
        VelocitySensing::Exact
    });
    let read: Vec<f64> = start.q.iter().map(|q| encoder.map_or(*q, |e| e.quantize(*q))).collect();
    let velocity = match velocity_sensing {
        VelocitySensing::Exact => None,
        VelocitySensing::Difference => Some(JointVelocity::Difference(VelocityEstimator::new(
            f.dt, None, &read, &start.qd,
        ))),
        VelocitySensing::Filtered => Some(JointVelocity::Difference(VelocityEstimator::new(
            f.dt,
            Some(f.sensors.velocity_cutoff_hz.unwrap_or(VELOCITY_CUTOFF_HZ)),
            &read,
            &start.qd,
        ))),
        VelocitySensing::Observer => {
            let Some(e) = encoder else {
                return Err(HostError::Scene {
                    at: scene.locate(&["sensors", "velocity"]),
                    message: "velocity = \"observer\" needs [sensors] encoder_counts_per_rev (its gains \
                              come from the encoder's resolution)"
                        .into(),
                });
            };
            let error = f.sensors.observer_accel_error.unwrap_or(OBSERVER_ACCEL_ERROR);
            Some(JointVelocity::Observer(VelocityObserver::new(
                f.dt,
                e.resolution(),
                error,
                &read,
                &start.qd,
            )))
        }
    };
    Ok(Sensors {
        encoder,
        velocity_sensing,
        velocity,
        force: force_sensor(scene),
    })
}

/// The force/torque sensor, when `[sensors]` gives it noise, a bias or dynamics.
fn force_sensor(scene: &Scene) -> Option<ForceSensor> {
    let sn = &scene.file.sensors;
    let modelled = sn.force_noise_std.is_some()
        || sn.force_bias.is_some()
        || sn.force_cutoff_hz.is_some()
        || sn.force_handle_mass.is_some();
    modelled.then(|| {
        ForceSensor::new(
            Vector3::from(sn.force_bias.unwrap_or([0.0; 3])),
            sn.force_noise_std.unwrap_or(0.0),
            sn.seed.unwrap_or(1),
        )
        .with_dynamics(sn.force_handle_mass.unwrap_or(0.0), sn.force_cutoff_hz)
    })
}
