//! The robot commands of the `adverb` binary: `sim`, `play` and `robot`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use adverb_motion::robot::RobotProfile;
use adverb_robot::driver::DriverOptions;
use adverb_robot::dynamixel::sim::BusFaults;
use adverb_robot::line::{Line, Output, RobotPort};
use adverb_robot::player::{self, Frames};
use adverb_robot::sim::{Faults, LINE_BYTES_PER_S, SimConfig, Simulator};

use super::shutdown::{self, STOP, catch_signals, stopping};

/// How the simulator behaves (for `adverb sim`, and `--port sim` of `play` and `robot`).
#[derive(Args, Clone)]
pub struct SimArgs {
    /// Do not emulate the line's byte rate (replies come as fast as the pty carries them).
    #[arg(long)]
    pub no_line_rate: bool,
    /// The emulated line's rate in bytes per second (115200 baud 8N1 carries 11520).
    #[arg(long, value_name = "N", default_value_t = LINE_BYTES_PER_S)]
    pub bytes_per_s: f64,
    /// Time from a command's last byte to its reply's first, milliseconds.
    #[arg(long, value_name = "MS", default_value_t = 0.5)]
    pub latency_ms: f64,
    /// A faults TOML file (drop_percent, corrupt_percent, delay_percent, delay_ms,
    /// vanish_after_frames); the flags below override it.
    #[arg(long, value_name = "FILE")]
    pub faults: Option<PathBuf>,
    /// Percent of bytes lost on the line.
    #[arg(long, value_name = "PERCENT")]
    pub drop: Option<f64>,
    /// Percent of bytes with a flipped bit.
    #[arg(long, value_name = "PERCENT")]
    pub corrupt: Option<f64>,
    /// Percent of replies held back past the timeout (see --delay-ms).
    #[arg(long, value_name = "PERCENT")]
    pub delay: Option<f64>,
    /// How long a delayed reply is held, milliseconds.
    #[arg(long, value_name = "MS")]
    pub delay_ms: Option<f64>,
    /// Close the port after N frames, as if the cable were pulled.
    #[arg(long, value_name = "N")]
    pub vanish_after: Option<u64>,
    /// Log every accepted frame (arrival time, speed, when the servos reach it by the timing
    /// model, 24 positions) to this CSV.
    #[arg(long = "sim-log", value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Seed of the fault generator.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub fault_seed: u64,
    /// Dynamixel buses: leave these servo ids off the simulated bus, as if unplugged.
    #[arg(long, value_name = "ID,ID", value_delimiter = ',')]
    pub missing: Vec<u8>,
    /// Dynamixel buses: percent of status packets that carry an error bit (1.0: overheating;
    /// 2.0: the hardware alert).
    #[arg(long, value_name = "PERCENT")]
    pub error_bit: Option<f64>,
}

impl SimArgs {
    /// The KHR-1 simulator's configuration.
    pub fn config(&self, robot: &RobotProfile) -> Result<SimConfig> {
        if !self.missing.is_empty() || self.error_bit.is_some() {
            bail!(
                "--missing and --error-bit are for a robot file's Dynamixel buses, not the {}'s \
                 RCB-1 boards",
                robot.name
            );
        }
        let mut faults = match &self.faults {
            Some(path) => Faults::load(path)?,
            None => Faults::default(),
        };
        if let Some(v) = self.drop {
            faults.drop_percent = v;
        }
        if let Some(v) = self.corrupt {
            faults.corrupt_percent = v;
        }
        if let Some(v) = self.delay {
            faults.delay_percent = v;
        }
        if let Some(v) = self.delay_ms {
            faults.delay_ms = v;
        }
        if self.vanish_after.is_some() {
            faults.vanish_after_frames = self.vanish_after;
        }
        faults.check(Path::new("<command line>"))?;
        if !(self.latency_ms.is_finite() && self.latency_ms >= 0.0) {
            bail!("--latency-ms must be >= 0");
        }
        if !(self.bytes_per_s.is_finite() && self.bytes_per_s > 0.0) {
            bail!("--bytes-per-s must be positive");
        }
        let mut config = SimConfig::khr1(robot);
        config.bytes_per_s = (!self.no_line_rate).then_some(self.bytes_per_s);
        config.reply_latency = Duration::from_secs_f64(self.latency_ms / 1000.0);
        config.faults = faults;
        config.seed = self.fault_seed;
        config.log = self.log.clone();
        Ok(config)
    }

