//! adverb's effect core: expressive motion as signal processing.
//!
//! Effects (*adverbs*: happily, tiredly) are sandboxed WebAssembly plugins, each described by a
//! TOML [`spec::EffectSpec`]; a [`chain::Chain`] runs them in order over a motion through
//! [`effects::Effects`], and the robot profile clamps the result to the joints' limits. The
//! motion model itself (formats, robot profiles, postures, plots) is `adverb-motion`, which
//! builds without wasmtime.
//!
//! | module | holds |
//! |---|---|
//! | [`spec`] | effect specs and parameter validation |
//! | [`host`] | the wasmtime plugin host: compile cache, sandbox, result checks |
//! | [`effects`] | the registry of loaded effects |
//! | [`chain`] | chains from TOML files, the command line or typed values, and running them |
//! | [`check`] | the generic checks every effect gets (`adverb check`) |
//! | [`golden`] | golden-signal test cases |
//! | [`presets`] | chains kept by name in the data folder |
//! | [`bundled`] | what the build compiled in: plugins and their specs |

mod cache;
pub mod chain;
pub mod check;
pub mod effects;
pub mod golden;
pub mod host;
pub mod presets;
pub mod spec;

pub use adverb_plugin::{Params, Value};

/// What the build compiled into the engine: the plugins and their specs.
pub mod bundled {
    include!(concat!(env!("OUT_DIR"), "/bundled.rs"));
}
