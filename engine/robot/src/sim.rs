//! A KHR-1 simulator: two RCB-1 boards behind a pseudo-terminal, speaking the real protocol.
//!
//! The host side opens the printed device path exactly as it would open the robot's serial
//! cable. The boards keep current and home positions, trims, 40 motions × 100 positions, four
//! scenarios and the switch bits, count EEPROM writes (board memory wears; streaming is why
//! adverb does not rewrite it per variant), reply with correct checksums, and stay silent on a
//! bad checksum as a real board does. The line's byte rate is emulated (11,520 bytes/s at
//! 115200 8N1) with a per-reply latency, and faults can be injected: dropped, corrupted and
//! delayed bytes, and a port that disappears. Every frame accepted is logged to a CSV.

use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde::Deserialize;
use serialport::TTYPort;

use crate::clock::sleep_until;
use crate::rcb1::{self, CHANNELS, Positions, Reply, Request};
use adverb_motion::config::{self, ConfigError};
use adverb_motion::robot::Timing;

/// Bytes per second at 115200 baud, 8N1 (ten bits a byte).
pub const LINE_BYTES_PER_S: f64 = 11_520.0;

/// A partial command older than this is discarded: how the board finds the start of the next
/// command after a lost byte (the host's retry comes a whole reply timeout later).
const RESYNC_GAP: Duration = Duration::from_millis(10);

/// Faults to inject. Percentages are per byte (drop, corrupt) or per reply (delay).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Faults {
    /// Percent of bytes, in either direction, lost on the line.
    pub drop_percent: f64,
    /// Percent of bytes, in either direction, with one of bits 0..=6 flipped (a flipped bit 7
    /// is invisible to the RCB-1's 7-bit checksum, on a real line too).
    pub corrupt_percent: f64,
    /// Percent of replies held back by `delay_ms`.
    pub delay_percent: f64,
    /// How long a delayed reply is held, milliseconds (default 50: past the 30 ms timeout).
    pub delay_ms: f64,
    /// Close the port after this many frames, as if the cable were pulled.
    pub vanish_after_frames: Option<u64>,
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            drop_percent: 0.0,
            corrupt_percent: 0.0,
            delay_percent: 0.0,
            delay_ms: 50.0,
            vanish_after_frames: None,
        }
    }
}

impl Faults {
    /// Reads a faults TOML file (keys as the field names).
    pub fn load(path: &Path) -> Result<Faults, ConfigError> {
        let faults: Faults = config::parse(&config::read(path)?, path)?;
        faults.check(path)?;
        Ok(faults)
    }

    /// Checks the percentages and the delay.
    pub fn check(&self, path: &Path) -> Result<(), ConfigError> {
        for (key, v) in [
            ("drop_percent", self.drop_percent),
            ("corrupt_percent", self.corrupt_percent),
            ("delay_percent", self.delay_percent),
        ] {
            if !(0.0..=100.0).contains(&v) {
                return Err(ConfigError::invalid(
                    path,
                    None,
                    key,
                    "must be within 0..=100",
                ));
            }
        }
        if !(self.delay_ms.is_finite() && self.delay_ms >= 0.0) {
            return Err(ConfigError::invalid(path, None, "delay_ms", "must be >= 0"));
        }
        Ok(())
    }
}

/// How the simulator behaves.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// The home pose of all slots, board after board (`boards × 12` values).
    pub home: Vec<u8>,
    /// Bytes per second of the emulated line, or `None` for no line-rate emulation.
    pub bytes_per_s: Option<f64>,
    /// Time between a command's last byte and its reply's first.
    pub reply_latency: Duration,
    /// Faults to inject.
    pub faults: Faults,
    /// Seed of the fault generator, so a faulty run can be repeated.
    pub seed: u64,
    /// Where to log accepted frames (CSV), if anywhere.
    pub log: Option<PathBuf>,
    /// How long the servos take to reach a position (the robot profile's model).
    pub timing: Timing,
}

impl SimConfig {
    /// A faithful KHR-1: the profile's home pose, line rate on, 0.5 ms reply latency, no faults.
    pub fn khr1(robot: &adverb_motion::robot::RobotProfile) -> SimConfig {
        SimConfig {
            home: robot.home_positions(),
            bytes_per_s: Some(LINE_BYTES_PER_S),
            reply_latency: Duration::from_micros(500),
            faults: Faults::default(),
            seed: 1,
            log: None,
            timing: robot.timing.clone(),
        }
    }
}

