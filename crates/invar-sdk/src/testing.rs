//! Fault injection for testing hosts: a plugin embeds [`Faults`] in its config and calls
//! [`Faults::at_create`] / [`Faults::at_tick`] to misbehave on purpose.

/// What to do wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// Behave.
    #[default]
    None,
    /// Panic inside `create`.
    PanicCreate,
    /// Return an error from `create`.
    ErrorCreate,
    /// Panic inside `tick`.
    PanicTick,
    /// Return an error from `tick`.
    ErrorTick,
    /// Write NaN into the outputs.
    Nan,
}

/// A fault and the tick from which it happens.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Faults {
    /// The fault.
    #[serde(default)]
    pub fault: FaultKind,
    /// First tick of the tick faults.
    #[serde(default)]
    pub from_tick: u64,
}

impl Faults {
    /// Misbehaves in `create` if asked to.
    pub fn at_create(&self) -> Result<(), String> {
        match self.fault {
            FaultKind::PanicCreate => panic!("injected panic in create"),
            FaultKind::ErrorCreate => Err("injected error in create".into()),
            _ => Ok(()),
        }
    }

    /// Misbehaves in `tick` if asked to; `Ok(true)` means "write NaN now".
    pub fn at_tick(&self, tick: u64) -> Result<bool, String> {
        if tick < self.from_tick {
            return Ok(false);
        }
        match self.fault {
            FaultKind::PanicTick => panic!("injected panic at tick {tick}"),
            FaultKind::ErrorTick => Err(format!("injected error at tick {tick}")),
            FaultKind::Nan => Ok(true),
            _ => Ok(false),
        }
    }
}