    /// The faults of a simulated Dynamixel bus: the flags it shares with the RCB-1 simulator
    /// (--drop, --corrupt) and its own (--error-bit, --missing); the RCB-1's own ones are
    /// refused, not ignored.
    pub fn bus_faults(&self, robot: &RobotProfile) -> Result<BusFaults> {
        let rcb1_only = [
            ("--faults", self.faults.is_some()),
            ("--delay", self.delay.is_some()),
            ("--delay-ms", self.delay_ms.is_some()),
            ("--vanish-after", self.vanish_after.is_some()),
            ("--sim-log", self.log.is_some()),
            ("--no-line-rate", self.no_line_rate),
            ("--bytes-per-s", self.bytes_per_s != LINE_BYTES_PER_S),
        ];
        if let Some((flag, _)) = rcb1_only.iter().find(|(_, given)| *given) {
            bail!(
                "{flag} is for the RCB-1 simulator; the {}'s Dynamixel buses are simulated at \
                 each bus's baud, with --drop and --corrupt",
                robot.name
            );
        }
        let faults = BusFaults {
            drop_percent: self.drop.unwrap_or(0.0),
            corrupt_percent: self.corrupt.unwrap_or(0.0),
            error_percent: self.error_bit.unwrap_or(0.0),
            missing: self.missing.clone(),
        };
        let ids: Vec<u8> = robot
            .servos
            .iter()
            .flat_map(|m| m.servos.values().map(|s| s.id))
            .collect();
        if let Some(id) = self.missing.iter().find(|id| !ids.contains(id)) {
            bail!("--missing {id}: the {} has no servo {id}", robot.name);
        }
        for (flag, v) in [
            ("--drop", faults.drop_percent),
            ("--corrupt", faults.corrupt_percent),
            ("--error-bit", faults.error_percent),
        ] {
            if !(0.0..=100.0).contains(&v) {
                bail!("{flag} {v} is outside 0..=100 percent");
            }
        }
        Ok(faults)
    }
}

/// Where the robot is and how to talk to it.
#[derive(Args, Clone)]
pub struct PortArgs {
    /// The serial device of the robot (e.g. /dev/ttyUSB0, or the path `adverb sim` printed),
    /// or `sim` for an in-process simulator.
    #[arg(long, value_name = "DEV")]
    pub port: String,
    /// How long to wait for a board's reply, milliseconds.
    #[arg(long, value_name = "MS", default_value_t = 30)]
    pub timeout_ms: u64,
    #[command(flatten)]
    pub sim: SimArgs,
}

/// `--port`'s value: `sim` is the in-process simulator (the RCB-1 boards', or one for each of
/// a robot file's buses), anything else a device (or `BUS=DEVICE,…`).
pub fn robot_port(port: &str, sim: &SimArgs, robot: &RobotProfile) -> Result<RobotPort> {
    Ok(match port {
        "sim" if robot.servos.is_some() => RobotPort::BusSim {
            faults: sim.bus_faults(robot)?,
            seed: sim.fault_seed,
        },
        "sim" => RobotPort::Sim(sim.config(robot)?),
        device => RobotPort::Device(device.to_string()),
    })
}

impl PortArgs {
    /// The driver's patience: `--timeout-ms`.
    fn options(&self) -> DriverOptions {
        DriverOptions {
            timeout: Duration::from_millis(self.timeout_ms),
            ..DriverOptions::default()
        }
    }

    /// Opens the line to `robot`.
    pub fn open(&self, robot: &RobotProfile) -> Result<Line> {
        Ok(robot_port(&self.port, &self.sim, robot)?.open(robot, self.options())?)
    }
}