/// Counters of what the simulator saw, readable while it runs.
#[derive(Debug, Default)]
pub struct SimStats {
    /// Commands decoded and answered.
    pub commands: AtomicU64,
    /// Frames accepted (an `FD` to the last board completes a frame).
    pub frames: AtomicU64,
    /// Commands ignored for a bad checksum, unknown code or out-of-range value.
    pub rejected: AtomicU64,
    /// Bytes dropped by fault injection.
    pub dropped: AtomicU64,
    /// Bytes corrupted by fault injection.
    pub corrupted: AtomicU64,
    /// Replies delayed by fault injection.
    pub delayed: AtomicU64,
    /// Writes to board EEPROM (stored motions, scenarios, home, trims, IDs).
    pub eeprom_writes: AtomicU64,
}

impl SimStats {
    fn bump(counter: &AtomicU64) {
        counter.fetch_add(1, Ordering::Relaxed);
    }

    /// A one-line summary.
    pub fn summary(&self) -> String {
        let g = |c: &AtomicU64| c.load(Ordering::Relaxed);
        format!(
            "{} frames, {} commands, {} rejected, {} bytes dropped, {} corrupted, {} replies \
             delayed, {} EEPROM writes",
            g(&self.frames),
            g(&self.commands),
            g(&self.rejected),
            g(&self.dropped),
            g(&self.corrupted),
            g(&self.delayed),
            g(&self.eeprom_writes)
        )
    }
}

/// One RCB-1 board's state.
#[derive(Debug, Clone)]
struct Board {
    id: u8,
    current: Positions,
    home: Positions,
    trims: rcb1::Trims,
    motions: Vec<Vec<(u8, Positions)>>,
    motion_counts: [u8; rcb1::MOTIONS as usize],
    scenarios: [[u8; rcb1::SCENARIO_ENTRIES as usize]; rcb1::SCENARIOS as usize],
    scenario_counts: [u8; rcb1::SCENARIOS as usize],
    switches: u8,
    remote_keys: Vec<[u8; 3]>,
    /// Keyframes being played from memory: (speed, target), oldest first.
    playing: Vec<(u8, Positions)>,
    /// When the current keyframe (stored, or streamed with `FD`) started, and the pose it
    /// started from.
    keyframe_start: Option<(Instant, Positions)>,
    timing: Timing,
}

/// How long a servo at `speed` takes to travel from `from` to `to` by `timing` (only real
/// angles count; special values such as 0xE1 do not move a servo).
pub fn travel_time(timing: &Timing, from: &Positions, to: &Positions, speed: u8) -> Duration {
    let degrees = from
        .iter()
        .zip(to)
        .filter(|(a, b)| **a <= rcb1::MAX_ANGLE && **b <= rcb1::MAX_ANGLE)
        .map(|(&a, &b)| a.abs_diff(b))
        .max()
        .unwrap_or(0);
    Duration::from_secs_f64(timing.move_s(f64::from(degrees), speed))
}

impl Board {
    fn new(id: u8, home: Positions, timing: Timing) -> Board {
        Board {
            id,
            current: home,
            home,
            trims: [0; CHANNELS],
            motions: vec![vec![(4, home); rcb1::POSITIONS as usize]; rcb1::MOTIONS as usize],
            motion_counts: [0; rcb1::MOTIONS as usize],
            scenarios: [[0; rcb1::SCENARIO_ENTRIES as usize]; rcb1::SCENARIOS as usize],
            scenario_counts: [0; rcb1::SCENARIOS as usize],
            switches: rcb1::SWITCH_MOTION,
            remote_keys: vec![[0; 3]; 256],
            playing: Vec::new(),
            keyframe_start: None,
            timing,
        }
    }

    /// Where the servos are heading: the last keyframe queued, or where they are.
    fn target(&self) -> Positions {
        self.playing.last().map_or(self.current, |&(_, t)| t)
    }

