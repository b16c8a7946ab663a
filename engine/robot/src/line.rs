//! Where the robot is: a serial device, or the simulator started in this process. Opening a
//! [`RobotPort`] is the one place that starts a simulator when one is asked for, for `play`,
//! `robot`, `chat` and the performer alike.

use crate::driver::{Driver, DriverError, DriverOptions};
use crate::sim::{SimConfig, Simulator};

/// Where the robot is.
#[derive(Debug, Clone)]
pub enum RobotPort {
    /// A serial device (`/dev/ttyUSB0`, or a pseudo-terminal an `adverb sim` printed).
    Device(String),
    /// The KHR-1 simulator, started in this process.
    Sim(SimConfig),
}

/// Why the line could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum LineError {
    /// The in-process simulator did not start.
    #[error("starting the simulator: {0}")]
    Sim(#[source] std::io::Error),
    /// The device did not open.
    #[error(transparent)]
    Driver(#[from] DriverError),
    /// The robot's servos are on Dynamixel buses (a robot file), and this line speaks the
    /// RCB-1's protocol.
    #[error(
        "{robot}'s servos are on Dynamixel buses ({buses}), and adverb plays motions on RCB-1 \
         boards only so far: its motions run through chains (apply, plot), its kinematics print \
         (kinematics), and its buses are simulated and read (sim; robot ping, get-pos)"
    )]
    NotRcb1 {
        /// The robot.
        robot: String,
        /// Its buses.
        buses: String,
    },
}

/// How many RCB-1 boards drive `robot`; an error for a robot whose servos are not on RCB-1
/// boards.
pub fn rcb1_boards(robot: &adverb_motion::robot::RobotProfile) -> Result<u8, LineError> {
    if let Some(map) = &robot.servos {
        return Err(LineError::NotRcb1 {
            robot: robot.name.clone(),
            buses: map.buses.keys().cloned().collect::<Vec<_>>().join(", "),
        });
    }
    Ok(u8::try_from(robot.boards).unwrap_or(u8::MAX))
}

/// An open line to the robot, with the simulator behind it when the port was one.
pub struct Line {
    /// The driver on the line.
    pub driver: Driver,
    /// The simulator, when this process started one.
    pub sim: Option<Simulator>,
    /// The device path the driver opened.
    pub path: String,
}

impl RobotPort {
    /// Is this the in-process simulator (which cannot come back once lost)?
    pub fn is_sim(&self) -> bool {
        matches!(self, RobotPort::Sim(_))
    }

    /// Opens the line to `boards` boards: the simulator first when the port is one.
    pub fn open(&self, boards: u8, options: DriverOptions) -> Result<Line, LineError> {
        let sim = match self {
            RobotPort::Sim(config) => {
                Some(Simulator::start(config.clone()).map_err(LineError::Sim)?)
            }
            RobotPort::Device(_) => None,
        };
        let path = match (self, &sim) {
            (_, Some(s)) => s.path().to_string(),
            (RobotPort::Device(p), None) => p.clone(),
            (RobotPort::Sim(_), None) => unreachable!("the simulator started above"),
        };
        let driver = Driver::open(&path, boards, options)?;
        Ok(Line { driver, sim, path })
    }
}
