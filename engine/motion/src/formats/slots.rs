//! What Heart-to-Heart CSV and Fusion `.scr` share: rows of one speed byte and one value per
//! servo slot, where 225 marks an unused slot, mapped to named joints through a robot profile.
//!
//! Both are keyframe formats: each row takes as long as the boards need to reach it, so a read
//! motion carries per-frame durations (a script's `wait`, else the profile's timing model).

use std::path::Path;

use super::FormatError;
use super::csv::DEFAULT_RATE_HZ;
use crate::robot::{RobotProfile, SERVO_RANGE_DEG, SLOWEST_SPEED};
use crate::{Channel, Motion};

/// The value that marks a slot as unused ("hold home"); never an angle.
pub const UNUSED: f32 = 225.0;

/// The speed written for frames of a motion without speed bytes (the RCB-1 default).
pub const DEFAULT_SPEED: u8 = 4;

/// One keyframe as the files hold it.
pub struct SlotRow {
    /// The 1-based line it is on, for warnings.
    pub line: usize,
    pub speed: u8,
    pub values: Vec<f32>,
    /// Seconds the file says the row takes (a `.scr` `wait`), if it says.
    pub wait: Option<f32>,
}

/// How many out-of-range values a warning lists by place.
const LISTED: usize = 5;

/// Builds a motion from slot rows: one channel per profile joint that is used (not 225) in at
/// least one row; a 225 in such a channel holds the home angle. `relative` values are offsets
/// from home. Angles outside the RCB-1's 0..180 are clamped as the board clamps them, and the
/// warning says how many and where. A file whose every slot is unused moves nothing: an error.
pub fn to_motion(
    rows: &[SlotRow],
    robot: &RobotProfile,
    relative: bool,
    path: &Path,
) -> Result<(Motion, Option<String>), FormatError> {
    let (lo, hi) = SERVO_RANGE_DEG;
    let mut outside = Vec::new();
    let mut channels = Vec::new();
    for joint in &robot.joints {
        if rows.iter().all(|r| r.values[joint.slot] == UNUSED) {
            continue;
        }
        let home = robot.home[joint.slot];
        let samples = rows
            .iter()
            .map(|r| {
                let v = match r.values[joint.slot] {
                    UNUSED => home,
                    v if relative => v + home,
                    v => v,
                };
                if !(lo..=hi).contains(&v) {
                    outside.push(format!("line {} slot {} ({v})", r.line, joint.slot));
                }
                v.clamp(lo, hi)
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
    let mut motion = Motion::new(DEFAULT_RATE_HZ, channels);
    motion.speed = Some(rows.iter().map(|r| r.speed).collect());
    let model = robot.keyframe_durations(&motion);
    let durations: Vec<f32> = rows
        .iter()
        .zip(model)
        .map(|(r, m)| r.wait.unwrap_or(m))
        .collect();
    let total: f64 = durations.iter().map(|&d| f64::from(d)).sum();
    // The mean rate, for tools that read only the rate; the durations are the timing.
    motion.rate_hz = (rows.len() as f64 / total).clamp(
        *adverb_limits::RATE_HZ.start(),
        *adverb_limits::RATE_HZ.end(),
    );
    motion.durations = Some(durations);
    let warning = (!outside.is_empty()).then(|| {
        let more = outside.len().saturating_sub(LISTED);
        format!(
            "{}: {} angles outside the RCB-1's {lo}..{hi} clamped as the board clamps them: {}{}",
            path.display(),
            outside.len(),
            outside[..outside.len().min(LISTED)].join(", "),
            if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            }
        )
    });
    Ok((motion, warning))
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

/// Parses a speed byte 0..=[`SLOWEST_SPEED`] (the one reader of them: adverb CSV's `speed`
/// column, H2H and `.scr`).
pub fn parse_speed(cell: &str, path: &Path, line: usize) -> Result<u8, FormatError> {
    match cell.trim().parse::<u8>() {
        Ok(s) if s <= SLOWEST_SPEED => Ok(s),
        _ => Err(FormatError::expected(
            path,
            line,
            format!("a speed byte 0..{SLOWEST_SPEED}"),
            super::quote(cell),
        )),
    }
}