    /// When the keyframe in progress is reached by the timing model, if one is.
    fn reached_at(&self) -> Option<Instant> {
        let (&(speed, target), (start, from)) = (self.playing.first()?, self.keyframe_start?);
        Some(start + travel_time(&self.timing, &from, &target, speed))
    }

    /// Advances playback of stored motions to `now`: each keyframe starts when the one before
    /// it ended, so observing the board less often does not slow it down.
    fn advance(&mut self, now: Instant) {
        while let Some(&(speed, target)) = self.playing.first() {
            let (start, from) = *self.keyframe_start.get_or_insert((now, self.current));
            let total = travel_time(&self.timing, &from, &target, speed);
            let t = now.saturating_duration_since(start);
            if t >= total {
                self.current = target;
                self.playing.remove(0);
                self.keyframe_start = Some((start + total, target));
                continue;
            }
            let f = t.as_secs_f64() / total.as_secs_f64();
            for ((c, a), b) in self.current.iter_mut().zip(from).zip(target) {
                if a <= rcb1::MAX_ANGLE && b <= rcb1::MAX_ANGLE {
                    *c = (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
                }
            }
            return;
        }
        self.keyframe_start = None;
    }

    fn queue_motion(&mut self, motion: u8, now: Instant) {
        if self.playing.is_empty() {
            self.keyframe_start = Some((now, self.current));
        }
        let m = usize::from(motion);
        let count = usize::from(self.motion_counts[m]);
        self.playing.extend_from_slice(&self.motions[m][..count]);
    }

    /// Acts on a command addressed to this board; returns the reply and whether EEPROM was
    /// written.
    fn handle(&mut self, request: &Request, now: Instant) -> (Reply, bool) {
        use Request::*;
        let motions_on = self.switches & rcb1::SWITCH_MOTION != 0;
        match *request {
            SetBoardId { id } => {
                self.id = id;
                (Reply::Ack, true)
            }
            GetBoardId => (Reply::BoardId(self.id), false),
            SetPositions {
                speed, positions, ..
            } => {
                // The servos travel from wherever they are, at the speed byte's pace (the timing
                // model): reading the positions mid-move gives the pose on the way.
                self.playing.clear();
                self.playing.push((speed, positions));
                self.keyframe_start = Some((now, self.current));
                (Reply::Ack, false)
            }
            GetPositions { .. } => (Reply::Positions(self.current), false),
            SetHomeFromCurrent { .. } => {
                self.home = self.current;
                (Reply::Ack, true)
            }
            GetHome { .. } => (Reply::Positions(self.home), false),
            WriteMotionPosition {
                motion,
                position,
                speed,
                positions,
                ..
            } => {
                self.motions[usize::from(motion)][usize::from(position)] = (speed, positions);
                (Reply::Ack, true)
            }
            ReadMotionPosition {
                motion, position, ..
            } => {
                let (speed, positions) = self.motions[usize::from(motion)][usize::from(position)];
                (Reply::MotionPosition { speed, positions }, false)
            }
            SetMotionCount { motion, count, .. } => {
                self.motion_counts[usize::from(motion)] = count;
                (Reply::Ack, true)
            }
            GetMotionCount { motion, .. } => {
                (Reply::Byte(self.motion_counts[usize::from(motion)]), false)
            }
            SetScenarioEntry {
                scenario,
                index,
                motion,
                ..
            } => {
                self.scenarios[usize::from(scenario)][usize::from(index)] = motion;
                (Reply::Ack, true)
            }
            GetScenarioEntry {
                scenario, index, ..
            } => (
                Reply::Byte(self.scenarios[usize::from(scenario)][usize::from(index)]),
                false,
            ),
            SetScenarioCount {
                scenario, count, ..
            } => {
                self.scenario_counts[usize::from(scenario)] = count;
                (Reply::Ack, true)
            }
            GetScenarioCount { scenario, .. } => (
                Reply::Byte(self.scenario_counts[usize::from(scenario)]),
                false,
            ),
            SetSwitches { bits, .. } => {
                self.switches = bits;
                (Reply::Ack, false)
            }
            GetSwitches { .. } => (Reply::Byte(self.switches), false),
            PlayMotion { motion, .. } => {
                if motions_on {
                    self.queue_motion(motion, now);
                }
                (Reply::Ack, false)
            }
            PlayScenario { scenario, .. } => {
                if motions_on {
                    let s = usize::from(scenario);
                    let count = usize::from(self.scenario_counts[s]);
                    for i in 0..count {
                        let m = self.scenarios[s][i];
                        if m < rcb1::MOTIONS {
                            self.queue_motion(m, now);
                        }
                    }
                }
                (Reply::Ack, false)
            }
            SetRemoteKey { key, entry, .. } => {
                self.remote_keys[usize::from(key)] = entry;
                (Reply::Ack, true)
            }
            GetRemoteKey { key, .. } => {
                (Reply::RemoteKey(self.remote_keys[usize::from(key)]), false)
            }
            SetTrims { trims, .. } => {
                self.trims = trims;
                (Reply::Ack, true)
            }
            GetTrims { .. } => (Reply::Trims(self.trims), false),
        }
    }
}

/// A running simulator. Dropping it stops the simulator and closes the port.
pub struct Simulator {
    path: String,
    stats: Arc<SimStats>,
    boards: Arc<Mutex<Vec<Board>>>,
    worker: crate::pty::Worker,
}

/// What a board's memory holds, for tests and the `sim` command's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardSnapshot {
    pub id: u8,
    pub current: Positions,
    pub home: Positions,
    pub trims: rcb1::Trims,
    pub switches: u8,
    /// The stored keyframes of each motion (as many as its count says).
    pub motions: Vec<Vec<(u8, Positions)>>,
    /// The stored motion indices of each scenario.
    pub scenarios: Vec<Vec<u8>>,
}

