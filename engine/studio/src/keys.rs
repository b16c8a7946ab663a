//! Editing a verb: the keyframes of the motion on the bench, as the studio changes them. Each
//! function here is one edit of a [`Motion`] (a key's values and time, keys added, deleted,
//! pasted, a span stretched, a key's speed byte and duration); the session makes each one step
//! of the history. [`Keys`] is the edited motion as the editor keeps it (undo, the autosave).
//!
//! A key is a frame. Its time is its start ([`Motion::start_times`]); moving a key in time
//! changes the duration of the key before it and its own, so every other key stays where it is,
//! as in a graph editor. A motion at an even rate gets explicit durations the first time a key
//! moves in time.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use adverb_motion::robot::RobotProfile;
use adverb_motion::{Channel, Motion};

/// The closest two keys may be, seconds (and the shortest a key may last).
pub const MIN_KEY_S: f64 = 0.01;

/// The longest a key may last, seconds ([`adverb_limits::FRAME_S`]).
fn max_key_s() -> f64 {
    *adverb_limits::FRAME_S.end()
}

/// An edited motion, as the editor keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Keys {
    pub rate_hz: f64,
    /// Each channel's name and its value at every key.
    pub channels: Vec<(String, Vec<f32>)>,
    pub speed: Option<Vec<u8>>,
    pub durations: Option<Vec<f32>>,
}

impl Keys {
    pub fn of(m: &Motion) -> Keys {
        Keys {
            rate_hz: m.rate_hz,
            channels: m
                .channels
                .iter()
                .map(|c| (c.name.clone(), c.samples.clone()))
                .collect(),
            speed: m.speed.clone(),
            durations: m.durations.clone(),
        }
    }

    pub fn motion(&self) -> Motion {
        Motion {
            rate_hz: self.rate_hz,
            channels: self
                .channels
                .iter()
                .map(|(n, s)| Channel::new(n.clone(), s.clone()))
                .collect(),
            speed: self.speed.clone(),
            durations: self.durations.clone(),
        }
    }
}

/// Why an edit of the keys was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeyError {
    #[error("no key {frame}: the motion has {keys} (0 to {})", keys.saturating_sub(1))]
    NoKey { frame: usize, keys: usize },
    #[error("`{0}` is not a joint of the robot")]
    NotAJoint(String),
    #[error("{what} {value} is not a number")]
    NotFinite { what: String, value: f64 },
    #[error("a motion keeps at least one key")]
    LastKey,
    #[error("a key's speed byte is 0 (fastest) to {max}, not {speed}")]
    Speed { speed: u8, max: u8 },
    #[error("{0}")]
    Span(String),
    #[error(
        "the motion has {frames} frames, more than the {max} keys the studio edits one by one: \
         resample it to fewer frames first (the resample effect, then Save as a verb)"
    )]
    TooLong { frames: usize, max: usize },
}

/// The most frames a motion may have for its keys to be edited: each edit is one step of the
/// history, which keeps a copy of the motion per step.
pub const MAX_KEYS: usize = 1000;

/// Whether `m` is short enough to edit key by key.
pub fn editable(m: &Motion) -> Result<(), KeyError> {
    match m.frames() {
        n if n > MAX_KEYS => Err(KeyError::TooLong {
            frames: n,
            max: MAX_KEYS,
        }),
        _ => Ok(()),
    }
}

fn finite(what: &str, value: f64) -> Result<f64, KeyError> {
    match value.is_finite() {
        true => Ok(value),
        false => Err(KeyError::NotFinite {
            what: what.into(),
            value,
        }),
    }
}

fn key(m: &Motion, frame: usize) -> Result<usize, KeyError> {
    match frame < m.frames() {
        true => Ok(frame),
        false => Err(KeyError::NoKey {
            frame,
            keys: m.frames(),
        }),
    }
}