/// Stops the in-process simulator of `line`, if any, and says what it saw.
fn finish(line: Line) -> Result<()> {
    drop(line.output);
    if let Some(sim) = line.sim {
        eprintln!("simulator: {}", sim.summary());
        sim.stop().context("stopping the simulator")?;
    }
    Ok(())
}

/// `adverb sim`: runs the simulator until a signal (Ctrl-C, SIGTERM, SIGHUP) asks it to end,
/// then flushes its log; exits 128 + the signal.
pub fn sim(robot: &str, args: &SimArgs) -> Result<ExitCode> {
    let robot = RobotProfile::resolve(robot)?;
    if let Some(map) = &robot.servos {
        return sim_buses(&robot, map, args);
    }
    let sim = Simulator::start(args.config(&robot)?).context("starting the simulator")?;
    catch_signals();
    println!("{}", sim.path());
    eprintln!(
        "{} simulator ({} boards) on {} — use it as --port {}; Ctrl-C stops",
        robot.name,
        robot.boards,
        sim.path(),
        sim.path()
    );
    while !stopping() && sim.is_running() {
        std::thread::sleep(Duration::from_millis(50));
    }
    if !sim.is_running() {
        eprintln!("the port vanished (fault injection)");
    }
    eprintln!("{}", sim.stats().summary());
    sim.stop().context("stopping the simulator")?;
    Ok(shutdown::status())
}

/// `adverb sim` for a robot file's robot: a simulated Dynamixel bus per bus of its servo map,
/// each printed as `BUS=DEVICE` (what `adverb robot --port` takes), until a signal.
fn sim_buses(
    robot: &RobotProfile,
    map: &adverb_motion::robot::servo_map::ServoMap,
    args: &SimArgs,
) -> Result<ExitCode> {
    let faults = args.bus_faults(robot)?;
    let sims = adverb_robot::dynamixel::servos::simulate(robot, &faults, args.fault_seed)?;
    catch_signals();
    let ports: Vec<String> = sims
        .iter()
        .map(|(bus, s)| format!("{bus}={}", s.path()))
        .collect();
    for port in &ports {
        println!("{port}");
    }
    eprintln!(
        "{} simulator ({} Dynamixel buses, {} servos) — use it as --port {}; Ctrl-C stops",
        robot.name,
        sims.len(),
        map.servos.len(),
        ports.join(",")
    );
    while !stopping() {
        std::thread::sleep(Duration::from_millis(50));
    }
    for (bus, s) in sims {
        eprintln!("{bus}: {}", s.stats().summary());
        s.stop().context("stopping the simulator")?;
    }
    Ok(shutdown::status())
}

/// Plays `motion` (already through its chain and clamped) on the robot. Returns false when
/// Ctrl-C stopped it early.
pub fn play(
    motion: &adverb_motion::Motion,
    robot: &RobotProfile,
    port: &PortArgs,
    speed: Option<u8>,
    rate_hz: Option<f64>,
    balance: Balance,
) -> Result<bool> {
    let mut line = port.open(robot)?;
    let start = line
        .output
        .pose(robot)
        .context("reading the robot's pose before playing")?;
    let frames = Frames::new(motion, robot, Some(&start), speed, rate_hz)?;
    if let Some(what) = frames.adjustments(robot) {
        eprintln!("note: {what}");
    }
    if let Ok(mass) = robot.mass_model() {
        let report = frames.balance(&mass, &start);
        if let Some(warning) = report.warning() {
            eprintln!("warning: balance: {warning}");
        }
        let real = !matches!(port.port.as_str(), "sim");
        if real && report.tips_over() && !balance.allow_unbalanced {
            finish(line)?;
            bail!(
                "not sent to {}: the {} would fall ({}). A simulator cannot fall, a robot can: \
                 add `--effect balance`, or pass --allow-unbalanced to send it all the same",
                port.port,
                robot.name,
                report.describe(adverb_motion::robot::balance::Measure::Dynamic)
            );
        }
    }
    catch_signals();
    let timing = match (&motion.durations, rate_hz) {
        (Some(_), None) => "keyframe timing".to_string(),
        _ => format!("{} Hz", rate_hz.unwrap_or(motion.rate_hz)),
    };
    eprintln!(
        "playing {} frames ({timing}, {:.2} s) on {}",
        frames.len(),
        frames.total_s(),
        line.path
    );
    let result = player::play(&mut line.output, &frames, &STOP, false);
    let outcome = match result {
        Ok(report) => {
            if report.interrupted {
                eprintln!(
                    "stopped by {} after {} frames; the robot holds its pose",
                    shutdown::cause(),
                    report.frames
                );
            }
            println!("{report}");
            Ok(!report.interrupted)
        }
        Err(e) => Err(anyhow::Error::new(e).context("the motion did not finish")),
    };
    finish(line)?;
    outcome
}