impl Simulator {
    /// Opens a pseudo-terminal pair and starts the boards behind its master side.
    pub fn start(config: SimConfig) -> io::Result<Simulator> {
        if config.home.is_empty() || !config.home.len().is_multiple_of(CHANNELS) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "home has {} values; it needs 12 per board",
                    config.home.len()
                ),
            ));
        }
        let (master, path) = crate::pty::pair()?;
        let boards: Vec<Board> = config
            .home
            .chunks(CHANNELS)
            .enumerate()
            .map(|(i, h)| {
                Board::new(
                    i as u8,
                    h.try_into().expect("12 per board"),
                    config.timing.clone(),
                )
            })
            .collect();
        let boards = Arc::new(Mutex::new(boards));
        let stop = Arc::new(AtomicBool::new(false));
        let stats = Arc::new(SimStats::default());
        let log = match &config.log {
            Some(p) => Some(FrameLog::create(p, config.home.len())?),
            None => None,
        };
        let mut line = Line {
            config,
            master,
            boards: boards.clone(),
            stop: stop.clone(),
            stats: stats.clone(),
            log,
            rng: fastrand::Rng::new(),
            started: Instant::now(),
        };
        line.rng.seed(line.config.seed);
        let worker = crate::pty::Worker::start("khr1-sim", stop, move || line.run())?;
        Ok(Simulator {
            path,
            stats,
            boards,
            worker,
        })
    }

    /// The device path the host opens.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Live counters.
    pub fn stats(&self) -> &SimStats {
        &self.stats
    }

    /// The boards' state now.
    pub fn snapshot(&self) -> Vec<BoardSnapshot> {
        let mut boards = self.boards.lock().expect("simulator lock");
        let now = Instant::now();
        boards
            .iter_mut()
            .map(|b| {
                b.advance(now);
                BoardSnapshot {
                    id: b.id,
                    current: b.current,
                    home: b.home,
                    trims: b.trims,
                    switches: b.switches,
                    motions: (0..b.motions.len())
                        .map(|m| b.motions[m][..usize::from(b.motion_counts[m])].to_vec())
                        .collect(),
                    scenarios: (0..b.scenarios.len())
                        .map(|s| b.scenarios[s][..usize::from(b.scenario_counts[s])].to_vec())
                        .collect(),
                }
            })
            .collect()
    }

    /// True while the simulator runs (false once it stopped or its port vanished).
    pub fn is_running(&self) -> bool {
        self.worker.is_running()
    }

    /// Stops the simulator, closes the port and flushes the log.
    pub fn stop(mut self) -> io::Result<()> {
        self.worker.shutdown()
    }
}

