//! One trait per plugin kind. Each sees the frame read-only and returns only its own output,
//! so it cannot write outside it; the matching wrapper (`NominalPlugin<T>`, …) implements
//! [`Plugin`] with the right kind, fields and phase. Export with
//! `invar_sdk::export_plugin!(invar_sdk::NominalPlugin<MyController>)`.

use crate::{AbiRow, Context, Frame, MAX_INPUTS, Plugin, PluginKind, RowSlot, fields};
use invar_abi::SupervisorStatus;
use std::cell::RefCell;
use std::ffi::CStr;

/// A wrapper's `save_state`/`load_state`: those of the wrapped kind.
macro_rules! forward_state_methods {
    ($field:tt) => {
        fn save_state(&self, out: &mut Vec<u8>) -> Result<(), Option<String>> {
            self.$field.save_state(out)
        }
        fn load_state(&mut self, bytes: &[u8]) -> Result<(), Option<String>> {
            self.$field.load_state(bytes)
        }
    };
}

macro_rules! kind_wrapper {
    ($(#[$doc:meta])* $wrapper:ident, $kind_trait:ident) => {
        $(#[$doc])*
        pub struct $wrapper<T: $kind_trait>(pub T);
    };
}

/// A reference generator: x_d(t), ẋ_d(t), ẍ_d(t), of the generator's own dimension (3 for a
/// tool path, `dof` for a joint trajectory; at most [`MAX_INPUTS`]).
pub trait Reference: Sized + 'static {
    /// The TOML table.
    type Config: serde::de::DeserializeOwned;
    /// Plugin name.
    const NAME: &'static CStr;
    /// Builds the generator.
    fn create(config: Self::Config, ctx: &Context) -> Result<Self, crate::Error>;
    /// Position, velocity and acceleration at time `t` (s) into `out[0]`, `out[1]`, `out[2]`
    /// (zero on entry; entries beyond the generator's dimension stay zero): m, m/s, m/s² for a
    /// tool path (world frame); rad, rad/s, rad/s² (m, … for a prismatic joint) per joint.
    fn reference(&mut self, t: f64, out: &mut [[f64; MAX_INPUTS]; 3]) -> Result<(), crate::Error>;

    default_state_methods!();
}

/// A nominal controller: u_nom from the frame (supervised state, reference, force, robot).
pub trait Nominal: Sized + 'static {
    /// The TOML table.
    type Config: serde::de::DeserializeOwned;
    /// Plugin name.
    const NAME: &'static CStr;
    /// The frame fields it reads (at most).
    const READS: u64;
    /// The frame fields this instance reads: `READS` unless it needs less.
    fn reads(&self) -> u64 {
        Self::READS
    }
    /// Builds the controller.
    fn create(config: Self::Config, ctx: &Context) -> Result<Self, crate::Error>;
    /// The nominal input into `u` (zero on entry), one entry per input of the supervised
    /// system (`u.len() == ctx.inputs()`): an acceleration of the supervised double
    /// integrator, m/s² in the world frame when the tool or a reference is supervised, rad/s²
    /// (m/s² if prismatic) per joint when the joints are.
    fn nominal(&mut self, frame: &Frame, u: &mut [f64]) -> Result<(), crate::Error>;

    default_state_methods!();
}

/// A constraint set: a fixed number of rows, named at creation. [`Constraint::rows`] is a pure
/// function of the frame (the host may call it on other coordinates than the supervised ones);
/// a set that carries state from tick to tick changes it in [`Constraint::advance`].
pub trait Constraint: Sized + 'static {
    /// The TOML table.
    type Config: serde::de::DeserializeOwned;
    /// Plugin name.
    const NAME: &'static CStr;
    /// The frame fields it reads (at most).
    const READS: u64;
    /// The frame fields this instance reads: `READS` unless it needs less.
    fn reads(&self) -> u64 {
        Self::READS
    }
    /// Builds the set.
    fn create(config: Self::Config, ctx: &Context) -> Result<Self, crate::Error>;
    /// Names of the rows, in order (their number is the slot size).
    fn row_names(&self) -> Vec<String>;
    /// Writes the rows (exactly `row_names().len()` of them) into `out`, without changing `self`:
    /// y ≤ 0 is safe, `y[k]` the k-th time derivative (unit of y per sᵏ), `degree` the relative
    /// degree r, y⁽ʳ⁾ = a·u + b with u the supervised input (see `AbiRow`).
    fn rows(&self, frame: &Frame, out: &mut [AbiRow]) -> Result<(), crate::Error>;
    /// Once per tick, before [`Constraint::rows`]: advance the state the set carries (none by
    /// default).
    fn advance(&mut self, frame: &Frame) -> Result<(), crate::Error> {
        let _ = frame;
        Ok(())
    }

    default_state_methods!();
}

