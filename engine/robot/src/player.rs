//! The player: turns a motion into safe servo frames and streams them on a steady clock.
//!
//! [`Frames::new`] maps named channels to the robot's slots (unused slots hold home), clamps to
//! the joint limits (and, for the RCB-1 boards, rounds to the whole degrees they take), and keeps every frame's change within the profile's max velocity by
//! stretching the frame's time, never by sending less than the pose (a keyframe that is not
//! reached is a walk that falls over). Each frame lasts its motion's duration (`1 / rate` for an
//! evenly timed motion). [`play`] sends frame *i* at the sum of the durations before it
//! (deadlines, so lateness never accumulates into drift), measures how late each send started,
//! and returns when the last frame's time is over.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::clock::sleep_until;
use crate::line::{LineError, Output};
use crate::rcb1;
use adverb_motion::Motion;
use adverb_motion::robot::{ClampReport, Joint, RobotProfile};

/// Servo frames ready to send: degrees for every slot, inside every limit (whole degrees for a
/// robot on RCB-1 boards).
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    /// Every slot, frame after frame (`width` a frame): one allocation for a motion of any
    /// length ([`Frames::pose`]).
    slots: Vec<f32>,
    width: usize,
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
        source: LineError,
    },
}

impl Frames {
    /// Safe frames for `motion` on `robot`, starting from `start` (the pose the robot is in,
    /// degrees, one value per slot), or with no velocity limit when `start` is `None` (keyframes stored in
    /// board memory, which the board paces by their speed byte). `speed` overrides the motion's
    /// speed bytes (default: the RCB-1's 4); `rate_hz` overrides its timing with an even rate.
    pub fn new(
        motion: &Motion,
        robot: &RobotProfile,
        start: Option<&[f32]>,
        speed: Option<u8>,
        rate_hz: Option<f64>,
    ) -> Result<Frames, PlayError> {
        if robot.servos.is_some() {
            Frames::of::<f32>(motion, robot, start, speed, rate_hz)
        } else {
            Frames::of::<u8>(motion, robot, start, speed, rate_hz)
        }
    }

    fn of<A: Angle>(
        motion: &Motion,
        robot: &RobotProfile,
        start: Option<&[f32]>,
        speed: Option<u8>,
        rate_hz: Option<f64>,
    ) -> Result<Frames, PlayError> {
        if let Some(s) = speed.filter(|&s| s > rcb1::SLOWEST_SPEED) {
            let slowest = rcb1::SLOWEST_SPEED;
            return Err(PlayError::Invalid(format!(
                "speed {s} is outside 0..={slowest}"
            )));
        }
        let plan = Plan::<A>::new(motion, robot, start, rate_hz)?;
        let width = robot.slots();
        let n = motion.frames();
        let mut slots = vec![0.0; n * width];
        for (i, pose) in slots.chunks_exact_mut(width.max(1)).enumerate() {
            plan.pose(i, pose);
        }
        let speed = (0..n)
            .map(|i| {
                speed
                    .or_else(|| motion.speed.as_ref().map(|s| s[i].min(rcb1::SLOWEST_SPEED)))
                    .unwrap_or(adverb_motion::formats::DEFAULT_SPEED)
            })
            .collect();
        Ok(Frames {
            slots,
            width,
            speed,
            clamped: robot.clamp_report(motion),
            stretched: plan.stretched,
            stretched_s: plan.stretched_s,
            durations: plan.durations,
        })
    }

    /// The frames of `motion` that the velocity limit makes longer when it is played from
    /// `start`, as [`Frames::new`] times them, without building the poses or the durations
    /// (the studio marks them on every drag step, over motions of a million frames).
    pub fn slowed(
        motion: &Motion,
        robot: &RobotProfile,
        start: &[f32],
    ) -> Result<Vec<usize>, PlayError> {
        if robot.servos.is_some() {
            slowed::<f32>(motion, robot, start)
        } else {
            slowed::<u8>(motion, robot, start)
        }
    }

    /// Frame `i`'s pose: degrees, one value per slot.
    pub fn pose(&self, i: usize) -> &[f32] {
        &self.slots[i * self.width..(i + 1) * self.width]
    }

    /// Every frame's pose, in order.
    pub fn poses(&self) -> impl Iterator<Item = &[f32]> {
        self.slots.chunks_exact(self.width.max(1))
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
                "{} frames slowed to the {:.0} °/s velocity limit (+{:.3} s in all; every pose is \
                 still reached)",
                self.stretched, robot.max_velocity_dps, self.stretched_s
            ));
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }

    /// How many frames.
    pub fn len(&self) -> usize {
        self.speed.len()
    }

    /// True for a motion of no frames.
    pub fn is_empty(&self) -> bool {
        self.speed.is_empty()
    }
}