/// The CSV log of accepted frames: `time_s,speed,reached_s,p0..pN`: when the frame's last `FD`
/// arrived, its speed byte, when the timing model has the servos reach it, and the pose sent.
struct FrameLog {
    out: io::BufWriter<std::fs::File>,
}

impl FrameLog {
    fn create(path: &Path, slots: usize) -> io::Result<FrameLog> {
        let mut out = io::BufWriter::new(std::fs::File::create(path)?);
        write!(out, "time_s,speed,reached_s")?;
        for i in 0..slots {
            write!(out, ",p{i}")?;
        }
        writeln!(out)?;
        Ok(FrameLog { out })
    }

    fn frame(
        &mut self,
        started: Instant,
        now: Instant,
        speed: u8,
        boards: &[Board],
    ) -> io::Result<()> {
        let reached = boards
            .iter()
            .filter_map(Board::reached_at)
            .max()
            .unwrap_or(now);
        let s = |t: Instant| t.duration_since(started).as_secs_f64();
        write!(self.out, "{:.6},{speed},{:.6}", s(now), s(reached))?;
        for p in boards.iter().flat_map(Board::target) {
            write!(self.out, ",{p}")?;
        }
        writeln!(self.out)
    }
}

/// The simulator thread: the line and the boards on it.
struct Line {
    config: SimConfig,
    master: TTYPort,
    boards: Arc<Mutex<Vec<Board>>>,
    stop: Arc<AtomicBool>,
    stats: Arc<SimStats>,
    log: Option<FrameLog>,
    rng: fastrand::Rng,
    started: Instant,
}

impl Line {
    fn byte_time(&self) -> Duration {
        self.config
            .bytes_per_s
            .map_or(Duration::ZERO, |r| Duration::from_secs_f64(1.0 / r))
    }

    /// Applies the drop and corrupt faults to one byte.
    fn through_line(&mut self, b: u8) -> Option<u8> {
        let f = &self.config.faults;
        if f.drop_percent > 0.0 && self.rng.f64() * 100.0 < f.drop_percent {
            SimStats::bump(&self.stats.dropped);
            return None;
        }
        if f.corrupt_percent > 0.0 && self.rng.f64() * 100.0 < f.corrupt_percent {
            SimStats::bump(&self.stats.corrupted);
            // Bits 0..=6 only: a flipped bit 7 leaves every 7-bit checksum unchanged, so no host
            // could notice it; injecting it would test luck, not the driver.
            return Some(b ^ (1 << self.rng.u8(0..7)));
        }
        Some(b)
    }

    fn run(mut self) -> io::Result<()> {
        let byte_time = self.byte_time();
        let mut buf = [0u8; 256];
        let mut pending: Vec<u8> = Vec::with_capacity(32);
        let mut last_byte = Instant::now();
        // When the last byte received so far has fully arrived on the emulated wire.
        let mut wire = Instant::now();
        while !self.stop.load(Ordering::Relaxed) {
            let n = match self.master.read(&mut buf) {
                Ok(n) => n,
                Err(e) if e.kind() == io::ErrorKind::TimedOut => continue,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                // No host has the port open (the pty reports a hang-up): wait for one.
                Err(_) => {
                    std::thread::sleep(Duration::from_millis(2));
                    continue;
                }
            };
            let arrival = Instant::now();
            for &raw in &buf[..n] {
                wire = wire.max(arrival) + byte_time;
                let Some(b) = self.through_line(raw) else {
                    continue;
                };
                if !pending.is_empty() && arrival.duration_since(last_byte) > RESYNC_GAP {
                    SimStats::bump(&self.stats.rejected);
                    pending.clear();
                }
                last_byte = arrival;
                if pending.is_empty() && rcb1::request_len(b).is_none() {
                    SimStats::bump(&self.stats.rejected);
                    continue;
                }
                pending.push(b);
                if Some(pending.len()) != rcb1::request_len(pending[0]) {
                    continue;
                }
                let command = std::mem::take(&mut pending);
                if !self.command(&command, wire)? {
                    return Ok(());
                }
            }
        }
        if let Some(log) = &mut self.log {
            log.out.flush()?;
        }
        Ok(())
    }