/// What `play` does with a motion that would fall.
#[derive(Debug, Clone, Copy, Default)]
pub struct Balance {
    /// Send it to a real port all the same.
    pub allow_unbalanced: bool,
}

/// `adverb robot <action>`.
#[derive(Subcommand, Clone)]
pub enum RobotAction {
    /// Print the current servo positions.
    GetPos,
    /// Ping every servo of a robot file's Dynamixel buses: each one's id, the model it reports
    /// and the model the robot file says.
    Ping,
    /// Capture the current pose as a one-frame adverb CSV: a posture (for the posture effect
    /// and the rules' physical states) or a key to start a motion from.
    ///
    /// The boards report where their servos are; capture reads until the servos stopped
    /// moving. The KHR-1's servos (KRS-784) have no torque-off the boards can command, so a pose
    /// is set by commands (`adverb play`, the studio), not by moving the limbs by hand.
    Capture {
        /// Write it to this file [default: print it].
        #[arg(short, long, value_name = "FILE")]
        output: Option<PathBuf>,
        /// Save it by name in the data folder's postures (`postures/NAME.csv`), where the
        /// posture effect and the rules find it by name.
        #[arg(long, value_name = "NAME")]
        save_posture: Option<String>,
        /// Replace a saved posture of that name.
        #[arg(long, requires = "save_posture")]
        force: bool,
        /// With --save-posture, the data folder [default: $ADVERB_DATA_DIR, else
        /// ~/.local/share/adverb].
        #[arg(long, value_name = "DIR", requires = "save_posture")]
        data: Option<PathBuf>,
    },
    /// Print the home position (or, with --set, make the current pose the home position).
    Home {
        /// Store the current pose as home (an EEPROM write).
        #[arg(long)]
        set: bool,
    },
    /// Move to the stored home position.
    GoHome {
        /// Servo speed, 0 (fastest) ..= 7.
        #[arg(long, default_value_t = 4)]
        speed: u8,
    },
    /// Print the servo trims (or set them with --set).
    Trims {
        /// All 24 trims, comma-separated, each −20..=19.
        #[arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            value_name = "T,T,..."
        )]
        set: Option<Vec<i8>>,
    },
    /// Store a motion in board memory (at most 100 positions; slots 0..=39).
    Upload {
        /// The motion file (adverb CSV, H2H, .scr or BVH by extension).
        motion: PathBuf,
        /// The motion slot to write.
        #[arg(long)]
        slot: u8,
        /// Servo speed for every position [default: the file's speed column, else 4].
        #[arg(long)]
        speed: Option<u8>,
    },
    /// Play a motion stored in board memory.
    PlayStored {
        /// The motion slot.
        motion: u8,
    },
    /// Play a scenario stored in board memory.
    PlayScenario {
        /// The scenario bank, 0..=3.
        scenario: u8,
    },
    /// Print the software switch bits (or set them with --set: 1 sleep, 2 motions enabled).
    Switches {
        #[arg(long)]
        set: Option<u8>,
    },
}