fn slowed<A: Angle>(
    motion: &Motion,
    robot: &RobotProfile,
    start: &[f32],
) -> Result<Vec<usize>, PlayError> {
    let largest = largest_moves::<A>(&joints(motion, robot)?, robot, start)?;
    let velocity = f64::from(robot.max_velocity_dps);
    Ok(match &motion.durations {
        None => A::too_fast(&largest, 1.0 / motion.rate_hz, velocity),
        Some(_) => (0..motion.frames())
            .filter(|&i| stretch(largest[i].degrees(), motion.frame_s(i), velocity).is_some())
            .collect(),
    })
}

/// A joint angle as a robot's line takes it: whole degrees in a byte for the RCB-1 boards
/// (`u8`), any degree for bus servos (`f32`; the servo's own position step rounds it). A plan
/// works in its line's unit: the RCB-1's moves are measured on the whole degrees it is sent,
/// and its million-frame plans stay in byte lanes.
trait Angle: Copy + Default + Send + Sync {
    /// `v` inside `limits` (NaN at their middle).
    fn inside(limits: Whole, v: f32) -> Self;
    /// How far from `before` to `self`.
    fn moved(self, before: Self) -> Self;
    /// The larger of two moves.
    fn larger(self, other: Self) -> Self;
    /// As degrees.
    fn degrees(self) -> f32;
    /// Which frames of an evenly timed motion, `planned` s each, have a largest move too fast
    /// for `velocity` °/s.
    fn too_fast(largest: &[Self], planned: f64, velocity: f64) -> Vec<usize> {
        (0..largest.len())
            .filter(|&i| stretch(largest[i].degrees(), planned, velocity).is_some())
            .collect()
    }
}

impl Angle for u8 {
    fn inside(limits: Whole, v: f32) -> u8 {
        limits.round(v)
    }
    fn moved(self, before: u8) -> u8 {
        self.abs_diff(before)
    }
    fn larger(self, other: u8) -> u8 {
        self.max(other)
    }
    fn degrees(self) -> f32 {
        f32::from(self)
    }
    fn too_fast(largest: &[u8], planned: f64, velocity: f64) -> Vec<usize> {
        // Which of the 256 possible moves are too fast, worked out once.
        let fast: [bool; 256] =
            std::array::from_fn(|d| stretch(d as f32, planned, velocity).is_some());
        (0..largest.len())
            .filter(|&i| fast[usize::from(largest[i])])
            .collect()
    }
}

impl Angle for f32 {
    fn inside(limits: Whole, v: f32) -> f32 {
        if v.is_nan() {
            (limits.min + limits.max) / 2.0
        } else {
            v.clamp(limits.min, limits.max)
        }
    }
    fn moved(self, before: f32) -> f32 {
        (self - before).abs()
    }
    fn larger(self, other: f32) -> f32 {
        self.max(other)
    }
    fn degrees(self) -> f32 {
        self
    }
}

/// Past this many frames a plan rounds its channels on threads of their own.
const PARALLEL_FRAMES: usize = 100_000;

/// `motion` as the robot will take it: each driven joint's samples in whole degrees inside its
/// limits (what the motion does not drive holds home), and each frame's duration (the
/// motion's, or `rate_hz`'s, stretched where the velocity limit from the frame before needs it;
/// no limit without a `start`). Worked out column by column (each channel's samples are
/// contiguous), so a million frames take a few milliseconds.
struct Plan<A> {
    /// (slot, the line's degrees per frame) for each channel.
    columns: Vec<(usize, Vec<A>)>,
    home: Vec<A>,
    durations: Vec<f64>,
    /// Frames stretched by the velocity limit, and the time they gained in all.
    stretched: usize,
    stretched_s: f64,
}

/// How long a frame planned to last `planned` s must take instead, when its largest move of
/// `degrees` is too fast for `velocity` °/s.
fn stretch(degrees: f32, planned: f64, velocity: f64) -> Option<f64> {
    let needed = f64::from(degrees) / velocity;
    (needed > planned).then_some(needed)
}