    /// Handles one whole command that finished arriving at `wire`. Returns false when the
    /// port vanishes (fault injection).
    fn command(&mut self, bytes: &[u8], wire: Instant) -> io::Result<bool> {
        if let Some(n) = self.config.faults.vanish_after_frames
            && self.stats.frames.load(Ordering::Relaxed) >= n
        {
            // The cable is pulled: the command after the last frame finds no robot.
            if let Some(log) = &mut self.log {
                log.out.flush()?;
            }
            return Ok(false);
        }
        let request = match Request::decode(bytes) {
            Ok(r) => r,
            Err(_) => {
                // A real board does not ACK what it cannot read.
                SimStats::bump(&self.stats.rejected);
                return Ok(true);
            }
        };
        let reply = {
            let mut boards = self.boards.lock().expect("simulator lock");
            // The board acts when the command's last byte arrived (wire time), not when this
            // thread got to it: a busy host must not shift the servos' moves against the log.
            let now = wire;
            boards.iter_mut().for_each(|b| b.advance(now));
            let last_id = boards.last().map(|b| b.id);
            let target = match request {
                Request::SetBoardId { .. } | Request::GetBoardId => boards.first_mut(),
                _ => boards.iter_mut().find(|b| b.id == request.board()),
            };
            let Some(board) = target else {
                // No board with that ID on the line: nobody answers.
                SimStats::bump(&self.stats.rejected);
                return Ok(true);
            };
            let (reply, eeprom) = board.handle(&request, now);
            if eeprom {
                SimStats::bump(&self.stats.eeprom_writes);
            }
            SimStats::bump(&self.stats.commands);
            if let Request::SetPositions { board, speed, .. } = request
                && Some(board) == last_id
            {
                SimStats::bump(&self.stats.frames);
                if let Some(log) = &mut self.log {
                    log.frame(self.started, wire, speed, &boards)?;
                    // A frame a line (at most the line's ~70 frames a second): the log can be
                    // watched while the robot plays.
                    log.out.flush()?;
                }
            }
            reply
        };
        let mut out = request.encode_reply(&reply);
        out.retain_mut(|b| match self.through_line(*b) {
            Some(v) => {
                *b = v;
                true
            }
            None => false,
        });
        let mut start = wire + self.config.reply_latency;
        let f = &self.config.faults;
        if f.delay_percent > 0.0 && self.rng.f64() * 100.0 < f.delay_percent {
            SimStats::bump(&self.stats.delayed);
            start += Duration::from_secs_f64(f.delay_ms / 1000.0);
        }
        // The host sees the reply when its last byte has crossed the line.
        sleep_until(start + self.byte_time() * out.len() as u32);
        // A host that went away mid-command is not an error of the simulator.
        let _ = self.master.write_all(&out);
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Faults, ConfigError> {
        let faults: Faults = config::parse(text, Path::new("faults.toml"))?;
        faults.check(Path::new("faults.toml"))?;
        Ok(faults)
    }

    #[test]
    fn faults_files_parse_with_defaults_and_errors() {
        let f = parse("drop_percent = 2.5\nvanish_after_frames = 10\n").unwrap();
        assert_eq!(f.drop_percent, 2.5);
        assert_eq!(f.vanish_after_frames, Some(10));
        assert_eq!(f.delay_ms, 50.0);
        let e = parse("corrupt_percent = 120\n").unwrap_err().to_string();
        assert!(
            e.contains("`corrupt_percent`: must be within 0..=100"),
            "{e}"
        );
        let e = parse("dropp_percent = 1\n").unwrap_err().to_string();
        assert!(
            e.starts_with("faults.toml:1:1: unknown field `dropp_percent`"),
            "{e}"
        );
    }

    #[test]
    fn travel_time_follows_the_speed_model() {
        let a = [90; CHANNELS];
        let mut b = a;
        b[3] = 120;
        // 30 degrees at speed 0 (2.8 ms/degree) = 84 ms; small moves count as 10 degrees.
        let t = Timing::default();
        assert_eq!(travel_time(&t, &a, &b, 0), Duration::from_secs_f64(0.084));
        assert_eq!(travel_time(&t, &a, &a, 7), Duration::from_secs_f64(0.178));
    }
}