/// The channel of joint `name`, added (held at the robot's home at every key) when the motion
/// lacks it: a pose sets joints a motion did not move.
fn channel_mut<'m>(
    m: &'m mut Motion,
    name: &str,
    robot: &RobotProfile,
) -> Result<&'m mut Vec<f32>, KeyError> {
    if m.channel(name).is_none() {
        let joint = robot
            .joint(name)
            .ok_or_else(|| KeyError::NotAJoint(name.into()))?;
        let home = robot.home[joint.slot];
        let n = m.frames().max(1);
        // In the robot's slot order, as a pose is listed.
        let at = m
            .channels
            .iter()
            .position(|c| robot.joint(&c.name).is_some_and(|j| j.slot > joint.slot))
            .unwrap_or(m.channels.len());
        m.channels
            .insert(at, Channel::new(name.to_string(), vec![home; n]));
    }
    let c = m.channels.iter_mut().find(|c| c.name == name);
    Ok(&mut c.expect("added above").samples)
}

/// A joint's value as the robot can hold it: within its limits, and to `snap` degrees (the
/// servo's step) when given.
fn servo_value(robot: &RobotProfile, name: &str, v: f64, snap: Option<f64>) -> f32 {
    let v = match snap {
        Some(s) if s > 0.0 => (v / s).round() * s,
        _ => v,
    };
    match robot.joint(name) {
        Some(j) => (v as f32).clamp(j.min, j.max),
        None => v as f32,
    }
}

/// Sets joint values of key `frame` (clamped to the joints' limits, snapped to `snap`).
pub fn set_values(
    m: &mut Motion,
    frame: usize,
    values: &BTreeMap<String, f64>,
    robot: &RobotProfile,
    snap: Option<f64>,
) -> Result<(), KeyError> {
    let frame = key(m, frame)?;
    for (name, &v) in values {
        let v = servo_value(robot, name, finite(name, v)?, snap);
        channel_mut(m, name, robot)?[frame] = v;
    }
    Ok(())
}

/// Gives `m` explicit durations (an even-rate motion's are `1 / rate_hz` each).
fn durations_mut(m: &mut Motion) -> &mut Vec<f32> {
    let n = m.frames();
    let each = (1.0 / m.rate_hz) as f32;
    m.durations.get_or_insert_with(|| vec![each; n])
}

/// Moves key `frame` to time `t` (seconds), between its neighbours: the keys around it stay
/// where they are. The first key starts the motion and stays at 0. Returns the time it took.
pub fn move_key(m: &mut Motion, frame: usize, t: f64) -> Result<f64, KeyError> {
    let frame = key(m, frame)?;
    let t = finite("time", t)?;
    if frame == 0 {
        return Ok(0.0);
    }
    let starts = m.start_times();
    let lo = starts[frame - 1] + MIN_KEY_S;
    let hi = match starts.get(frame + 1) {
        Some(&next) => next - MIN_KEY_S,
        None => starts[frame - 1] + max_key_s(),
    };
    let t = t.clamp(lo, hi.max(lo));
    let moved = t - starts[frame];
    if moved == 0.0 {
        return Ok(t);
    }
    let d = durations_mut(m);
    d[frame - 1] = (t - starts[frame - 1]) as f32;
    if frame + 1 < d.len() {
        d[frame] = (starts[frame + 1] - t) as f32;
    }
    Ok(t)
}

/// The motion's pose at time `t`: between two keys, each joint linearly between them (as the
/// plots draw it); past the last key, the last.
pub fn pose_at(m: &Motion, t: f64) -> BTreeMap<String, f64> {
    let starts = m.start_times();
    let n = m.frames();
    if n == 0 {
        return BTreeMap::new();
    }
    let i = starts.partition_point(|&s| s <= t).saturating_sub(1);
    let w = match starts.get(i + 1) {
        Some(&next) if next > starts[i] => ((t - starts[i]) / (next - starts[i])).clamp(0.0, 1.0),
        _ => 0.0,
    };
    m.channels
        .iter()
        .map(|c| {
            let a = f64::from(c.samples[i]);
            let b = f64::from(c.samples[(i + 1).min(n - 1)]);
            (c.name.clone(), a + (b - a) * w)
        })
        .collect()
}

