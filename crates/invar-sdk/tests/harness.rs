//! The plugin test harness calls a plugin through its exported entry points on hand-made
//! frames, and catches what the host would fault (with the host's own checks): errors with
//! their message, writes outside the output, non-finite values and values beyond the scene's
//! limits, rows outside the slot.

use invar_sdk::harness::{Harness, NoConfig};
use invar_sdk::{AbiRow, Constraint, ConstraintPlugin, Context, Frame, Nominal, NominalPlugin, fields};

/// A spring toward the reference; misbehaves on request through its config.
struct Spring {
    k: f64,
    misbehave: String,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SpringConfig {
    k: f64,
    #[serde(default)]
    misbehave: String,
}

impl Nominal for Spring {
    invar_sdk::stateless!();
    type Config = SpringConfig;
    const NAME: &'static core::ffi::CStr = c"spring";
    const READS: u64 = fields::STATE | fields::REFERENCE;

    fn create(c: SpringConfig, _: &Context) -> Result<Self, invar_sdk::Error> {
        if c.k <= 0.0 {
            return Err(invar_sdk::error!("k = {} must be positive", c.k));
        }
        Ok(Spring {
            k: c.k,
            misbehave: c.misbehave,
        })
    }

    fn nominal(&mut self, f: &Frame, u: &mut [f64]) -> Result<(), invar_sdk::Error> {
        for (i, u) in u.iter_mut().enumerate() {
            *u = self.k * (f.reference_position[i] - f.state_position[i]);
        }
        match self.misbehave.as_str() {
            "error" => Err(invar_sdk::error!("diverged at t = {}", f.time)),
            "nan" => {
                u[0] = f64::NAN;
                Ok(())
            }
            "huge" => {
                u[1] = 1e300;
                Ok(())
            }
            "panic" => panic!("boom"),
            _ => Ok(()),
        }
    }
}

#[test]
fn a_nominal_tick_on_a_hand_made_frame() {
    let mut h = Harness::of::<NominalPlugin<Spring>>().create("k = 4.0").unwrap();
    h.frame_mut().state_position[..3].copy_from_slice(&[0.1, 0.2, 0.3]);
    h.frame_mut().reference_position[..3].copy_from_slice(&[0.2, 0.2, 0.2]);
    h.tick().unwrap();
    let u = &h.frame().u_nominal[..h.inputs()];
    for (got, want) in u.iter().zip([0.4, 0.0, -0.4]) {
        assert!((got - want).abs() < 1e-12, "{u:?}");
    }
    assert_eq!(h.frame().tick, 1);
    // The clock advances one period per tick.
    for _ in 0..999 {
        h.tick().unwrap();
    }
    assert_eq!(h.frame().tick, 1000);
    assert!((h.frame().time - 1000.0 * h.frame().dt).abs() < 1e-12);
}

#[test]
fn create_errors_are_the_plugins_own_with_the_key() {
    let e = Harness::of::<NominalPlugin<Spring>>().create("k = -1.0").err().unwrap();
    assert_eq!(e.to_string(), "k = -1 must be positive");
    assert_eq!(e.key(), None);
    // A config that does not parse: its key as data, its text as the host shows it.
    let e = Harness::of::<NominalPlugin<Spring>>()
        .create("k = \"4\"")
        .err()
        .unwrap();
    assert_eq!(e.key(), Some("k"), "{e}");
    assert!(e.to_string().starts_with("key `k`: invalid type"), "{e}");
    let e = Harness::of::<NominalPlugin<Spring>>().create("kk = 4.0").err().unwrap();
    assert_eq!(e.key(), Some("kk"), "{e}");
}

#[test]
fn tick_faults_are_caught_as_the_host_would() {
    for (how, want) in [
        ("error", "diverged at t = 0"),
        ("nan", "u_nominal[0] = NaN is not finite"),
        (
            "huge",
            "u_nominal[1] = 1e300 is beyond the scene's limit 1e4 ([limits] acceleration)",
        ),
        ("panic", "panicked in tick: boom"),
    ] {
        let mut h = Harness::of::<NominalPlugin<Spring>>()
            .create(&format!("k = 1.0\nmisbehave = \"{how}\""))
            .unwrap();
        let e = h.tick().err().unwrap_or_else(|| panic!("{how}: not caught"));
        assert!(e.to_string().contains(want), "{how}: {e}");
    }
    // Within a scene's wider `[limits]`, the same value passes.
    let wide = invar_sdk::abi::check::OutputLimits {
        acceleration: 1e301,
        ..invar_sdk::abi::check::OutputLimits::DEFAULT
    };
    let mut h = Harness::of::<NominalPlugin<Spring>>()
        .limits(wide)
        .create("k = 1.0\nmisbehave = \"huge\"")
        .unwrap();
    h.tick().unwrap();
}

/// A ceiling z ≤ c.
struct Ceiling {
    c: f64,
}

#[derive(serde::Deserialize)]
struct CeilingConfig {
    c: f64,
}

impl Constraint for Ceiling {
    invar_sdk::stateless!();
    type Config = CeilingConfig;
    const NAME: &'static core::ffi::CStr = c"ceiling";
    const READS: u64 = fields::STATE;