/// `adverb robot capture`: the pose read (degrees by slot, `settled` if the servos had stopped)
/// written as a one-frame CSV, printed, to `-o` and/or saved as a posture by name.
fn capture(
    robot: &RobotProfile,
    positions: &[f32],
    settled: bool,
    port: &PortArgs,
    action: &RobotAction,
) -> Result<()> {
    let RobotAction::Capture {
        output,
        save_posture,
        force,
        data,
    } = action
    else {
        unreachable!("called for capture")
    };
    if let Some(data) = data {
        adverb_limits::set_data_dir(data.clone());
    }
    let saved = save_posture
        .as_deref()
        .map(|name| {
            let dir = adverb_motion::posture::saved_postures_dir();
            let bundled = adverb_motion::bundled::POSTURES;
            super::motion::saved_file(name, *force, &dir, bundled, "posture")
                .with_context(|| format!("--save-posture {name}"))
        })
        .transpose()?;
    if !settled {
        eprintln!("note: the servos were still moving after 3 s: this is where they were");
    }
    let text = capture_csv(robot, positions, port);
    match output {
        Some(path) => {
            std::fs::write(path, &text).with_context(|| path.display().to_string())?;
            eprintln!("wrote {}", path.display());
        }
        None if saved.is_none() => print!("{text}"),
        None => {}
    }
    if let (Some(path), Some(name)) = (&saved, save_posture) {
        super::motion::write_saved(path, &text)?;
        eprintln!("saved {} as posture `{name}`", path.display());
    }
    Ok(())
}

/// The joints' positions as a one-frame adverb CSV (in the profile's joint order), with where
/// they came from.
fn capture_csv(robot: &RobotProfile, positions: &[f32], port: &PortArgs) -> String {
    let on_boards = robot.servos.is_none();
    let (names, values): (Vec<&str>, Vec<String>) = robot
        .joints
        .iter()
        .filter_map(|j| {
            let p = *positions.get(j.slot)?;
            // On the RCB-1, a special code (a red servo's free or preset position) is no angle.
            let angle = !on_boards || p <= f32::from(adverb_robot::rcb1::MAX_ANGLE);
            // + 0.0: a reversed servo at its centre reads −0.0.
            angle.then(|| {
                (
                    j.name.as_str(),
                    format!("{}", (p * 100.0).round() / 100.0 + 0.0),
                )
            })
        })
        .unzip();
    let unix = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!(
        "# Captured from the {} on {} (unix time {unix}) by `adverb robot capture`: absolute {} \
         degrees, one frame.\n# rate_hz: 4\n{}\n{}\n",
        robot.name,
        match port.port.as_str() {
            "sim" => "the simulator".to_string(),
            device => device.to_string(),
        },
        if on_boards { "servo" } else { "joint" },
        names.join(","),
        values.join(",")
    )
}

fn print_slots(robot: &RobotProfile, values: &[impl std::fmt::Display]) {
    for (slot, v) in values.iter().enumerate() {
        let name = robot.joint_at(slot).map_or("(unused)", |j| j.name.as_str());
        println!("{slot:>2}  {name:<24} {v}");
    }
}