/// The key that starts at `t` (within a millisecond), if one does.
pub fn key_at(m: &Motion, t: f64) -> Option<usize> {
    m.start_times().iter().position(|&s| (s - t).abs() < 1e-3)
}

/// Adds a key at time `t` holding the motion's pose there with `values` over it, or sets the
/// key that starts at `t`. The key it splits keeps its start; the new one lasts the rest of it
/// (past the end, the last key lasts until `t`). Returns the key's index.
pub fn add_key(
    m: &mut Motion,
    t: f64,
    values: &BTreeMap<String, f64>,
    robot: &RobotProfile,
    snap: Option<f64>,
) -> Result<usize, KeyError> {
    let t = finite("time", t)?.max(0.0);
    if let Some(k) = key_at(m, t) {
        set_values(m, k, values, robot, snap)?;
        return Ok(k);
    }
    if m.frames() == 0 {
        return Err(KeyError::Span("the motion has no keys to add to".into()));
    }
    editable(m)?;
    if m.frames() >= MAX_KEYS {
        return Err(KeyError::TooLong {
            frames: m.frames() + 1,
            max: MAX_KEYS,
        });
    }
    let pose = pose_at(m, t);
    let starts = m.start_times();
    let i = starts.partition_point(|&s| s <= t).saturating_sub(1);
    let at = i + 1;
    if t - starts[i] < MIN_KEY_S || starts.get(at).is_some_and(|&s| s - t < MIN_KEY_S) {
        return Err(KeyError::Span(format!(
            "a key at {t:.3} s would be closer than {MIN_KEY_S} s to the next one"
        )));
    }
    let last = at == m.frames();
    let d = durations_mut(m);
    let rest = if last {
        d[i]
    } else {
        (f64::from(d[i]) - (t - starts[i])) as f32
    };
    d[i] = ((t - starts[i]).min(max_key_s())) as f32;
    d.insert(at, rest);
    for c in &mut m.channels {
        c.samples.insert(at, pose[&c.name] as f32);
    }
    if let Some(s) = &mut m.speed {
        let byte = s[i];
        s.insert(at, byte);
    }
    set_values(m, at, values, robot, snap)?;
    Ok(at)
}

/// Deletes keys `frames`; each one's time goes to the key before it, so the keys after keep
/// their times (deleting the first key moves the rest earlier by its duration).
pub fn delete_keys(m: &mut Motion, frames: &[usize]) -> Result<(), KeyError> {
    let mut frames: Vec<usize> = frames.to_vec();
    frames.sort_unstable();
    frames.dedup();
    for &f in &frames {
        key(m, f)?;
    }
    if frames.len() >= m.frames() {
        return Err(KeyError::LastKey);
    }
    for &f in frames.iter().rev() {
        let d = durations_mut(m);
        let gone = d.remove(f);
        // The key before takes the deleted one's time, unless it was the last (then the end
        // comes earlier) or the first (then every later key does).
        if f > 0 && f < d.len() {
            d[f - 1] += gone;
        }
        for c in &mut m.channels {
            c.samples.remove(f);
        }
        if let Some(s) = &mut m.speed {
            s.remove(f);
        }
    }
    Ok(())
}

/// Scales the time between key `from` and key `to` (`to` after `from`) by `factor`: the keys
/// inside keep their places relative to the span, and the keys after it move with its end.
pub fn stretch(m: &mut Motion, from: usize, to: usize, factor: f64) -> Result<(), KeyError> {
    key(m, from)?;
    key(m, to)?;
    let factor = finite("factor", factor)?;
    if to <= from {
        return Err(KeyError::Span(format!(
            "a span runs from a key to a later one, not from {from} to {to}"
        )));
    }
    if factor <= 0.0 {
        return Err(KeyError::Span(format!(
            "a span is stretched by a factor above 0, not {factor}"
        )));
    }
    let d = durations_mut(m);
    for x in &mut d[from..to] {
        *x = (f64::from(*x) * factor).clamp(MIN_KEY_S, max_key_s()) as f32;
    }
    Ok(())
}

