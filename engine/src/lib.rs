//! adverb: expressive motion for a small humanoid robot.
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
//! | [`robot`] | robot profiles, the RCB-1 protocol and driver, the simulator, the player, kinematics |
//! | [`spec`] | effect specs and parameter validation |
//! | [`host`] | the wasmtime plugin host: compile cache, sandbox, result checks |
//! | [`effects`] | the registry of loaded effects, and running chains |
//! | [`chain`] | chains from TOML files or the command line |
//! | [`dialogue`] | the AIML interpreter and its sessions |
//! | [`cognition`] | emotions, interaction rules (TOML), person memory (SQLite) |
//! | [`chat`] | the interactive robot: dialogue, cognition and motion in one session |
//! | [`golden`] | golden-signal test cases |
//! | `vision` | face detection and recognition with OpenCV (the `vision` feature) |
//! | [`plot`] | before/after SVG plots |
//! | [`figure`] | stick figures of robot poses (forward kinematics) as SVG |

pub mod chain;
pub mod chat;
pub mod cognition;
pub mod config;
pub mod dialogue;
pub mod effects;
pub mod figure;
pub mod formats;
pub mod golden;
pub mod host;
pub mod plot;
pub mod robot;
pub mod spec;
#[cfg(feature = "vision")]
pub mod vision;

pub use adverb_plugin::{Channel, Motion, Params, Value};

/// What the build compiled into the engine: plugins, specs and robot profiles.
pub mod bundled {
    include!(concat!(env!("OUT_DIR"), "/bundled.rs"));
}
