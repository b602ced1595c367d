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
    /// Write [`Faults::value`] (finite, e.g. 1e300) into the outputs.
    Value,
    /// Sleep [`Faults::value`] ms inside `tick`, then behave: a hang that returns (or, with a
    /// large value, one that does not).
    Sleep,
    /// Spin inside `tick` and never return (a busy loop, not a sleep).
    Spin,
    /// Sleep [`Faults::value`] ms inside `create`, then behave.
    SleepCreate,
    /// End the whole process inside `tick` (`std::process::abort`): what no `catch_unwind`
    /// catches, for testing process isolation.
    Abort,
}

/// A fault and the tick from which it happens.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Faults {
    /// The fault.
    #[serde(default)]
    pub fault: FaultKind,
    /// First tick of the tick faults.
    #[serde(default)]
    pub from_tick: u64,
    /// The value written by [`FaultKind::Value`], or the ms slept by [`FaultKind::Sleep`].
    #[serde(default)]
    pub value: f64,
}

impl Faults {
    /// Misbehaves in `create` if asked to.
    pub fn at_create(&self) -> Result<(), crate::Error> {
        match self.fault {
            FaultKind::PanicCreate => panic!("injected panic in create"),
            FaultKind::ErrorCreate => Err("injected error in create".into()),
            FaultKind::SleepCreate => {
                std::thread::sleep(std::time::Duration::from_secs_f64(self.value.max(0.0) / 1e3));
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// Misbehaves in `tick` if asked to; `Ok(Some(x))` means "write x into the outputs now"
    /// (NaN, or [`Faults::value`]).
    pub fn at_tick(&self, tick: u64) -> Result<Option<f64>, crate::Error> {
        if tick < self.from_tick {
            return Ok(None);
        }
        match self.fault {
            FaultKind::PanicTick => panic!("injected panic at tick {tick}"),
            FaultKind::ErrorTick => Err(crate::error!("injected error at tick {tick}")),
            FaultKind::Nan => Ok(Some(f64::NAN)),
            FaultKind::Value => Ok(Some(self.value)),
            FaultKind::Sleep => {
                std::thread::sleep(std::time::Duration::from_secs_f64(self.value.max(0.0) / 1e3));
                Ok(None)
            }
            FaultKind::Spin => loop {
                std::hint::spin_loop();
            },
            FaultKind::Abort => std::process::abort(),
            _ => Ok(None),
        }
    }
}

/// A plugin the host must refuse before calling it; used with [`crate::export_refused_declaration!`].
pub struct Refused;

/// No configuration.
#[derive(serde::Deserialize)]
pub struct NoConfig {}

impl crate::Plugin for Refused {
    type Config = NoConfig;
    const NAME: &'static core::ffi::CStr = c"refused";
    const KIND: crate::PluginKind = crate::PluginKind::Supervisor;
    const READS: u64 = crate::fields::U_NOMINAL;
    const WRITES: u64 = crate::fields::U_CORRECTED;

    fn create(_: NoConfig, _: &crate::Context) -> Result<Self, crate::Error> {
        panic!("the host must not call create on a refused declaration")
    }

    fn tick(&mut self, _: &mut crate::Frame, _: crate::RowSlot, _: &crate::Context) -> Result<(), crate::Error> {
        panic!("the host must not call tick on a refused declaration")
    }
}

/// Exports a declaration with one field overridden (e.g. `abi_version: 42`), for testing that
/// hosts refuse bad declarations before calling anything.
#[macro_export]
macro_rules! export_refused_declaration {
    ($field:ident : $value:expr) => {
        static DECLARATION: $crate::abi::PluginDeclaration = $crate::abi::PluginDeclaration {
            $field: $value,
            ..$crate::shim::declaration::<$crate::testing::Refused>(None)
        };

        /// The (wrong) declaration.
        #[unsafe(no_mangle)]
        pub extern "C" fn invar_plugin_declaration() -> *const $crate::abi::PluginDeclaration {
            &DECLARATION
        }
    };
}
