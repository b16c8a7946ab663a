//! The robot layer. For now: robot profiles (channel maps, home pose, joint and velocity limits).

mod profile;

pub use profile::{ClampReport, Joint, RobotProfile};
