//! Where the robot is and what plays its poses. A [`RobotPort`] is a serial device (or one a
//! bus), or the simulator started in this process; opening it is the one place that starts a
//! simulator, for `play`, `robot`, `chat` and the performer alike. An [`Output`] is what the
//! player sends poses through: the RCB-1 boards' driver, or a robot file's Dynamixel buses.

use std::collections::BTreeMap;
use std::time::Duration;

use adverb_motion::robot::RobotProfile;

use crate::driver::{Driver, DriverError, DriverOptions};
use crate::dynamixel::driver::BusOptions;
use crate::dynamixel::servos::{Servos, ServosError, simulate};
use crate::dynamixel::sim::{BusFaults, BusSimulator};
use crate::sim::{SimConfig, Simulator};

/// Where the robot is.
#[derive(Debug, Clone)]
pub enum RobotPort {
    /// A serial device (`/dev/ttyUSB0`, or a pseudo-terminal an `adverb sim` printed); for a
    /// robot on Dynamixel buses, one a bus: `lower=/dev/ttyUSB0,upper=/dev/ttyUSB1`.
    Device(String),
    /// The KHR-1 simulator, started in this process.
    Sim(SimConfig),
    /// A simulator for each of a robot file's Dynamixel buses, started in this process.
    BusSim {
        /// The faults they inject.
        faults: BusFaults,
        /// The faults' seed.
        seed: u64,
    },
}

