//! The performer: plays motions on the robot in the background while the conversation goes on.
//!
//! [`Performer::cue`] hands it a motion; a thread owns the serial line and streams the motion's
//! safe frames on a deadline clock (as [`crate::player::play`] does). A cue marked
//! `interruptible` (the rules' *free* flow) gives way at once to the next cue; a *bound* one plays
//! to its end and the next waits. At most one cue waits: a newer one takes its place (the older
//! is skipped), so motions never pile up behind a long bound one, and a cue that a newer one
//! would cut at once is skipped before it starts; [`Performer::drop_waiting`] (the end of a
//! session) leaves only the motion in progress. The performer remembers the last pose it sent,
//! so a new motion starts from where the robot is without asking the boards. When the line fails it says so,
//! drops the port and plays nothing until a later cue finds the port again (a device path is
//! reopened on every cue; the in-process simulator cannot come back once it has vanished).

use std::collections::{HashSet, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::clock::{SPIN, sleep_until};
use crate::driver::DriverOptions;
use crate::line::{Line, LineError, Output, RobotPort, Sim};
use crate::player::Frames;
use crate::rcb1;
use adverb_motion::Motion;
use adverb_motion::robot::RobotProfile;

/// One motion to play.
#[derive(Debug, Clone)]
pub struct Cue {
    /// Names the cue in the [`Event`]s about it.
    pub id: u64,
    /// The motion, through its chain and clamped.
    pub motion: Motion,
    /// May the next cue cut it short (free flow)?
    pub interruptible: bool,
    /// The RCB-1 speed byte for every frame [default: the motion's speed column, else 4].
    pub speed: Option<u8>,
}

/// What the performer did.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A cue's first frame was acknowledged by the boards at `at`.
    Started {
        id: u64,
        at: Instant,
        frames: usize,
        /// What the joint and velocity limits changed ([`Frames::adjustments`]), if anything.
        adjustments: Option<String>,
    },
    /// A cue ended: all its frames sent, or cut short by a later cue or [`Performer::stop`].
    Finished {
        id: u64,
        sent: usize,
        interrupted: bool,
    },
    /// A cue's frame was sent and acknowledged: `sent` frames of `frames` so far, this one
    /// `late` past its deadline. One per frame, for live progress displays.
    Sent {
        id: u64,
        sent: usize,
        frames: usize,
        late: Duration,
    },
    /// A cue was not played (no robot on the line, or a motion the robot cannot play).
    Skipped { id: u64, why: String },
    /// The home pose was sent; the robot's timing model says it is there after `arrives_in`.
    Homing { arrives_in: Duration },
    /// The line failed; motion stops until the port comes back.
    Lost(String),
    /// The port is back.
    Reconnected(String),
}

enum Job {
    Play(Cue),
    Stop,
    Home(u8),
    /// Skip the cue waiting behind the current one, if any.
    DropWaiting,
    /// Read the pose the boards hold (refused while a motion plays).
    Capture(Sender<Result<Captured, String>>),
}

/// A pose read from the robot: degrees, one per slot (a slot's RCB-1 special code as it is),
/// and whether the servos had stopped moving when it was read.
#[derive(Debug, Clone, PartialEq)]
pub struct Captured {
    pub positions: Vec<f32>,
    pub settled: bool,
}

/// How long [`Performer::capture`] waits for the servos to stop moving.
pub const CAPTURE_WITHIN: Duration = Duration::from_secs(3);

/// The background player of one robot.
pub struct Performer {
    jobs: Option<Sender<Job>>,
    events: Receiver<Event>,
    thread: Option<JoinHandle<()>>,
    sim: Option<Sim>,
    /// Cues handed over and not yet finished or skipped.
    outstanding: HashSet<u64>,
    port: String,
}