    fn create(c: CeilingConfig, _: &Context) -> Result<Self, invar_sdk::Error> {
        Ok(Ceiling { c: c.c })
    }

    fn row_names(&self) -> Vec<String> {
        vec!["z".into()]
    }

    fn rows(&self, f: &Frame, out: &mut [AbiRow]) -> Result<(), invar_sdk::Error> {
        let r = &mut out[0];
        r.y = [f.state_position[2] - self.c, f.state_velocity[2], 0.0];
        r.degree = 2;
        r.gamma = -100.0;
        r.a = [0.0; invar_sdk::MAX_INPUTS];
        r.a[2] = 1.0;
        r.b = 0.0;
        r.scale = 1.0;
        Ok(())
    }
}

#[test]
fn a_constraint_writes_its_slot_and_nothing_else() {
    let mut h = Harness::of::<ConstraintPlugin<Ceiling>>()
        .row_offset(2)
        .create("c = 0.5")
        .unwrap();
    assert_eq!(h.row_names(), ["z"]);
    h.frame_mut().state_position[2] = 0.7;
    h.tick().unwrap();
    assert_eq!(h.rows()[0].y[0], 0.7 - 0.5);
    assert_eq!(h.frame().rows[0], invar_sdk::AbiRow::EMPTY, "the rows before its slot");

    let mut stray = Harness::of::<StrayCeiling>().create("c = 0.5").unwrap();
    let e = stray.tick().err().unwrap();
    assert!(e.to_string().contains("outside"), "{e}");
}

/// A set that also writes the supervised state, as a C plugin could: through the plugin-level
/// trait, which lends the whole frame (a `Constraint` sees it only as `&Frame`).
type StrayCeiling = Stray;
struct Stray;
impl invar_sdk::Plugin for Stray {
    type Config = NoConfig;
    const NAME: &'static core::ffi::CStr = c"stray";
    const KIND: invar_sdk::PluginKind = invar_sdk::PluginKind::Constraint;
    const READS: u64 = fields::STATE;
    const WRITES: u64 = fields::ROWS;
    fn create(_: NoConfig, _: &Context) -> Result<Self, invar_sdk::Error> {
        Ok(Stray)
    }
    fn row_names(&self) -> Vec<String> {
        vec!["z".into()]
    }
    fn tick(&mut self, f: &mut Frame, slot: invar_sdk::RowSlot, _: &Context) -> Result<(), invar_sdk::Error> {
        f.state_position[0] = 9.0;
        let r = &mut f.rows[slot.offset as usize];
        *r = AbiRow {
            degree: 2,
            gamma: -10.0,
            ..AbiRow::EMPTY
        };
        Ok(())
    }
}

/// Reads its gain from the scene it runs in, as a plugin needing the world would.
struct FromScene;
impl Nominal for FromScene {
    invar_sdk::stateless!();
    type Config = NoConfig;
    const NAME: &'static core::ffi::CStr = c"from-scene";
    const READS: u64 = fields::STATE;
    fn create(_: NoConfig, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        let text = ctx.scene_text().ok_or("no scene")?;
        let path = ctx.scene_path().ok_or("no scene path")?;
        if text.contains("dt = 0.001") && path.ends_with("s.toml") {
            Ok(FromScene)
        } else {
            Err(invar_sdk::error!("unexpected scene {path:?}: {text}"))
        }
    }
    fn nominal(&mut self, _: &Frame, _: &mut [f64]) -> Result<(), invar_sdk::Error> {
        Ok(())
    }
}

#[test]
fn a_plugin_reads_the_scene_it_runs_in() {
    let e = Harness::of::<NominalPlugin<FromScene>>().create("").err().unwrap();
    assert_eq!(e.to_string(), "no scene");
    Harness::of::<NominalPlugin<FromScene>>()
        .scene("dt = 0.001\n", "/scenes/s.toml")
        .create("")
        .unwrap();
}
