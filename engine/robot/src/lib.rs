//! adverb's robot I/O: everything that talks to a KHR-1 or pretends to be one.
//!
//! | module | holds |
//! |---|---|
//! | [`rcb1`] | the RCB-1 protocol: every command and reply, both directions of the wire format |
//! | [`driver`] | the serial driver: one request, one checked reply, retries, reconnects |
//! | [`line`] | where the robot is (a device or the in-process simulator) and opening it |
//! | [`sim`] | the two-board simulator behind a pseudo-terminal, with injectable line faults |
//! | [`player`] | streaming a motion's frames on a deadline clock, with joint and velocity limits |
//! | [`performer`] | a background thread that plays cue after cue (for the interactive robot) |
//! | [`clock`] | the sleep-until-deadline clock both use |
//!
//! The robot's model (profiles, postures, kinematics) lives in [`adverb_motion::robot`]; this
//! crate only moves bytes and time.

pub mod clock;
pub mod driver;
pub mod dynamixel;
pub mod line;
pub mod performer;
pub mod player;
mod pty;
pub mod rcb1;
pub mod sim;