/// A supervisor: u_cor from u_nom and the rows.
pub trait Supervisor: Sized + 'static {
    /// The TOML table.
    type Config: serde::de::DeserializeOwned;
    /// Plugin name.
    const NAME: &'static CStr;
    /// The frame fields it reads (at most).
    const READS: u64;
    /// The frame fields this instance reads: `READS` unless it needs less.
    fn reads(&self) -> u64 {
        Self::READS
    }
    /// Builds the supervisor.
    fn create(config: Self::Config, ctx: &Context) -> Result<Self, crate::Error>;
    /// The corrected input into `u` (zero on entry, `u.len() == ctx.inputs()`; the same unit
    /// as the nominal's `u_nominal`, an acceleration) and the step's status.
    fn supervise(&mut self, frame: &Frame, u: &mut [f64]) -> Result<SupervisorStatus, crate::Error>;

    default_state_methods!();
}

/// An operator acting on the world: the external force at the tool for the next plant step.
pub trait Operator: Sized + 'static {
    /// The TOML table.
    type Config: serde::de::DeserializeOwned;
    /// Plugin name.
    const NAME: &'static CStr;
    /// The frame fields it reads (at most).
    const READS: u64;
    /// The frame fields this instance reads: `READS` unless it needs less.
    fn reads(&self) -> u64 {
        Self::READS
    }
    /// Builds the operator.
    fn create(config: Self::Config, ctx: &Context) -> Result<Self, crate::Error>;
    /// The force (N, world frame) applied at the tool point during the next plant step.
    fn force(&mut self, frame: &Frame) -> Result<[f64; 3], crate::Error>;

    default_state_methods!();
}

kind_wrapper!(
    /// [`Plugin`] for a [`Reference`].
    ReferencePlugin,
    Reference
);
kind_wrapper!(
    /// [`Plugin`] for a [`Nominal`] controller.
    NominalPlugin,
    Nominal
);
/// [`Plugin`] for a [`Constraint`] set (with a buffer for its rows, sized at creation).
pub struct ConstraintPlugin<T: Constraint> {
    inner: T,
    rows: RefCell<Vec<AbiRow>>,
}
kind_wrapper!(
    /// [`Plugin`] for a [`Supervisor`].
    SupervisorPlugin,
    Supervisor
);
kind_wrapper!(
    /// [`Plugin`] for an [`Operator`].
    OperatorPlugin,
    Operator
);

impl<T: Reference> Plugin for ReferencePlugin<T> {
    type Config = T::Config;
    const NAME: &'static CStr = T::NAME;
    const KIND: PluginKind = PluginKind::Reference;
    const READS: u64 = fields::TIME;
    const WRITES: u64 = fields::REFERENCE;
    fn create(config: T::Config, ctx: &Context) -> Result<Self, crate::Error> {
        T::create(config, ctx).map(ReferencePlugin)
    }
    fn tick(&mut self, f: &mut Frame, _: RowSlot, _: &Context) -> Result<(), crate::Error> {
        let mut out = [[0.0; MAX_INPUTS]; 3];
        self.0.reference(f.time, &mut out)?;
        [f.reference_position, f.reference_velocity, f.reference_acceleration] = out;
        Ok(())
    }
    forward_state_methods!(0);
}

