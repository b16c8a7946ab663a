//! adverb's motion model: everything about a motion that needs no plugin host.
//!
//! A basic keyframe motion (a *verb*: wave, greet, push-ups) is a [`Motion`]: named joint
//! signals at one frame rate. This crate reads and writes motions, knows the robot they are for
//! (its [`robot::RobotProfile`]: channel map, home, joint limits, timing, kinematics), turns
//! postures into offsets, and draws motions and poses. It does not depend on wasmtime, so
//! whatever only reads, writes, plays or draws motions (the robot layer) builds without the
//! plugin host or the plugin build; the effects themselves are `adverb-core`.
//!
//! | module | holds |
//! |---|---|
//! | [`blend`] | cross-fading two results of one motion (a change of chain) |
//! | [`formats`] | adverb CSV, Heart-to-Heart CSV, Fusion `.scr`, BVH |
//! | [`robot`] | the robot's model: profiles, kinematics, timing |
//! | [`posture`] | named poses (bundled or CSV files), as offsets from a robot's home |
//! | [`config`] | errors and parsing shared by adverb's TOML files |
//! | [`plot`] | before/after SVG plots |
//! | [`figure`] | stick figures of robot poses (forward kinematics) as SVG |
//! | [`bundled`] | what the build compiled in: robot profiles, motions, postures |

pub mod blend;
pub mod config;
pub mod figure;
pub mod formats;
pub mod plot;
pub mod posture;
pub mod retarget;
pub mod robot;

pub use adverb_plugin::{Channel, Motion, extent};

/// What the build compiled in: robot profiles, motions, postures.
pub mod bundled {
    include!(concat!(env!("OUT_DIR"), "/bundled.rs"));
}
