//! A motion's balance as the robot plays it: the player's frames (clamped, rounded for the
//! line, stretched by the velocity limit) judged by the robot's mass model, so the times and
//! accelerations are the ones the servos will make.

use adverb_motion::Motion;
use adverb_motion::robot::RobotProfile;
use adverb_motion::robot::balance::{BalanceReport, MassModel, NoBalance};

use crate::player::{Frames, PlayError};

/// Why a played motion's balance could not be worked out.
#[derive(Debug, thiserror::Error)]
pub enum BalanceError {
    /// The robot has no mass model or soles.
    #[error(transparent)]
    NoBalance(#[from] NoBalance),
    /// The motion cannot be played on the robot.
    #[error(transparent)]
    Play(#[from] PlayError),
}

impl Frames {
    /// Balance at each of these frames, played from `start` (degrees by slot) by `mass`'s robot.
    pub fn balance(&self, mass: &MassModel, start: &[f32]) -> BalanceReport {
        // A pose is reached when its frame's time is over.
        let times: Vec<f64> = self
            .starts()
            .iter()
            .zip(&self.durations)
            .map(|(start, d)| start + d)
            .collect();
        mass.report(self.poses(), &times, start)
    }
}

/// `motion`'s balance on `robot`, played from home as `adverb play` would.
pub fn played(motion: &Motion, robot: &RobotProfile) -> Result<BalanceReport, BalanceError> {
    let mass = robot.mass_model()?;
    let home = robot.home_pose();
    let frames = Frames::new(motion, robot, Some(&home), None, None)?;
    Ok(frames.balance(&mass, &home))
}
