//! The robot layer. For now: robot profiles (channel maps, home pose, joint and velocity
//! limits) and postures.

mod posture;
mod profile;

pub use posture::Posture;
pub use profile::{ClampReport, Joint, RobotProfile};