/// Runs one `adverb robot` action.
pub fn robot(robot_name: &str, port: &PortArgs, action: &RobotAction) -> Result<()> {
    let robot = RobotProfile::resolve(robot_name)?;
    if robot.servos.is_some() {
        return robot_buses(&robot, port, action);
    }
    let mut line = port.open(&robot)?;
    let Output::Boards(d) = &mut line.output else {
        unreachable!("a robot without a servo map is on RCB-1 boards")
    };
    match action {
        RobotAction::GetPos => print_slots(&robot, &d.positions()?),
        RobotAction::Ping => bail!(
            "ping is for Dynamixel buses; the {}'s RCB-1 boards answer get-pos",
            robot.name
        ),
        RobotAction::Capture { .. } => {
            // A pose still on its way is no pose.
            let (positions, settled) = d.settled_positions(Duration::from_secs(3))?;
            let positions: Vec<f32> = positions.into_iter().map(f32::from).collect();
            capture(&robot, &positions, settled, port, action)?;
            eprintln!(
                "note: the boards report where their servos are, once they stopped moving; the \
                 KHR-1's servos (KRS-784) cannot be switched off to be posed by hand, so set the \
                 pose by commands (`adverb play`, the studio) before capturing it"
            );
        }
        RobotAction::Home { set: false } => print_slots(&robot, &d.home()?),
        RobotAction::Home { set: true } => {
            d.set_home_from_current()?;
            println!("the current pose is now the home position");
        }
        RobotAction::GoHome { speed } => {
            d.go_home(*speed)?;
            println!("moving to the home position");
        }
        RobotAction::Trims { set: None } => print_slots(&robot, &d.trims()?),
        RobotAction::Trims { set: Some(t) } => {
            d.set_trims(t)?;
            println!("trims set");
        }
        RobotAction::Upload {
            motion,
            slot,
            speed,
        } => {
            let format = adverb_motion::formats::Format::from_path(motion)
                .with_context(|| format!("{}: unknown motion format", motion.display()))?;
            let loaded = adverb_motion::formats::read(motion, format, &robot)?;
            for w in &loaded.warnings {
                eprintln!("warning: {w}");
            }
            let frames = Frames::new(&loaded.motion, &robot, None, *speed, None)?;
            if let Some(what) = frames.adjustments(&robot) {
                eprintln!("note: {what}");
            }
            let keyframes: Vec<(u8, Vec<u8>)> = frames
                .speed
                .iter()
                .copied()
                // The boards' poses are whole degrees inside 0..=180.
                .zip(frames.poses().map(|p| p.iter().map(|&v| v as u8).collect()))
                .collect();
            d.upload(*slot, &keyframes)?;
            println!("stored {} positions as motion {slot}", keyframes.len());
        }
        RobotAction::PlayStored { motion } => {
            d.play_stored(*motion)?;
            println!("playing stored motion {motion}");
        }
        RobotAction::PlayScenario { scenario } => {
            d.play_scenario(*scenario)?;
            println!("playing scenario {scenario}");
        }
        RobotAction::Switches { set: None } => {
            for (board, bits) in d.switches()?.iter().enumerate() {
                println!("board {board}: {bits:#04x}");
            }
        }
        RobotAction::Switches { set: Some(bits) } => {
            d.set_switches(*bits)?;
            println!("switch bits set to {bits:#04x}");
        }
    }
    finish(line)
}

/// `adverb robot` for a robot file's robot: its Dynamixel buses, on `--port BUS=DEVICE,…` or
/// simulated in this process (`--port sim`).
fn robot_buses(robot: &RobotProfile, port: &PortArgs, action: &RobotAction) -> Result<()> {
    // Opened without holding the servos: a ping or a read leaves their torque as it was.
    let (mut servos, sim, _) =
        robot_port(&port.port, &port.sim, robot)?.open_buses(robot, port.options())?;
    match action {
        RobotAction::Ping => {
            let mut missing = 0;
            for f in servos.ping()? {
                let found = match f.found {
                    Some(Ok(m)) if m == f.expected => m.to_string(),
                    Some(Ok(m)) => format!("{m} (the robot file says {})", f.expected),
                    Some(Err(n)) => {
                        format!("model number {n} (the robot file says {})", f.expected)
                    }
                    None => {
                        missing += 1;
                        "no answer".to_string()
                    }
                };
                println!("{:<6} {:>3}  {:<16} {found}", f.bus, f.id, f.joint);
            }
            if missing > 0 {
                bail!("{missing} servos did not answer");
            }
        }
        RobotAction::GetPos => {
            for (joint, _, deg) in servos.positions()? {
                // + 0.0: a reversed servo at its centre reads −0.0.
                println!("{joint:<16} {:8.2}", deg + 0.0);
            }
        }
        RobotAction::Capture { .. } => {
            let (positions, settled) =
                adverb_robot::clock::settled(Duration::from_secs(3), || servos.pose(robot))?;
            capture(robot, &positions, settled, port, action)?;
        }
        _ => bail!(
            "the {}'s servos are on Dynamixel buses: `adverb robot` pings them, reads their positions and captures a pose (ping, get-pos, capture); the other actions are the RCB-1 boards'",
            robot.name
        ),
    }
    drop((servos, sim));
    Ok(())
}