/// Sets key `frame`'s speed byte (0 fastest .. 7 slowest; the motion gets a speed column, 4
/// elsewhere, when it had none) and/or its duration in seconds.
pub fn set_timing(
    m: &mut Motion,
    frame: usize,
    speed: Option<u8>,
    duration_s: Option<f64>,
) -> Result<(), KeyError> {
    let frame = key(m, frame)?;
    if let Some(speed) = speed {
        let max = adverb_motion::robot::SLOWEST_SPEED;
        if speed > max {
            return Err(KeyError::Speed { speed, max });
        }
        let n = m.frames();
        m.speed.get_or_insert_with(|| vec![4; n])[frame] = speed;
    }
    if let Some(s) = duration_s {
        let s = finite("duration", s)?.clamp(MIN_KEY_S, max_key_s());
        durations_mut(m)[frame] = s as f32;
    }
    Ok(())
}

/// One key of a clipboard: its time after the clipboard's first key, and its values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClipKey {
    pub dt: f64,
    pub values: BTreeMap<String, f64>,
}

/// Pastes copied keys from time `t` on: each at `t + dt`, setting the key that starts there or
/// adding one. Returns the keys' indices.
pub fn paste(
    m: &mut Motion,
    t: f64,
    keys: &[ClipKey],
    robot: &RobotProfile,
    snap: Option<f64>,
) -> Result<Vec<usize>, KeyError> {
    let t = finite("time", t)?;
    let mut times = Vec::new();
    for k in keys {
        add_key(m, t + finite("dt", k.dt)?, &k.values, robot, snap)?;
        times.push(t + k.dt);
    }
    Ok(times.iter().filter_map(|&t| key_at(m, t)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three keys of the neck: 90 at 0 s, 60 at 0.25 s, 120 at 0.5 s (4 Hz).
    fn neck() -> Motion {
        Motion::new(4.0, vec![Channel::new("neck", vec![90.0, 60.0, 120.0])])
    }

    fn one(name: &str, v: f64) -> BTreeMap<String, f64> {
        BTreeMap::from([(name.to_string(), v)])
    }

    #[test]
    fn a_key_set_is_clamped_to_the_joint_and_snapped_to_whole_degrees() {
        let robot = RobotProfile::khr1();
        let mut m = neck();
        set_values(&mut m, 1, &one("neck", 70.4), &robot, Some(1.0)).unwrap();
        assert_eq!(m.channels[0].samples, [90.0, 70.0, 120.0]);
        let max = robot.joint("neck").unwrap().max;
        set_values(&mut m, 1, &one("neck", 900.0), &robot, None).unwrap();
        assert_eq!(m.channels[0].samples[1], max);
        // A joint the motion did not move joins it, at home elsewhere.
        set_values(&mut m, 2, &one("left_elbow", 45.0), &robot, None).unwrap();
        let home = robot.home[robot.joint("left_elbow").unwrap().slot];
        assert_eq!(m.channel("left_elbow").unwrap().samples, [home, home, 45.0]);
        // Slot order: the left elbow (slot 2) before the neck (slot 3).
        assert_eq!(m.channels[0].name, "left_elbow");
        assert!(set_values(&mut m, 3, &one("neck", 1.0), &robot, None).is_err());
        assert!(set_values(&mut m, 0, &one("tail", 1.0), &robot, None).is_err());
        assert!(set_values(&mut m, 0, &one("neck", f64::NAN), &robot, None).is_err());
    }

    #[test]
    fn moving_a_key_in_time_leaves_the_other_keys_where_they_are() {
        let mut m = neck();
        assert_eq!(move_key(&mut m, 1, 0.4).unwrap(), 0.4);
        let starts = m.start_times();
        assert!((starts[1] - 0.4).abs() < 1e-6 && (starts[2] - 0.5).abs() < 1e-6);
        // Not past a neighbour, and the first key stays at 0.
        let t = move_key(&mut m, 1, 9.0).unwrap();
        assert!((t - (0.5 - MIN_KEY_S)).abs() < 1e-6, "{t}");
        assert_eq!(move_key(&mut m, 0, 0.2).unwrap(), 0.0);
        // The last key moves the end.
        move_key(&mut m, 2, 1.0).unwrap();
        assert!((m.duration_s() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_key_added_between_two_holds_the_line_between_them() {
        let robot = RobotProfile::khr1();
        let mut m = neck();
        let k = add_key(&mut m, 0.125, &BTreeMap::new(), &robot, None).unwrap();
        assert_eq!(k, 1);
        // Halfway from 90 to 60: 75; the times of the old keys unchanged.
        assert_eq!(m.channels[0].samples, [90.0, 75.0, 60.0, 120.0]);
        let starts = m.start_times();
        let want = [0.0, 0.125, 0.25, 0.5];
        for (s, w) in starts.iter().zip(want) {
            assert!((s - w).abs() < 1e-6, "{starts:?}");
        }
        // At an existing key's time it sets that key.
        assert_eq!(
            add_key(&mut m, 0.25, &one("neck", 50.0), &robot, None),
            Ok(2)
        );
        assert_eq!(m.frames(), 4);
        // Past the end: the last key lasts until it.
        let k = add_key(&mut m, 1.0, &one("neck", 100.0), &robot, None).unwrap();
        assert_eq!(k, 4);
        assert!((m.duration_s() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn deleted_keys_leave_the_later_keys_at_their_times() {
        let mut m = neck();
        delete_keys(&mut m, &[1]).unwrap();
        assert_eq!(m.channels[0].samples, [90.0, 120.0]);
        assert!((m.start_times()[1] - 0.5).abs() < 1e-6);
        assert_eq!(delete_keys(&mut m, &[0, 1]), Err(KeyError::LastKey));
        let mut m = neck();
        delete_keys(&mut m, &[2]).unwrap();
        assert_eq!(m.frames(), 2);
        assert!((m.duration_s() - 0.25).abs() < 1e-6);
    }

    #[test]
    fn a_stretched_span_moves_the_keys_after_it() {
        let mut m = neck();
        stretch(&mut m, 0, 1, 2.0).unwrap();
        let starts = m.start_times();
        assert!((starts[1] - 0.5).abs() < 1e-6 && (starts[2] - 0.75).abs() < 1e-6);
        assert!(stretch(&mut m, 1, 1, 2.0).is_err());
        assert!(stretch(&mut m, 0, 2, 0.0).is_err());
    }

    #[test]
    fn a_key_has_a_speed_byte_and_a_duration() {
        let mut m = neck();
        set_timing(&mut m, 1, Some(2), Some(0.5)).unwrap();
        assert_eq!(m.speed, Some(vec![4, 2, 4]));
        assert!((m.start_times()[2] - 0.75).abs() < 1e-6);
        assert!(set_timing(&mut m, 1, Some(8), None).is_err());
    }

    #[test]
    fn pasted_keys_land_at_the_cursor_with_their_spacing() {
        let robot = RobotProfile::khr1();
        let mut m = neck();
        let clip = [
            ClipKey {
                dt: 0.0,
                values: one("neck", 70.0),
            },
            ClipKey {
                dt: 0.125,
                values: one("neck", 80.0),
            },
        ];
        let at = paste(&mut m, 0.25, &clip, &robot, None).unwrap();
        assert_eq!(at, [1, 2]);
        assert_eq!(m.channels[0].samples, [90.0, 70.0, 80.0, 120.0]);
    }

    #[test]
    fn the_editor_keeps_a_motion_as_it_was() {
        let mut m = neck();
        m.speed = Some(vec![1, 2, 3]);
        m.durations = Some(vec![0.1, 0.2, 0.3]);
        assert_eq!(Keys::of(&m).motion(), m);
    }
}
