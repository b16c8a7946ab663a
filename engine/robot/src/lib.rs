//! adverb's robot I/O: everything that talks to a robot's servos (the KHR-1's RCB-1 boards, a
//! robot file's Dynamixel buses) or pretends to be them.
//!
//! | module | holds |
//! |---|---|
//! | [`rcb1`] | the RCB-1 protocol: every command and reply, both directions of the wire format |
//! | [`driver`] | the serial driver: one request, one checked reply, retries, reconnects |
//! | [`line`] | where the robot is (a device, one a bus, or a simulator in this process), opening it, and the [`line::Output`] that plays poses on boards or buses |
//! | [`dynamixel`] | Dynamixel Protocol 1.0 and 2.0: packets, models, the bus driver, simulated buses, a robot file's servos |
//! | [`sim`] | the two-board simulator behind a pseudo-terminal, with injectable line faults |
//! | [`player`] | streaming a motion's frames on a deadline clock, with joint and velocity limits |
//! | [`performer`] | a background thread that plays cue after cue (for the interactive robot) |
//! | [`clock`] | the sleep-until-deadline clock both use |
//! | [`balance`] | a motion's balance as the player's frames play it (centre of mass, zero-moment point) |
//!
//! The robot's model (profiles, postures, kinematics) lives in [`adverb_motion::robot`]; this
//! crate only moves bytes and time.

pub mod balance;
pub mod clock;
pub mod driver;
pub mod dynamixel;
pub mod line;
pub mod performer;
pub mod player;
mod pty;
pub mod rcb1;
pub mod sim;
