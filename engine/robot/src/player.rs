//! The player: turns a motion into safe servo frames and streams them on a steady clock.
//!
//! [`Frames::new`] maps named channels to the robot's slots (unused slots hold home), clamps to
//! the joint limits, and keeps every frame's change within the profile's max velocity by
//! stretching the frame's time, never by sending less than the pose (a keyframe that is not
//! reached is a walk that falls over). Each frame lasts its motion's duration (`1 / rate` for an
//! evenly timed motion). [`play`] sends frame *i* at the sum of the durations before it
//! (deadlines, so lateness never accumulates into drift), measures how late each send started,
//! and returns when the last frame's time is over.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::clock::sleep_until;
use crate::driver::{Driver, DriverError};
use crate::rcb1;
use adverb_motion::Motion;
use adverb_motion::robot::{ClampReport, RobotProfile};

/// Servo frames ready to send: whole degrees for every slot, inside every limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    /// Every slot of every board, per frame.
    pub slots: Vec<Vec<u8>>,
    /// The RCB-1 speed byte per frame.
    pub speed: Vec<u8>,
    /// How long each frame lasts, seconds (stretched where the velocity limit needs it).
    pub durations: Vec<f64>,
    /// What the joint limits changed: which joint, how many samples, how far.
    pub clamped: ClampReport,
    /// Frames the velocity limit made longer.
    pub stretched: usize,
    /// The time those frames gained, seconds in all.
    pub stretched_s: f64,
}

/// Why a motion cannot be played.
#[derive(Debug, thiserror::Error)]
pub enum PlayError {
    /// A channel the robot does not have.
    #[error("channel `{channel}` is not a joint of the {robot} (joints: {known})")]
    UnknownChannel {
        channel: String,
        robot: String,
        known: String,
    },
    /// A bad speed or rate.
    #[error("{0}")]
    Invalid(String),
    /// The line failed before or during the motion. Frames before `frame` were sent.
    #[error("stopped at frame {frame} of {frames}: {source}")]
    Line {
        frame: usize,
        frames: usize,
        #[source]
        source: DriverError,
    },
}