/// Why the performer could not start.
#[derive(Debug, thiserror::Error)]
pub enum PerformerError {
    /// The line did not open, or the robot's pose could not be read.
    #[error(transparent)]
    Line(#[from] LineError),
    /// The performer's thread did not start.
    #[error("starting the performer thread: {0}")]
    Thread(#[source] std::io::Error),
}

impl Performer {
    /// Connects to the robot at `port` and reads its pose. A device that does not open is an
    /// error here (a wrong path should be said at once); a line lost later is only an [`Event`].
    pub fn start(
        port: RobotPort,
        robot: &RobotProfile,
        options: DriverOptions,
    ) -> Result<Performer, PerformerError> {
        let Line {
            mut output,
            sim,
            path,
        } = port.open(robot, options)?;
        let pose = output.pose(robot)?;
        let (jobs, job_rx) = mpsc::channel();
        let (event_tx, events) = mpsc::channel();
        let mut worker = Worker {
            robot: robot.clone(),
            port: path.clone(),
            reopen: !port.is_sim(),
            options,
            output: Some(output),
            pose,
            jobs: job_rx,
            events: event_tx,
            current: None,
            waiting: None,
            pending: VecDeque::new(),
        };
        let thread = std::thread::Builder::new()
            .name("performer".into())
            .spawn(move || worker.run())
            .map_err(PerformerError::Thread)?;
        Ok(Performer {
            jobs: Some(jobs),
            events,
            thread: Some(thread),
            sim,
            outstanding: HashSet::new(),
            port: path,
        })
    }

    /// The port it plays on (the simulator's pseudo-terminal for [`RobotPort::Sim`]).
    pub fn port(&self) -> &str {
        &self.port
    }

    /// Plays `cue`: at once if nothing plays or the current motion is interruptible, else after
    /// the current one, in place of any cue already waiting there (which is skipped).
    pub fn cue(&mut self, cue: Cue) {
        self.outstanding.insert(cue.id);
        self.send(Job::Play(cue));
    }

    /// Stops the current motion (the robot holds its pose) and forgets the one waiting.
    pub fn stop(&mut self) {
        self.send(Job::Stop);
    }

    /// Lets the current motion play on but skips the one waiting behind it: what a session
    /// does as it ends, so that only the motion in progress finishes before the way home.
    pub fn drop_waiting(&mut self) {
        self.send(Job::DropWaiting);
    }

    /// Stops the current motion and sends the robot to its home pose at `speed` (0 fastest ..=
    /// 7).
    pub fn home(&mut self, speed: u8) {
        self.send(Job::Stop);
        self.send(Job::Home(speed));
    }

    /// Reads the pose the boards hold once the servos stop moving (at most
    /// [`CAPTURE_WITHIN`]); refused while a motion plays and when the line is lost.
    pub fn capture(&mut self) -> Result<Captured, String> {
        let (tx, rx) = mpsc::channel();
        self.send(Job::Capture(tx));
        rx.recv_timeout(CAPTURE_WITHIN + Duration::from_secs(2))
            .map_err(|_| "the robot did not answer the position read".to_string())?
    }

    fn send(&mut self, job: Job) {
        // The worker only ends when this side drops the sender, so a send cannot fail.
        if let Some(jobs) = &self.jobs {
            let _ = jobs.send(job);
        }
    }

    fn note(&mut self, e: &Event) {
        match e {
            Event::Finished { id, .. } | Event::Skipped { id, .. } => {
                self.outstanding.remove(id);
            }
            _ => {}
        }
    }

    /// The events so far, without waiting.
    pub fn events(&mut self) -> Vec<Event> {
        let events: Vec<Event> = self.events.try_iter().collect();
        events.iter().for_each(|e| self.note(e));
        events
    }

    /// Waits for the next event, at most `timeout`.
    pub fn next_event(&mut self, timeout: Duration) -> Option<Event> {
        let e = self.events.recv_timeout(timeout).ok()?;
        self.note(&e);
        Some(e)
    }

    /// True while a cue is playing or waiting.
    pub fn busy(&self) -> bool {
        !self.outstanding.is_empty()
    }

    /// Waits until every cue has finished or been skipped, or `stop` is set; returns the events
    /// meanwhile.
    pub fn wait_idle(&mut self, stop: &AtomicBool) -> Vec<Event> {
        let mut out = Vec::new();
        while self.busy() && !stop.load(Ordering::Relaxed) {
            match self.next_event(Duration::from_millis(100)) {
                Some(e) => out.push(e),
                None if self.thread.as_ref().is_none_or(|t| t.is_finished()) => break,
                None => {}
            }
        }
        out
    }

    /// Stops the current motion, sends the robot to its home pose at `speed`, and ends the
    /// thread and the simulator. Returns the last events and the simulator's summary.
    pub fn finish(mut self, speed: u8) -> (Vec<Event>, Option<String>) {
        self.send(Job::Stop);
        self.send(Job::Home(speed));
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        let events = self.events();
        let summary = self.sim.take().map(|sim| {
            let summary = sim.summary();
            let _ = sim.stop();
            summary
        });
        (events, summary)
    }
}

impl Drop for Performer {
    fn drop(&mut self) {
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The motion being played.
struct Playing {
    id: u64,
    frames: Frames,
    /// When each frame is due, seconds after `t0`.
    starts: Vec<f64>,
    interruptible: bool,
    next: usize,
    t0: Instant,
}

impl Playing {
    fn deadline(&self) -> Instant {
        self.t0 + Duration::from_secs_f64(self.starts[self.next])
    }
}

/// The performer's thread.
struct Worker {
    robot: RobotProfile,
    port: String,
    /// Try the port again on a later cue (a device, not the in-process simulator).
    reopen: bool,
    options: DriverOptions,
    output: Option<Output>,
    /// The last pose sent (or read), degrees, one value per slot.
    pose: Vec<f32>,
    jobs: Receiver<Job>,
    events: Sender<Event>,
    current: Option<Playing>,
    /// The cue that waits for a bound motion to end (one at most: the newest).
    waiting: Option<Cue>,
    /// Jobs taken off the channel to look past the one in hand (see [`Worker::superseded`]).
    pending: VecDeque<Job>,
}

impl Worker {
    fn emit(&self, e: Event) {
        let _ = self.events.send(e);
    }

    /// Whether a cue that would start now is cut at once by a newer one already sent: an
    /// interruptible cue with another cue right behind it. Skipping it before its first frame
    /// is what keeps a session that talks faster than motions start (`chat --no-wait`) from
    /// building a backlog in the channel.
    fn superseded(&mut self, cue: &Cue) -> bool {
        let starts_now = self.current.as_ref().is_none_or(|p| p.interruptible);
        self.pending.extend(self.jobs.try_iter());
        starts_now && cue.interruptible && matches!(self.pending.front(), Some(Job::Play(_)))
    }

    fn run(&mut self) {
        loop {
            let job = match (self.pending.pop_front(), &self.current) {
                (Some(job), _) => Some(job),
                (None, None) => match self.jobs.recv() {
                    Ok(j) => Some(j),
                    Err(_) => return,
                },
                (None, Some(p)) => {
                    let wait = p
                        .deadline()
                        .saturating_duration_since(Instant::now())
                        .saturating_sub(SPIN);
                    match self.jobs.recv_timeout(wait) {
                        Ok(j) => Some(j),
                        Err(RecvTimeoutError::Timeout) => None,
                        Err(RecvTimeoutError::Disconnected) => return,
                    }
                }
            };
            match job {
                Some(Job::Play(cue)) if self.superseded(&cue) => self.emit(Event::Skipped {
                    id: cue.id,
                    why: "a newer motion took its place".into(),
                }),
                Some(Job::Play(cue)) => match &self.current {
                    Some(p) if !p.interruptible => {
                        self.skip_waiting("a newer motion took its place");
                        self.waiting = Some(cue);
                    }
                    _ => {
                        self.interrupt();
                        self.begin(cue);
                    }
                },
                Some(Job::Stop) => {
                    self.interrupt();
                    self.skip_waiting("stopped before it began");
                }
                Some(Job::DropWaiting) => self.skip_waiting("the session ended before it began"),
                Some(Job::Capture(reply)) => {
                    let _ = reply.send(self.capture());
                }
                Some(Job::Home(speed)) => {
                    let speed = speed.min(rcb1::SLOWEST_SPEED);
                    if let Some(out) = &mut self.output {
                        match out.go_home(&self.robot, &self.pose, speed) {
                            Ok(arrives_in) => {
                                self.pose = self.robot.home_pose();
                                self.emit(Event::Homing { arrives_in });
                            }
                            Err(e) => self.emit(Event::Lost(format!("going home: {e}"))),
                        }
                    }
                }
                None => self.step(),
            }
        }
    }

    fn capture(&mut self) -> Result<Captured, String> {
        if self.current.is_some() {
            return Err("the robot is playing a motion: stop it first, then capture".into());
        }
        let Some(out) = &mut self.output else {
            return Err(format!("no robot on {}", self.port));
        };
        let (positions, settled) = out
            .settled_pose(&self.robot, CAPTURE_WITHIN)
            .map_err(|e| format!("reading the pose on {}: {e}", self.port))?;
        self.pose.clone_from(&positions);
        Ok(Captured { positions, settled })
    }

    /// Skips the cue waiting behind the current one, if there is one, saying `why`.
    fn skip_waiting(&mut self, why: &str) {
        if let Some(cue) = self.waiting.take() {
            self.emit(Event::Skipped {
                id: cue.id,
                why: why.into(),
            });
        }
    }

    /// Ends the current motion early, if there is one.
    fn interrupt(&mut self) {
        if let Some(p) = self.current.take() {
            self.emit(Event::Finished {
                id: p.id,
                sent: p.next,
                interrupted: true,
            });
        }
    }

    /// Starts `cue` from the last pose, sending its first frame now.
    fn begin(&mut self, cue: Cue) {
        if self.output.is_none()
            && self.reopen
            && let Ok(Line { mut output, .. }) =
                RobotPort::Device(self.port.clone()).open(&self.robot, self.options)
            && let Ok(pose) = output.pose(&self.robot)
        {
            self.pose = pose;
            self.output = Some(output);
            self.emit(Event::Reconnected(self.port.clone()));
        }
        if self.output.is_none() {
            self.emit(Event::Skipped {
                id: cue.id,
                why: format!("no robot on {}", self.port),
            });
            return;
        }
        match Frames::new(&cue.motion, &self.robot, Some(&self.pose), cue.speed, None) {
            Err(e) => self.emit(Event::Skipped {
                id: cue.id,
                why: e.to_string(),
            }),
            Ok(frames) if frames.is_empty() => self.emit(Event::Finished {
                id: cue.id,
                sent: 0,
                interrupted: false,
            }),
            Ok(frames) => {
                self.current = Some(Playing {
                    id: cue.id,
                    starts: frames.starts(),
                    frames,
                    interruptible: cue.interruptible,
                    next: 0,
                    t0: Instant::now(),
                });
                self.step();
            }
        }
    }

    /// Sends the current motion's next frame at its deadline.
    fn step(&mut self) {
        let (Some(p), Some(output)) = (&mut self.current, &mut self.output) else {
            return;
        };
        let deadline = p.deadline();
        sleep_until(deadline);
        let late = Instant::now().saturating_duration_since(deadline);
        let i = p.next;
        let pose = p.frames.pose(i);
        if let Err(e) = output.send(pose, p.frames.speed[i], p.frames.durations[i]) {
            let (id, frames) = (p.id, p.frames.len());
            self.current = None;
            self.output = None;
            self.emit(Event::Lost(format!(
                "{}: stopped at frame {i} of {frames}: {e}",
                self.port
            )));
            self.emit(Event::Finished {
                id,
                sent: i,
                interrupted: true,
            });
            return;
        }
        self.pose.clear();
        self.pose.extend_from_slice(pose);
        p.next += 1;
        let _ = self.events.send(Event::Sent {
            id: p.id,
            sent: p.next,
            frames: p.frames.len(),
            late,
        });
        if i == 0 {
            let started = Event::Started {
                id: p.id,
                at: Instant::now(),
                frames: p.frames.len(),
                adjustments: p.frames.adjustments(&self.robot),
            };
            let _ = self.events.send(started);
        }
        if p.next == p.frames.len() {
            let done = Event::Finished {
                id: p.id,
                sent: p.next,
                interrupted: false,
            };
            self.current = None;
            self.emit(done);
            if let Some(cue) = self.waiting.take() {
                self.begin(cue);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::SimConfig;
    use adverb_motion::Channel;

    /// A neck sweep of `frames` frames at 20 Hz.
    fn sweep(frames: usize) -> Motion {
        let neck = (0..frames).map(|i| 80.0 + (i % 10) as f32).collect();
        Motion::new(20.0, vec![Channel::new("neck", neck)])
    }

    fn performer() -> Performer {
        let robot = RobotProfile::khr1();
        let mut config = SimConfig::khr1(&robot);
        config.bytes_per_s = None;
        Performer::start(RobotPort::Sim(config), &robot, DriverOptions::default()).unwrap()
    }

    /// Takes events into `seen` until one is `want` (for up to 10 s): a wait on what happened,
    /// not a guessed sleep.
    fn await_event(p: &mut Performer, seen: &mut Vec<Event>, want: impl Fn(&Event) -> bool) {
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        loop {
            if let Some(e) = p.next_event(Duration::from_millis(50)) {
                let found = want(&e);
                seen.push(e);
                if found {
                    return;
                }
            }
            assert!(std::time::Instant::now() < deadline, "{seen:?}");
        }
    }

    fn cue(id: u64, frames: usize, interruptible: bool) -> Cue {
        Cue {
            id,
            motion: sweep(frames),
            interruptible,
            speed: None,
        }
    }

    #[test]
    fn a_capture_reads_the_pose_the_boards_hold_and_is_refused_while_playing() {
        let mut p = performer();
        let mut events = Vec::new();
        p.cue(cue(1, 40, false));
        await_event(&mut p, &mut events, |e| matches!(e, Event::Started { .. }));
        let refused = p.capture().unwrap_err();
        assert!(refused.contains("stop it first"), "{refused}");
        p.stop();
        await_event(&mut p, &mut events, |e| matches!(e, Event::Finished { .. }));
        let sent = events.iter().rev().find_map(|e| match e {
            Event::Finished { sent, .. } => Some(*sent),
            _ => None,
        });
        let captured = p.capture().unwrap();
        assert!(captured.settled);
        let robot = RobotProfile::khr1();
        let neck = robot.joint("neck").unwrap().slot;
        // The sweep's last frame sent: 80 + (k % 10).
        let k = sent.unwrap() - 1;
        assert_eq!(captured.positions[neck], f32::from(80 + (k % 10) as u8));
        assert_eq!(captured.positions.len(), robot.slots());
    }

    #[test]
    fn a_free_motion_gives_way_and_a_bound_one_plays_to_its_end() {
        let stop = AtomicBool::new(false);
        let mut p = performer();
        let mut events = Vec::new();
        // Free: 40 frames (2 s) cut short by the next cue.
        p.cue(cue(1, 40, true));
        await_event(&mut p, &mut events, |e| {
            matches!(e, Event::Sent { id: 1, sent: 4, .. })
        });
        // Bound: 10 frames (0.5 s); the cue after it waits for all of them.
        p.cue(cue(2, 10, false));
        await_event(&mut p, &mut events, |e| {
            matches!(e, Event::Started { id: 2, .. })
        });
        p.cue(cue(3, 2, true));
        events.extend(p.wait_idle(&stop));
        let finished: Vec<(u64, usize, bool)> = events
            .iter()
            .filter_map(|e| match e {
                Event::Finished {
                    id,
                    sent,
                    interrupted,
                } => Some((*id, *sent, *interrupted)),
                _ => None,
            })
            .collect();
        assert_eq!(finished.len(), 3, "{events:?}");
        let (id, sent, interrupted) = finished[0];
        assert!(id == 1 && interrupted && sent < 40, "{finished:?}");
        assert_eq!(finished[1], (2, 10, false));
        assert_eq!(finished[2], (3, 2, false));
        // The last cue started only once the bound motion had finished.
        let at = |want: &dyn Fn(&Event) -> bool| events.iter().position(want).unwrap();
        let bound_done = at(&|e| matches!(e, Event::Finished { id: 2, .. }));
        let last_started = at(&|e| matches!(e, Event::Started { id: 3, .. }));
        assert!(bound_done < last_started, "{events:?}");
        let (events, summary) = p.finish(4);
        assert!(
            events.iter().all(|e| !matches!(e, Event::Lost(_))),
            "{events:?}"
        );
        assert!(summary.is_some());
    }

    #[test]
    fn behind_a_bound_motion_only_the_newest_cue_waits_and_a_session_end_skips_it() {
        let stop = AtomicBool::new(false);
        let mut p = performer();
        // Bound: 10 frames (0.5 s). Three cues arrive while it plays: only the last waits.
        p.cue(cue(1, 10, false));
        p.cue(cue(2, 2, true));
        p.cue(cue(3, 2, true));
        p.cue(cue(4, 2, true));
        let events = p.wait_idle(&stop);
        let skipped: Vec<u64> = events
            .iter()
            .filter_map(|e| match e {
                Event::Skipped { id, why } if why.contains("newer motion") => Some(*id),
                _ => None,
            })
            .collect();
        assert_eq!(skipped, [2, 3], "{events:?}");
        let started: Vec<u64> = events
            .iter()
            .filter_map(|e| match e {
                Event::Started { id, .. } => Some(*id),
                _ => None,
            })
            .collect();
        assert_eq!(started, [1, 4], "{events:?}");
        // The end of a session: the bound motion in progress finishes, the one waiting does not
        // begin.
        p.cue(cue(5, 10, false));
        p.cue(cue(6, 2, true));
        p.drop_waiting();
        let events = p.wait_idle(&stop);
        assert!(
            events.iter().any(|e| matches!(
                e,
                Event::Finished {
                    id: 5,
                    sent: 10,
                    interrupted: false
                }
            )),
            "{events:?}"
        );
        assert!(
            events.iter().any(
                |e| matches!(e, Event::Skipped { id: 6, why } if why.contains("session ended"))
            ),
            "{events:?}"
        );
        assert!(!p.busy());
    }

    #[test]
    fn cues_sent_faster_than_motions_start_do_not_pile_up() {
        let stop = AtomicBool::new(false);
        let mut p = performer();
        for id in 1..=200 {
            p.cue(cue(id, 4, true));
        }
        let events = p.wait_idle(&stop);
        let started = events
            .iter()
            .filter(|e| matches!(e, Event::Started { .. }))
            .count();
        // Each start is a frame on the line: the 200 would take seconds one after another.
        assert!(started < 50, "{started} of 200 cues started");
        assert!(
            events.iter().any(|e| matches!(
                e,
                Event::Finished {
                    id: 200,
                    sent: 4,
                    interrupted: false
                }
            )),
            "the newest plays to its end: {events:?}"
        );
        assert!(!p.busy());
    }

    #[test]
    fn stop_skips_what_waits_behind_a_bound_motion() {
        let stop = AtomicBool::new(false);
        let mut p = performer();
        let mut events = Vec::new();
        p.cue(cue(1, 20, false));
        p.cue(cue(2, 5, true));
        await_event(&mut p, &mut events, |e| {
            matches!(e, Event::Started { id: 1, .. })
        });
        p.stop();
        events.extend(p.wait_idle(&stop));
        assert!(
            events.iter().any(|e| matches!(
                e,
                Event::Finished {
                    id: 1,
                    interrupted: true,
                    ..
                }
            )),
            "{events:?}"
        );
        assert!(
            events
                .iter()
                .any(|e| matches!(e, Event::Skipped { id: 2, .. })),
            "{events:?}"
        );
        assert!(!p.busy());
    }
}
