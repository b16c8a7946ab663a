//! adverb's effect core: expressive motion as signal processing.
//!
//! A basic keyframe motion (a *verb*: wave, greet, push-ups) is a [`Motion`]: named joint
//! signals at one frame rate. Effects (*adverbs*: happily, tiredly) are sandboxed WebAssembly
//! plugins, each described by a TOML [`spec::EffectSpec`]; a [`chain::Chain`] runs them in order
//! through [`effects::Effects`], and the [`robot::RobotProfile`] clamps the result to the joints'
//! limits.
//!
//! | module | holds |
//! |---|---|
//! | [`formats`] | adverb CSV, Heart-to-Heart CSV, Fusion `.scr`, BVH |
//! | [`robot`] | the robot's model: profiles, kinematics |
//! | [`posture`] | named poses (bundled or CSV files), as offsets from a robot's home |
//! | [`config`] | errors and parsing shared by the TOML files |
//! | [`spec`] | effect specs and parameter validation |
//! | [`host`] | the wasmtime plugin host: compile cache, sandbox, result checks |
//! | [`effects`] | the registry of loaded effects |
//! | [`chain`] | chains from TOML files, the command line or typed values, and running them |
//! | [`check`] | the generic checks every effect gets (`adverb check`) |
//! | [`golden`] | golden-signal test cases |
//! | [`plot`] | before/after SVG plots |
//! | [`figure`] | stick figures of robot poses (forward kinematics) as SVG |
//! | [`bundled`] | what the build compiled in: plugins, specs, robot profiles, motions, postures |

pub mod chain;
pub mod check;
pub mod config;
pub mod effects;
pub mod figure;
pub mod formats;
pub mod golden;
pub mod host;
pub mod plot;
pub mod posture;
pub mod robot;
pub mod spec;

pub use adverb_plugin::{Channel, Motion, Params, Value};

/// What the build compiled into the engine: plugins, specs, robot profiles, motions, postures.
pub mod bundled {
    include!(concat!(env!("OUT_DIR"), "/bundled.rs"));
}
