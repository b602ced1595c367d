//! Test plugin: a declaration with a wrong size, which the host must refuse before calling it.

use invar_sdk::{Context, Frame, Plugin, PluginKind, RowSlot, fields};

/// Never created: the host refuses the declaration.
pub struct Bad;

impl Plugin for Bad {
    type Config = toml_table::Empty;
    const NAME: &'static core::ffi::CStr = c"test-bad-size";
    const KIND: PluginKind = PluginKind::Supervisor;
    const READS: u64 = fields::U_NOMINAL;
    const WRITES: u64 = fields::U_CORRECTED;

    fn create(_: toml_table::Empty, _: &Context) -> Result<Self, String> {
        panic!("the host must not call create on a refused declaration")
    }

    fn tick(&mut self, _: &mut Frame, _: RowSlot, _: &Context) -> Result<(), String> {
        panic!("the host must not call tick on a refused declaration")
    }
}

mod toml_table {
    /// No configuration.
    #[derive(serde::Deserialize)]
    pub struct Empty {}
}

static DECLARATION: invar_sdk::abi::PluginDeclaration = invar_sdk::abi::PluginDeclaration {
    declaration_size: 24,
    ..invar_sdk::shim::declaration::<Bad>(None)
};

/// The (wrong) declaration.
#[unsafe(no_mangle)]
pub extern "C" fn invar_plugin_declaration() -> *const invar_sdk::abi::PluginDeclaration {
    &DECLARATION
}
