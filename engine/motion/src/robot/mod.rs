//! The robot's model: robot profiles (channel maps, home pose, joint and velocity limits),
//! kinematics, and robots described by URDF. Postures (the `posture` module) are motion files over a profile; talking to the
//! robot is `adverb-robot`'s job.

pub mod balance;
pub mod body;
pub mod kinematics;
pub mod mirror;
mod profile;
pub mod servo_map;
pub mod urdf;

pub use profile::{
    ClampReport, Clamped, Joint, RobotProfile, SERVO_RANGE_DEG, SLOWEST_SPEED, Timing,
};
