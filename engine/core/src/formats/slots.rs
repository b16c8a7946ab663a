//! What Heart-to-Heart CSV and Fusion `.scr` share: rows of one speed byte and one value per
//! servo slot, where 225 marks an unused slot, mapped to named joints through a robot profile.

use std::path::Path;

use super::FormatError;
use crate::robot::RobotProfile;
use crate::{Channel, Motion};

/// The value that marks a slot as unused ("hold home"); never an angle.
pub const UNUSED: f32 = 225.0;

/// The speed written for frames of a motion without speed bytes (the RCB-1 default).
pub const DEFAULT_SPEED: u8 = 4;

/// One keyframe as the files hold it.
pub struct SlotRow {
    pub speed: u8,
    pub values: Vec<f32>,
}

/// Builds a motion from slot rows: one channel per profile joint that is used (not 225) in at
/// least one row; a 225 in such a channel holds the home angle. `relative` values are offsets
/// from home. A file whose every slot is unused moves nothing: an error, not an empty motion.
pub fn to_motion(
    rows: &[SlotRow],
    robot: &RobotProfile,
    relative: bool,
    rate_hz: f64,
    path: &Path,
) -> Result<Motion, FormatError> {
    let mut channels = Vec::new();
    for joint in &robot.joints {
        if rows.iter().all(|r| r.values[joint.slot] == UNUSED) {
            continue;
        }
        let home = robot.home[joint.slot];
        let samples = rows
            .iter()
            .map(|r| match r.values[joint.slot] {
                UNUSED => home,
                v if relative => v + home,
                v => v,
            })
            .collect();
        channels.push(Channel {
            name: joint.name.clone(),
            samples,
        });
    }
    if channels.is_empty() {
        let why = "every slot is 225 (unused) in every row: the file moves no joint";
        return Err(FormatError::unrepresentable(path, why));
    }
    Ok(Motion {
        rate_hz,
        channels,
        speed: Some(rows.iter().map(|r| r.speed).collect()),
    })
}

/// The inverse of [`to_motion`]: whole degrees per slot, 225 for slots the motion does not drive.
pub fn from_motion(
    motion: &Motion,
    robot: &RobotProfile,
    relative: bool,
    path: &Path,
) -> Result<Vec<(u8, Vec<i32>)>, FormatError> {
    let mut slot_of = Vec::new();
    for channel in &motion.channels {
        let Some(joint) = robot.joint(&channel.name) else {
            return Err(FormatError::unrepresentable(
                path,
                format!(
                    "channel `{}` is not a joint of the {} profile",
                    channel.name, robot.name
                ),
            ));
        };
        slot_of.push(joint.slot);
    }
    let rows = (0..motion.frames())
        .map(|frame| {
            let mut values = vec![UNUSED as i32; robot.slots()];
            for (channel, &slot) in motion.channels.iter().zip(&slot_of) {
                let mut v = channel.samples[frame];
                if relative {
                    v -= robot.home[slot];
                }
                values[slot] = v.round() as i32;
            }
            let speed = motion.speed.as_ref().map_or(DEFAULT_SPEED, |s| s[frame]);
            (speed, values)
        })
        .collect();
    Ok(rows)
}

/// Parses a speed byte 0..7.
pub fn parse_speed(cell: &str, path: &Path, line: usize) -> Result<u8, FormatError> {
    match cell.trim().parse::<u8>() {
        Ok(s) if s <= 7 => Ok(s),
        _ => Err(FormatError::expected(
            path,
            line,
            "a speed byte 0..7",
            super::quote(cell),
        )),
    }
}
