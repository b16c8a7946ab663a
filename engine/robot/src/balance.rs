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

/// `motion`'s balance on `robot` entered as the performer enters a motion: blended into from
/// whatever came before (the rules' flow), so judged from its own first pose at rest rather
/// than from a jump out of home (`explain --lint`).
pub fn entered(motion: &Motion, robot: &RobotProfile) -> Result<BalanceReport, BalanceError> {
    let mass = robot.mass_model()?;
    if motion.frames() == 0 {
        return Ok(Frames::new(motion, robot, None, None, None)?.balance(&mass, &robot.home_pose()));
    }
    // The first pose as the player sends it (clamped), then the motion from there.
    let first = Frames::new(motion, robot, None, None, None)?
        .pose(0)
        .to_vec();
    let frames = Frames::new(motion, robot, Some(&first), None, None)?;
    Ok(frames.balance(&mass, &first))
}