/// Why the line could not be opened, or failed.
#[derive(Debug, thiserror::Error)]
pub enum LineError {
    /// The in-process simulator did not start.
    #[error("starting the simulator: {0}")]
    Sim(#[source] std::io::Error),
    /// The RCB-1 line failed.
    #[error(transparent)]
    Driver(#[from] DriverError),
    /// A Dynamixel bus failed.
    #[error(transparent)]
    Buses(#[from] ServosError),
    /// A port that does not fit the robot.
    #[error("{0}")]
    Port(String),
}

/// The simulator this process started.
pub enum Sim {
    /// The KHR-1's two boards.
    Boards(Simulator),
    /// A robot file's buses, by name.
    Buses(Vec<(String, BusSimulator)>),
}

impl Sim {
    /// What it saw, on one line.
    pub fn summary(&self) -> String {
        match self {
            Sim::Boards(s) => s.stats().summary(),
            Sim::Buses(buses) => buses
                .iter()
                .map(|(bus, s)| format!("{bus}: {}", s.stats().summary()))
                .collect::<Vec<_>>()
                .join("; "),
        }
    }

    /// The port to name it by: the boards' device, or `BUS=DEVICE,…` (what `--port` takes).
    pub fn path(&self) -> String {
        match self {
            Sim::Boards(s) => s.path().to_string(),
            Sim::Buses(buses) => buses
                .iter()
                .map(|(bus, s)| format!("{bus}={}", s.path()))
                .collect::<Vec<_>>()
                .join(","),
        }
    }

    /// Stops it.
    pub fn stop(self) -> std::io::Result<()> {
        match self {
            Sim::Boards(s) => s.stop(),
            Sim::Buses(buses) => buses.into_iter().try_for_each(|(_, s)| s.stop()),
        }
    }
}

/// What plays poses on the robot.
pub enum Output {
    /// The RCB-1 boards.
    Boards(Driver),
    /// A robot file's Dynamixel buses.
    Buses(Servos),
}

impl Output {
    /// Where the joints are, degrees, one value per slot (a slot without a servo at home).
    pub fn pose(&mut self, robot: &RobotProfile) -> Result<Vec<f32>, LineError> {
        match self {
            Output::Boards(d) => Ok(d.positions()?.into_iter().map(f32::from).collect()),
            Output::Buses(s) => Ok(s.pose(robot)?),
        }
    }

    /// The pose once the servos stopped moving (at most `within`), and whether they had.
    pub fn settled_pose(
        &mut self,
        robot: &RobotProfile,
        within: Duration,
    ) -> Result<(Vec<f32>, bool), LineError> {
        match self {
            Output::Boards(d) => {
                let (p, settled) = d.settled_positions(within)?;
                Ok((p.into_iter().map(f32::from).collect(), settled))
            }
            Output::Buses(_) => crate::clock::settled(within, || self.pose(robot)),
        }
    }

    /// Sends one pose (degrees by slot, inside the joints' limits; whole degrees for the
    /// boards), to be reached in `seconds`: the boards take the RCB-1 `speed` byte, the buses
    /// a speed per servo that arrives in that time.
    pub fn send(&mut self, pose: &[f32], speed: u8, seconds: f64) -> Result<(), LineError> {
        match self {
            Output::Boards(d) => {
                // The player's poses for the boards are whole degrees inside 0..=180.
                let slots: Vec<u8> = pose.iter().map(|&v| v as u8).collect();
                Ok(d.set_positions(&slots, speed)?)
            }
            Output::Buses(s) => Ok(s.send(pose, seconds)?),
        }
    }

    /// Sends the robot home from `from` (degrees by slot) at RCB-1 speed `speed` (the buses
    /// at the time the boards would take); how long the way takes.
    pub fn go_home(
        &mut self,
        robot: &RobotProfile,
        from: &[f32],
        speed: u8,
    ) -> Result<Duration, LineError> {
        let home = robot.home_pose();
        let farthest = from
            .iter()
            .zip(&home)
            .map(|(a, b)| f64::from((a - b).abs()))
            .fold(0.0, f64::max);
        let seconds = robot.timing.move_s(farthest, speed);
        match self {
            Output::Boards(d) => d.go_home(speed)?,
            Output::Buses(s) => s.send(&home, seconds)?,
        }
        Ok(Duration::from_secs_f64(seconds))
    }

    /// Retries the line needed so far.
    pub fn retries(&self) -> u64 {
        match self {
            Output::Boards(d) => d.stats().retries,
            Output::Buses(s) => s.retries(),
        }
    }
}

/// An open line to the robot, with the simulator behind it when the port was one.
pub struct Line {
    /// What plays its poses.
    pub output: Output,
    /// The simulator, when this process started one.
    pub sim: Option<Sim>,
    /// The port opened: a device, or `BUS=DEVICE,…`; opening it again reaches the same robot.
    pub path: String,
}

/// `BUS=DEVICE,…` as each bus's device, every bus of `robot` named.
pub fn bus_ports(spec: &str, robot: &RobotProfile) -> Result<BTreeMap<String, String>, LineError> {
    let buses: Vec<&str> = robot
        .servos
        .as_ref()
        .map(|m| m.buses.keys().map(String::as_str).collect())
        .unwrap_or_default();
    let mut ports = BTreeMap::new();
    for part in spec.split(',') {
        let Some((bus, device)) = part.split_once('=') else {
            return Err(LineError::Port(format!(
                "port `{part}`: the {} has Dynamixel buses, so the port is BUS=DEVICE,… (its \
                 buses: {})",
                robot.name,
                buses.join(", ")
            )));
        };
        let bus = bus.trim();
        if !buses.contains(&bus) {
            return Err(LineError::Port(format!(
                "port `{part}`: the {} has no bus `{bus}` (its buses: {})",
                robot.name,
                buses.join(", ")
            )));
        }
        ports.insert(bus.to_string(), device.trim().to_string());
    }
    Ok(ports)
}

impl RobotPort {
    /// Is this a simulator in this process (which cannot come back once lost)?
    pub fn is_sim(&self) -> bool {
        matches!(self, RobotPort::Sim(_) | RobotPort::BusSim { .. })
    }

    /// Opens the line to `robot`: its RCB-1 boards, or its Dynamixel buses (their servos then
    /// holding where they are, torque on); the simulator first when the port is one.
    pub fn open(&self, robot: &RobotProfile, options: DriverOptions) -> Result<Line, LineError> {
        match (self, &robot.servos) {
            (_, Some(_)) => {
                let (mut servos, sim, path) = self.open_buses(robot, options)?;
                servos.hold()?;
                Ok(Line {
                    output: Output::Buses(servos),
                    sim,
                    path,
                })
            }
            (RobotPort::BusSim { .. }, None) => Err(other_simulator(robot)),
            (RobotPort::Sim(config), None) => {
                let sim = Simulator::start(config.clone()).map_err(LineError::Sim)?;
                let path = sim.path().to_string();
                let driver = Driver::open(&path, boards(robot), options)?;
                Ok(Line {
                    output: Output::Boards(driver),
                    sim: Some(Sim::Boards(sim)),
                    path,
                })
            }
            (RobotPort::Device(path), None) => Ok(Line {
                output: Output::Boards(Driver::open(path, boards(robot), options)?),
                sim: None,
                path: path.clone(),
            }),
        }
    }

    /// Opens a robot file's buses (simulated first when the port is the simulator), without
    /// touching the servos: their torque is as it was. [`RobotPort::open`] then holds them; a
    /// ping or a read of positions does not.
    pub fn open_buses(
        &self,
        robot: &RobotProfile,
        options: DriverOptions,
    ) -> Result<(Servos, Option<Sim>, String), LineError> {
        let (sim, path) = match self {
            RobotPort::BusSim { faults, seed } => {
                let sim = Sim::Buses(simulate(robot, faults, *seed)?);
                let path = sim.path();
                (Some(sim), path)
            }
            RobotPort::Device(spec) => (None, spec.clone()),
            RobotPort::Sim(_) => return Err(other_simulator(robot)),
        };
        let bus_options = BusOptions {
            timeout: options.timeout,
            retries: options.tries.saturating_sub(1),
        };
        let servos = Servos::open(robot, &bus_ports(&path, robot)?, bus_options)?;
        Ok((servos, sim, path))
    }
}

/// A simulator of the other kind of line than `robot`'s.
fn other_simulator(robot: &RobotProfile) -> LineError {
    LineError::Port(format!(
        "the {} is simulated by its own kind of simulator, not this one",
        robot.name
    ))
}

/// How many RCB-1 boards drive `robot`.
fn boards(robot: &RobotProfile) -> u8 {
    u8::try_from(robot.boards).unwrap_or(u8::MAX)
}