impl<T: Nominal> Plugin for NominalPlugin<T> {
    type Config = T::Config;
    const NAME: &'static CStr = T::NAME;
    fn reads(&self) -> u64 {
        self.0.reads()
    }
    const KIND: PluginKind = PluginKind::Nominal;
    const READS: u64 = T::READS;
    const WRITES: u64 = fields::U_NOMINAL;
    fn create(config: T::Config, ctx: &Context) -> Result<Self, crate::Error> {
        T::create(config, ctx).map(NominalPlugin)
    }
    fn tick(&mut self, f: &mut Frame, _: RowSlot, ctx: &Context) -> Result<(), crate::Error> {
        let mut u = [0.0; MAX_INPUTS];
        self.0.nominal(f, &mut u[..ctx.inputs().min(MAX_INPUTS)])?;
        f.u_nominal = u;
        Ok(())
    }
    forward_state_methods!(0);
}

impl<T: Constraint> Plugin for ConstraintPlugin<T> {
    type Config = T::Config;
    const NAME: &'static CStr = T::NAME;
    fn reads(&self) -> u64 {
        self.inner.reads()
    }
    const KIND: PluginKind = PluginKind::Constraint;
    const READS: u64 = T::READS;
    const WRITES: u64 = fields::ROWS;
    fn create(config: T::Config, ctx: &Context) -> Result<Self, crate::Error> {
        let inner = T::create(config, ctx)?;
        let rows = RefCell::new(vec![AbiRow::EMPTY; inner.row_names().len()]);
        Ok(ConstraintPlugin { inner, rows })
    }
    fn row_names(&self) -> Vec<String> {
        self.inner.row_names()
    }
    fn tick(&mut self, f: &mut Frame, slot: RowSlot, ctx: &Context) -> Result<(), crate::Error> {
        self.inner.advance(f)?;
        self.evaluate(f, slot, ctx)
    }
    const EVALUATES: bool = true;
    fn evaluate(&self, f: &mut Frame, slot: RowSlot, _: &Context) -> Result<(), crate::Error> {
        let mut rows = self.rows.try_borrow_mut().map_err(|_| "evaluate re-entered")?;
        let o = (slot.offset as usize).min(f.rows.len());
        let c = (slot.count as usize).min(rows.len()).min(f.rows.len() - o);
        // Rows go into the plugin's own buffer first, so the set sees the frame read-only.
        self.inner.rows(f, &mut rows[..c])?;
        let inputs = f.inputs as usize;
        AbiRow::copy_used(&mut f.rows[o..o + c], &rows[..c], inputs);
        Ok(())
    }
    forward_state_methods!(inner);
}

impl<T: Supervisor> Plugin for SupervisorPlugin<T> {
    type Config = T::Config;
    const NAME: &'static CStr = T::NAME;
    fn reads(&self) -> u64 {
        self.0.reads()
    }
    const KIND: PluginKind = PluginKind::Supervisor;
    const READS: u64 = T::READS;
    const WRITES: u64 = fields::U_CORRECTED;
    fn create(config: T::Config, ctx: &Context) -> Result<Self, crate::Error> {
        T::create(config, ctx).map(SupervisorPlugin)
    }
    fn tick(&mut self, f: &mut Frame, _: RowSlot, ctx: &Context) -> Result<(), crate::Error> {
        let mut u = [0.0; MAX_INPUTS];
        let status = self.0.supervise(f, &mut u[..ctx.inputs().min(MAX_INPUTS)])?;
        f.u_corrected = u;
        f.supervisor = status;
        Ok(())
    }
    forward_state_methods!(0);
}

impl<T: Operator> Plugin for OperatorPlugin<T> {
    type Config = T::Config;
    const NAME: &'static CStr = T::NAME;
    fn reads(&self) -> u64 {
        self.0.reads()
    }
    const KIND: PluginKind = PluginKind::Operator;
    const READS: u64 = T::READS;
    const WRITES: u64 = fields::OPERATOR_FORCE;
    fn create(config: T::Config, ctx: &Context) -> Result<Self, crate::Error> {
        T::create(config, ctx).map(OperatorPlugin)
    }
    fn tick(&mut self, f: &mut Frame, _: RowSlot, _: &Context) -> Result<(), crate::Error> {
        f.operator_force = self.0.force(f)?;
        Ok(())
    }
    forward_state_methods!(0);
}