impl<A: Angle> Plan<A> {
    fn new(
        motion: &Motion,
        robot: &RobotProfile,
        start: Option<&[f32]>,
        rate_hz: Option<f64>,
    ) -> Result<Plan<A>, PlayError> {
        let range = adverb_limits::RATE_HZ;
        if let Some(rate_hz) = rate_hz.filter(|r| !range.contains(r)) {
            // Outside it a frame period overflows the clock (1e-19 Hz) or rounds to nothing.
            return Err(PlayError::Invalid(format!(
                "frame rate {rate_hz:?} Hz is outside {}..={} Hz",
                range.start(),
                range.end()
            )));
        }
        let home = robot.home_pose();
        let joints = joints(motion, robot)?;
        let largest = largest_moves::<A>(&joints, robot, start.unwrap_or(&home))?;
        let round = |(joint, samples): &(&Joint, &[f32])| {
            let whole = Whole::new(joint.min, joint.max);
            let degrees: Vec<A> = samples.iter().map(|&v| A::inside(whole, v)).collect();
            (joint.slot, degrees)
        };
        // A long motion's channels are rounded side by side.
        let columns: Vec<(usize, Vec<A>)> = if motion.frames() > PARALLEL_FRAMES {
            std::thread::scope(|scope| {
                let rounding: Vec<_> = joints
                    .iter()
                    .map(|column| scope.spawn(move || round(column)))
                    .collect();
                rounding
                    .into_iter()
                    .map(|r| r.join().expect("rounding does not panic"))
                    .collect()
            })
        } else {
            joints.iter().map(round).collect()
        };
        let velocity = f64::from(robot.max_velocity_dps);
        let (mut stretched, mut stretched_s) = (0, 0.0);
        let durations = (0..motion.frames())
            .map(|i| {
                let planned = rate_hz.map_or_else(|| motion.frame_s(i), |r| 1.0 / r);
                match stretch(largest[i].degrees(), planned, velocity).filter(|_| start.is_some()) {
                    Some(needed) => {
                        stretched += 1;
                        stretched_s += needed - planned;
                        needed
                    }
                    None => planned,
                }
            })
            .collect();
        let home = home
            .iter()
            .map(|&h| A::inside(Whole::new(f32::MIN, f32::MAX), h))
            .collect();
        Ok(Plan {
            columns,
            home,
            durations,
            stretched,
            stretched_s,
        })
    }

    /// Frame `i`'s pose into `pose` (degrees, one value per slot).
    fn pose(&self, i: usize, pose: &mut [f32]) {
        for (p, h) in pose.iter_mut().zip(&self.home) {
            *p = h.degrees();
        }
        for (slot, degrees) in &self.columns {
            pose[*slot] = degrees[i].degrees();
        }
    }
}