impl Frames {
    /// Safe frames for `motion` on `robot`, starting from `start` (the pose the robot is in, one
    /// value per slot), or with no velocity limit when `start` is `None` (keyframes stored in
    /// board memory, which the board paces by their speed byte). `speed` overrides the motion's
    /// speed bytes (default: the RCB-1's 4); `rate_hz` overrides its timing with an even rate.
    pub fn new(
        motion: &Motion,
        robot: &RobotProfile,
        start: Option<&[u8]>,
        speed: Option<u8>,
        rate_hz: Option<f64>,
    ) -> Result<Frames, PlayError> {
        let range = adverb_limits::RATE_HZ;
        if let Some(rate_hz) = rate_hz.filter(|r| !range.contains(r)) {
            // Outside it a frame period overflows the clock (1e-19 Hz) or rounds to nothing.
            return Err(PlayError::Invalid(format!(
                "frame rate {rate_hz:?} Hz is outside {}..={} Hz",
                range.start(),
                range.end()
            )));
        }
        if let Some(s) = speed.filter(|&s| s > rcb1::SLOWEST_SPEED) {
            let slowest = rcb1::SLOWEST_SPEED;
            return Err(PlayError::Invalid(format!(
                "speed {s} is outside 0..={slowest}"
            )));
        }
        let home = robot.home_positions();
        let limited = start.is_some();
        let start = start.unwrap_or(&home);
        if start.len() != robot.slots() {
            return Err(PlayError::Invalid(format!(
                "start pose has {} slots, the {} has {}",
                start.len(),
                robot.name,
                robot.slots()
            )));
        }
        let mut columns = Vec::new();
        for channel in &motion.channels {
            let Some(joint) = robot.joint(&channel.name) else {
                return Err(PlayError::UnknownChannel {
                    channel: channel.name.clone(),
                    robot: robot.name.clone(),
                    known: robot
                        .joints
                        .iter()
                        .map(|j| j.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            };
            columns.push((joint, &channel.samples));
        }
        let clamp_report = robot.clamp_report(motion);
        let mut prev: Vec<u8> = start.to_vec();
        // A slot outside its joint's limits at the start is first brought inside them.
        for joint in &robot.joints {
            prev[joint.slot] = clamp_to(prev[joint.slot] as f32, joint.min, joint.max);
        }
        let mut frames = Frames {
            slots: Vec::with_capacity(motion.frames()),
            speed: Vec::with_capacity(motion.frames()),
            durations: Vec::with_capacity(motion.frames()),
            clamped: clamp_report,
            stretched: 0,
            stretched_s: 0.0,
        };
        let velocity = f64::from(robot.max_velocity_dps);
        for i in 0..motion.frames() {
            // Unused slots and joints the motion does not drive hold home.
            let mut target = home.clone();
            for (joint, samples) in &columns {
                target[joint.slot] = clamp_to(samples[i], joint.min, joint.max);
            }
            let planned = rate_hz.map_or_else(|| motion.frame_s(i), |r| 1.0 / r);
            let mut duration = planned;
            if limited {
                let largest = robot
                    .joints
                    .iter()
                    .map(|j| target[j.slot].abs_diff(prev[j.slot]))
                    .max()
                    .unwrap_or(0);
                let needed = f64::from(largest) / velocity;
                if needed > planned {
                    duration = needed;
                    frames.stretched += 1;
                    frames.stretched_s += needed - planned;
                }
            }
            let byte = speed
                .or_else(|| motion.speed.as_ref().map(|s| s[i].min(rcb1::SLOWEST_SPEED)))
                .unwrap_or(adverb_motion::formats::DEFAULT_SPEED);
            frames.speed.push(byte);
            frames.durations.push(duration);
            frames.slots.push(target.clone());
            prev = target;
        }
        Ok(frames)
    }

    /// When each frame is sent, seconds from the first.
    pub fn starts(&self) -> Vec<f64> {
        let mut t = 0.0;
        self.durations
            .iter()
            .map(|d| {
                let start = t;
                t += d;
                start
            })
            .collect()
    }

    /// How long the whole motion takes, the last frame's time included, seconds.
    pub fn total_s(&self) -> f64 {
        self.durations.iter().sum()
    }

    /// What the limits did, for the user: `None` when nothing was clamped or stretched.
    pub fn adjustments(&self, robot: &RobotProfile) -> Option<String> {
        let mut parts = Vec::new();
        if self.clamped.total() > 0 {
            parts.push(self.clamped.to_string());
        }
        if self.stretched > 0 {
            parts.push(format!(
                "{} frames slowed to the {} °/s velocity limit (+{:.3} s in all; every pose is \
                 still reached)",
                self.stretched, robot.max_velocity_dps, self.stretched_s
            ));
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }

    /// How many frames.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// True for a motion of no frames.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
}

/// Rounds to whole degrees inside `min..=max` (NaN goes to the middle of the range; the engine's
/// result checks keep NaN out, this is the last line of defence).
fn clamp_to(v: f32, min: f32, max: f32) -> u8 {
    let v = if v.is_nan() { (min + max) / 2.0 } else { v };
    v.clamp(min, max).round().clamp(min.ceil(), max.floor()) as u8
}

/// How the streaming went.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayReport {
    /// Frames sent.
    pub frames: usize,
    /// True when the stop flag ended the motion early.
    pub interrupted: bool,
    /// Mean time between the starts of consecutive frames.
    pub mean_period: Duration,
    /// From the first send to the end of the last frame's time.
    pub played: Duration,
    /// Median lateness of a frame's start against its deadline.
    pub p50_late: Duration,
    /// 99th-percentile lateness.
    pub p99_late: Duration,
    /// Worst lateness.
    pub max_late: Duration,
    /// Retries the driver needed.
    pub retries: u64,
}

impl std::fmt::Display for PlayReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ms = |d: Duration| d.as_secs_f64() * 1000.0;
        write!(
            f,
            "{} frames in {:.3} s{}, mean period {:.3} ms, lateness p50 {:.3} ms, p99 {:.3} ms, \
             max {:.3} ms, {} retries",
            self.frames,
            self.played.as_secs_f64(),
            if self.interrupted {
                " (interrupted)"
            } else {
                ""
            },
            ms(self.mean_period),
            ms(self.p50_late),
            ms(self.p99_late),
            ms(self.max_late),
            self.retries
        )
    }
}

/// Streams `frames` to the robot, one frame per period, until done or `stop` is set (the
/// robot then holds the last pose sent). `unpaced` sends as fast as the line allows (the
/// throughput benchmark).
pub fn play(
    driver: &mut Driver,
    frames: &Frames,
    stop: &AtomicBool,
    unpaced: bool,
) -> Result<PlayReport, PlayError> {
    let starts_s = frames.starts();
    let retries_before = driver.stats().retries;
    let mut late = Vec::with_capacity(frames.len());
    let mut starts = Vec::with_capacity(frames.len());
    let mut interrupted = false;
    let t0 = Instant::now();
    for (i, (slots, &speed)) in frames.slots.iter().zip(&frames.speed).enumerate() {
        if stop.load(Ordering::Relaxed) {
            interrupted = true;
            break;
        }
        let deadline = t0 + Duration::from_secs_f64(starts_s[i]);
        if !unpaced {
            sleep_until(deadline);
        }
        let now = Instant::now();
        late.push(now.saturating_duration_since(deadline));
        starts.push(now);
        driver
            .set_positions(slots, speed)
            .map_err(|source| PlayError::Line {
                frame: i,
                frames: frames.len(),
                source,
            })?;
    }
    if !unpaced && !interrupted {
        // The last pose is reached when its time is over.
        sleep_until(t0 + Duration::from_secs_f64(frames.total_s()));
    }
    let played = t0.elapsed();
    late.sort();
    let pick = |q: f64| {
        late.get(((late.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or_default()
    };
    let mean_period = match starts.len() {
        0 | 1 => Duration::ZERO,
        n => (starts[n - 1] - starts[0]) / (n as u32 - 1),
    };
    Ok(PlayReport {
        frames: starts.len(),
        interrupted,
        mean_period,
        played,
        p50_late: pick(0.5),
        p99_late: pick(0.99),
        max_late: late.last().copied().unwrap_or_default(),
        retries: driver.stats().retries - retries_before,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use adverb_motion::Channel;

    #[test]
    fn frames_clamp_hold_home_and_stretch_time_for_velocity() {
        let mut robot = RobotProfile::khr1();
        robot
            .joints
            .iter_mut()
            .find(|j| j.name == "neck")
            .unwrap()
            .min = 30.0;
        let start = robot.home_positions();
        // neck: limits 30..180 here, home 90; 360 °/s, frames of 0.1 s allow 36° each.
        let m = Motion::new(
            10.0,
            vec![Channel::new("neck", vec![100.0, 200.0, 10.0, 10.0])],
        );
        let f = Frames::new(&m, &robot, Some(&start), None, None).unwrap();
        let neck: Vec<u8> = f.slots.iter().map(|s| s[5]).collect();
        // Every pose is sent as it is (after the limits): 100, 180 (from 200), 30 (from 10), 30.
        assert_eq!(neck, [100, 180, 30, 30]);
        assert_eq!(f.clamped.total(), 3);
        assert_eq!(f.clamped.clamped[0].worst_deg, 20.0);
        // By hand: 10° in 0.1 s is fine; 80° needs 80/360 s; 150° needs 150/360 s.
        let expected = [0.1, 80.0 / 360.0, 150.0 / 360.0, 0.1];
        for (d, e) in f.durations.iter().zip(expected) {
            assert!((d - e).abs() < 1e-12, "{:?}", f.durations);
        }
        assert_eq!(f.stretched, 2);
        assert!((f.stretched_s - (230.0 / 360.0 - 0.2)).abs() < 1e-12);
        assert!(f.adjustments(&robot).unwrap().contains("2 frames slowed"));
        for s in &f.slots {
            // Every other slot holds home.
            for (i, v) in s.iter().enumerate().filter(|(i, _)| *i != 5) {
                assert_eq!(*v as f32, robot.home[i]);
            }
        }
        assert_eq!(f.speed, [4; 4]);
    }

    #[test]
    fn keyframes_keep_their_durations() {
        let robot = RobotProfile::khr1();
        let mut m = Motion::new(20.0, vec![Channel::new("neck", vec![120.0, 60.0])]);
        m.durations = Some(vec![0.5, 0.25]);
        let f = Frames::new(&m, &robot, Some(&robot.home_positions()), None, None).unwrap();
        assert_eq!(f.durations, [0.5, 0.25]);
        assert_eq!(f.starts(), [0.0, 0.5]);
        assert_eq!(f.total_s(), 0.75);
        assert!(f.adjustments(&robot).is_none());
        let even = Frames::new(&m, &robot, None, None, Some(4.0)).unwrap();
        assert_eq!(even.durations, [0.25, 0.25], "--rate overrides the timing");
    }

    #[test]
    fn unknown_channels_and_bad_options_are_errors() {
        let robot = RobotProfile::khr1();
        let start = vec![90; 24];
        let m = Motion::new(10.0, vec![Channel::new("tail", vec![1.0])]);
        let e = Frames::new(&m, &robot, Some(&start), None, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`tail` is not a joint of the KHR-1"), "{e}");
        let m = Motion::new(10.0, vec![Channel::new("neck", vec![1.0])]);
        assert!(Frames::new(&m, &robot, Some(&start), Some(8), None).is_err());
        assert!(Frames::new(&m, &robot, Some(&start), None, Some(0.0)).is_err());
        assert!(Frames::new(&m, &robot, Some(&start[..3]), None, None).is_err());
    }

    #[test]
    fn nan_never_leaves_the_limits() {
        assert_eq!(clamp_to(f32::NAN, 30.0, 150.0), 90);
        assert_eq!(clamp_to(-4.0, 0.0, 180.0), 0);
        assert_eq!(clamp_to(185.0, 0.0, 180.0), 180);
        assert_eq!(clamp_to(60.4, 60.5, 120.0), 61);
    }
}
