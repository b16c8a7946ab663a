//! The robot layer: robot profiles (channel maps, home pose, joint and velocity limits),
//! postures, the RCB-1 protocol and serial driver, the KHR-1 simulator, the player, and
//! kinematics.

pub mod clock;
pub mod driver;
pub mod kinematics;
pub mod performer;
pub mod player;
mod posture;
mod profile;
pub mod rcb1;
pub mod sim;

pub use posture::Posture;
pub use profile::{ClampReport, Joint, RobotProfile};