/// Each channel of `motion` with the joint it drives.
fn joints<'a>(
    motion: &'a Motion,
    robot: &'a RobotProfile,
) -> Result<Vec<(&'a Joint, &'a [f32])>, PlayError> {
    motion
        .channels
        .iter()
        .map(|channel| match robot.joint(&channel.name) {
            Some(joint) => Ok((joint, channel.samples.as_slice())),
            None => Err(PlayError::UnknownChannel {
                channel: channel.name.clone(),
                robot: robot.name.clone(),
                known: robot
                    .joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
        })
        .collect()
}

/// The largest move of any joint into each frame, whole degrees: into the first from `start`
/// (where the joints the motion does not drive go home), into each later one from the frame
/// before.
fn largest_moves<A: Angle>(
    joints: &[(&Joint, &[f32])],
    robot: &RobotProfile,
    start: &[f32],
) -> Result<Vec<A>, PlayError> {
    if start.len() != robot.slots() {
        return Err(PlayError::Invalid(format!(
            "start pose has {} slots, the {} has {}",
            start.len(),
            robot.name,
            robot.slots()
        )));
    }
    let frames = joints.first().map_or(0, |(_, s)| s.len());
    let mut largest = vec![A::default(); frames];
    if frames == 0 {
        return Ok(largest);
    }
    // Each channel rounded into one buffer, then its moves: two plain loops that vectorise.
    let any = Whole::new(f32::MIN, f32::MAX);
    let mut first: Vec<A> = robot
        .home_pose()
        .iter()
        .map(|&h| A::inside(any, h))
        .collect();
    let mut rounded = vec![A::default(); frames];
    for (joint, samples) in joints {
        let whole = Whole::new(joint.min, joint.max);
        for (r, &v) in rounded.iter_mut().zip(*samples) {
            *r = A::inside(whole, v);
        }
        first[joint.slot] = rounded[0];
        let pairs = rounded[1..].iter().zip(&rounded[..frames - 1]);
        for (l, (&now, &before)) in largest[1..].iter_mut().zip(pairs) {
            *l = (*l).larger(now.moved(before));
        }
    }
    // Into the first frame every joint may move from the start pose (each slot of it brought
    // inside its joint's limits), the joints the motion does not drive going home.
    largest[0] = robot
        .joints
        .iter()
        .map(|j| first[j.slot].moved(A::inside(Whole::new(j.min, j.max), start[j.slot])))
        .fold(A::default(), A::larger);
    Ok(largest)
}

/// A joint's limits, and in whole servo degrees, worked out once: rounding a million samples
/// must not call `round`, `ceil` and `floor` (library calls on x86-64 without SSE4.1) each time.
/// NaN goes to the middle of the range (the engine's result checks keep NaN out; this is the
/// last line of defence).
#[derive(Debug, Clone, Copy)]
struct Whole {
    min: f32,
    max: f32,
    lo: u8,
    hi: u8,
}

impl Whole {
    fn new(min: f32, max: f32) -> Whole {
        Whole {
            min,
            max,
            lo: min.ceil().clamp(0.0, 255.0) as u8,
            hi: max.floor().clamp(0.0, 255.0) as u8,
        }
    }

    /// `v` to the nearest whole degree (halves away from zero, as `f32::round`) inside the
    /// limits.
    fn round(self, v: f32) -> u8 {
        let v = if v.is_nan() {
            (self.min + self.max) / 2.0
        } else {
            v
        };
        // Branch-free and in f32 lanes, so a channel's loop vectorises. Compares, not
        // `f32::max`/`min` (whose NaN rules cost extra instructions): `v` is not NaN here.
        let at_least = |x: f32, lo: f32| if x < lo { lo } else { x };
        let at_most = |x: f32, hi: f32| if x > hi { hi } else { x };
        let c = at_most(
            at_least(at_least(at_most(v, self.max), self.min), 0.0),
            255.0,
        );
        // SAFETY: `c` is finite and inside 0.0..=255.0, so its truncation fits an i32. (The
        // saturating `as` would not vectorise.)
        let whole = unsafe { c.to_int_unchecked::<i32>() };
        // The fraction is exact (Sterbenz: `whole` is within a factor 2 of `c`, or 0), so
        // comparing it with a half rounds half up: half away from zero, `c` not being negative.
        let r = whole + i32::from(c - whole as f32 >= 0.5);
        (r as u8).max(self.lo).min(self.hi)
    }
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
    /// When each frame's first command went out, from the start of the play: the spacing the
    /// player kept, as it kept it.
    pub sent: Vec<Duration>,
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
    output: &mut Output,
    frames: &Frames,
    stop: &AtomicBool,
    unpaced: bool,
) -> Result<PlayReport, PlayError> {
    let starts_s = frames.starts();
    let retries_before = output.retries();
    let mut late = Vec::with_capacity(frames.len());
    let mut starts = Vec::with_capacity(frames.len());
    let mut interrupted = false;
    let t0 = Instant::now();
    for (i, pose) in frames.poses().enumerate() {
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
        output
            .send(pose, frames.speed[i], frames.durations[i])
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
        retries: output.retries() - retries_before,
        sent: starts.iter().map(|&s| s - t0).collect(),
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
        let start = robot.home_pose();
        // neck: limits 30..180 here, home 90; 360 °/s, frames of 0.1 s allow 36° each.
        let m = Motion::new(
            10.0,
            vec![Channel::new("neck", vec![100.0, 200.0, 10.0, 10.0])],
        );
        let f = Frames::new(&m, &robot, Some(&start), None, None).unwrap();
        let neck: Vec<f32> = f.poses().map(|s| s[5]).collect();
        // Every pose is sent as it is (after the limits): 100, 180 (from 200), 30 (from 10), 30.
        assert_eq!(neck, [100.0, 180.0, 30.0, 30.0]);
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
        for s in f.poses() {
            // Every other slot holds home.
            for (i, v) in s.iter().enumerate().filter(|(i, _)| *i != 5) {
                assert_eq!(*v, robot.home[i]);
            }
        }
        assert_eq!(f.speed, [4; 4]);
    }

    #[test]
    fn a_bus_robots_frames_keep_fractions_of_a_degree() {
        let robot = RobotProfile::resolve("poppy-humanoid").unwrap();
        let slot = robot.joint("head_z").unwrap().slot;
        let (min, max) = (-90.0, 90.0); // the URDF's ±1.5708 rad, as f32
        // 10 Hz (0.1 s a frame), from home (0): 0.25° is slow; 60.25° needs 60.25 / 401.07 s
        // (the URDF's 7 rad/s); 200° is clamped to the limit, 29.5° on, slow enough; NaN goes
        // to the limits' middle (0), 90° back, which needs 90 / 401.07 s.
        let m = Motion::new(
            10.0,
            vec![Channel::new("head_z", vec![0.25, 60.5, 200.0, f32::NAN])],
        );
        let home = robot.home_pose();
        let f = Frames::new(&m, &robot, Some(&home), None, None).unwrap();
        let head: Vec<f32> = f.poses().map(|p| p[slot]).collect();
        let joint = robot.joint("head_z").unwrap();
        assert!((joint.min - min).abs() < 1e-4 && (joint.max - max).abs() < 1e-4);
        assert_eq!(head, [0.25, 60.5, joint.max, (joint.min + joint.max) / 2.0]);
        let velocity = 7.0f32.to_degrees() as f64;
        assert_eq!(f.durations[0], 0.1);
        assert!(
            (f.durations[1] - 60.25 / velocity).abs() < 1e-6,
            "{:?}",
            f.durations
        );
        assert_eq!(f.durations[2], 0.1);
        assert!((f.durations[3] - f64::from(joint.max) / velocity).abs() < 1e-6);
        assert_eq!(Frames::slowed(&m, &robot, &home).unwrap(), [1, 3]);
        // Every other joint holds home.
        assert!(f.poses().all(|p| {
            p.iter()
                .enumerate()
                .all(|(i, &v)| i == slot || v == home[i])
        }));
    }

    #[test]
    fn keyframes_keep_their_durations() {
        let robot = RobotProfile::khr1();
        let mut m = Motion::new(20.0, vec![Channel::new("neck", vec![120.0, 60.0])]);
        m.durations = Some(vec![0.5, 0.25]);
        let f = Frames::new(&m, &robot, Some(&robot.home_pose()), None, None).unwrap();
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
        let start = vec![90.0; 24];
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
        assert_eq!(Whole::new(30.0, 150.0).round(f32::NAN), 90);
        assert_eq!(Whole::new(0.0, 180.0).round(-4.0), 0);
        assert_eq!(Whole::new(0.0, 180.0).round(185.0), 180);
        assert_eq!(Whole::new(60.5, 120.0).round(60.4), 61);
    }

    #[test]
    fn whole_degrees_round_as_f32_round_does() {
        let w = Whole::new(0.0, 180.0);
        for k in 0..=180_000 {
            let v = k as f32 * 0.001;
            assert_eq!(w.round(v), v.round() as u8, "{v}");
        }
        for v in [0.5, 1.5, 2.5, 179.5, 0.49999997, 89.99999] {
            assert_eq!(w.round(v), v.round() as u8, "{v}");
        }
        assert_eq!(w.round(f32::INFINITY), 180);
        assert_eq!(w.round(f32::NEG_INFINITY), 0);
        // Limits past a byte's range never wrap.
        let wide = Whole::new(-20.0, 300.0);
        assert_eq!(wide.round(280.0), 255);
        assert_eq!(wide.round(-10.0), 0);
    }

    #[test]
    fn slowed_frames_are_those_frames_new_stretches() {
        let robot = RobotProfile::khr1();
        let slot = robot.joint("right_elbow").unwrap().slot;
        let home = robot.home[slot];
        // Steps of 1°, 30° and 0° at 20 Hz (0.05 s a frame): only the 30° step is too fast.
        let samples = vec![home, home + 1.0, home + 31.0, home + 31.0, home];
        let motion = Motion::new(20.0, vec![Channel::new("right_elbow", samples)]);
        let start = robot.home_pose();
        let frames = Frames::new(&motion, &robot, Some(&start), None, None).unwrap();
        let stretched: Vec<usize> = (0..motion.frames())
            .filter(|&i| frames.durations[i] > motion.frame_s(i))
            .collect();
        assert_eq!(stretched, [2, 4]);
        assert_eq!(Frames::slowed(&motion, &robot, &start).unwrap(), stretched);
        // Keyframes of their own durations: the 30° step over 0.2 s is slow enough.
        let mut keyframed = motion.clone();
        keyframed.durations = Some(vec![0.05, 0.05, 0.2, 0.05, 0.05]);
        let frames = Frames::new(&keyframed, &robot, Some(&start), None, None).unwrap();
        assert!(frames.durations[2] == 0.2f32 as f64 && frames.durations[4] > 0.05);
        assert_eq!(Frames::slowed(&keyframed, &robot, &start).unwrap(), [4]);
    }
}
