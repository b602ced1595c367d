//! Snapshots: the whole state between two ticks, restored bit for bit.

use crate::error::HostError;
use crate::sim::{RunState, Simulation};
use invar_abi::{Frame, MAX_INPUTS};

/// A saved [`Simulation`] state ([`Simulation::snapshot`]): restoring it makes the following
/// ticks repeat bit for bit. Timing samples and realtime pacing are not part of it.
#[derive(Clone)]
pub struct Snapshot {
    plant: invar_plant::PlantState,
    frame: Frame,
    scratch: Frame,
    run: RunState,
    slots: Vec<SlotState>,
}

impl Snapshot {
    /// The tick the snapshot was taken after (the next tick to run).
    pub fn tick(&self) -> u64 {
        self.frame.tick
    }
}

/// A plugin's part of a [`Snapshot`].
#[derive(Clone)]
struct SlotState {
    faulted: bool,
    backup_reference: [[f64; MAX_INPUTS]; 3],
    /// The plugin's own state; `None` for a faulted plugin (never called again).
    plugin: Option<Vec<u8>>,
}

impl Simulation {
    /// Saves the whole state between two ticks: plant, host, and every plugin's own state
    /// (through its `save_state`). Fails, naming the plugin, if a plugin cannot save its state.
    pub fn snapshot(&mut self) -> Result<Snapshot, HostError> {
        let plant = self.plant.save().map_err(|message| HostError::Snapshot {
            plugin: String::new(),
            message,
        })?;
        let mut slots = Vec::with_capacity(self.slots.len());
        for s in &mut self.slots {
            let plugin = if s.faulted {
                None
            } else {
                Some(s.instance.save_state().map_err(|e| HostError::Snapshot {
                    plugin: s.name.clone(),
                    message: e.0,
                })?)
            };
            slots.push(SlotState {
                faulted: s.faulted,
                backup_reference: s.backup_reference,
                plugin,
            });
        }
        Ok(Snapshot {
            plant,
            frame: *self.frame,
            scratch: *self.scratch,
            run: self.run.clone(),
            slots,
        })
    }

    /// Restores a [`Simulation::snapshot`] of this simulation (the same scene): the ticks that
    /// follow repeat those after the snapshot bit for bit.
    pub fn restore(&mut self, snap: &Snapshot) -> Result<(), HostError> {
        if snap.slots.len() != self.slots.len() || snap.frame.size != self.frame.size {
            return Err(HostError::Snapshot {
                plugin: String::new(),
                message: "the snapshot is of another scene".into(),
            });
        }
        for (s, saved) in self.slots.iter_mut().zip(&snap.slots) {
            if let Some(state) = &saved.plugin {
                s.instance.load_state(state).map_err(|e| HostError::Snapshot {
                    plugin: s.name.clone(),
                    message: e.0,
                })?;
            }
            s.faulted = saved.faulted;
            s.backup_reference = saved.backup_reference;
        }
        self.plant.restore(&snap.plant).map_err(|message| HostError::Snapshot {
            plugin: String::new(),
            message,
        })?;
        *self.frame = snap.frame;
        *self.scratch = snap.scratch;
        self.run.clone_from(&snap.run);
        Ok(())
    }
}
