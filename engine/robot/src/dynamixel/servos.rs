//! A robot file's servos on their buses: each joint's servo found by bus, id and model, its
//! position read as the joint's angle (the servo map's direction and offset undone), and the
//! buses simulated for a robot without hardware.

use std::collections::BTreeMap;

use adverb_motion::robot::RobotProfile;
use adverb_motion::robot::servo_map::{Servo, ServoMap};

use super::Protocol;
use super::driver::{BusDriver, BusError, BusOptions};
use super::model::Model;
use super::sim::{BusConfig, BusFaults, BusSimulator};

/// Why a robot's servos cannot be reached.
#[derive(Debug, thiserror::Error)]
pub enum ServosError {
    /// A servo of a model adverb does not know.
    #[error("servo `{joint}`: model `{model}` is none of {}", super::model::MODELS.iter().map(|m| m.name).collect::<Vec<_>>().join(", "))]
    UnknownModel {
        /// The joint.
        joint: String,
        /// The model named.
        model: String,
    },
    /// A bus with no port given.
    #[error("no port for bus `{bus}`: give --port {}", .buses.iter().map(|b| format!("{b}=DEVICE")).collect::<Vec<_>>().join(","))]
    NoPort {
        /// The bus.
        bus: String,
        /// Every bus.
        buses: Vec<String>,
    },
    /// A bus's line failed.
    #[error("bus `{bus}`: {source}")]
    Bus {
        /// The bus.
        bus: String,
        /// What failed.
        #[source]
        source: BusError,
    },
    /// A simulator did not start.
    #[error("starting the simulator of bus `{bus}`: {source}")]
    Sim {
        /// The bus.
        bus: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// One joint's servo: its map entry and its model.
#[derive(Debug, Clone)]
pub struct JointServo {
    /// The joint.
    pub joint: String,
    /// Its entry in the servo map.
    pub servo: Servo,
    /// Its model.
    pub model: &'static Model,
}

/// The servos of `map`, bus by bus (in the map's order of buses, each in the order of ids).
pub fn by_bus(map: &ServoMap) -> Result<BTreeMap<String, Vec<JointServo>>, ServosError> {
    let mut out: BTreeMap<String, Vec<JointServo>> =
        map.buses.keys().map(|b| (b.clone(), Vec::new())).collect();
    for (joint, servo) in &map.servos {
        let model = Model::named(&servo.model).ok_or_else(|| ServosError::UnknownModel {
            joint: joint.clone(),
            model: servo.model.clone(),
        })?;
        out.entry(servo.bus.clone()).or_default().push(JointServo {
            joint: joint.clone(),
            servo: servo.clone(),
            model,
        });
    }
    for servos in out.values_mut() {
        servos.sort_by_key(|s| s.servo.id);
    }
    Ok(out)
}

fn protocol(map: &ServoMap, bus: &str) -> Protocol {
    if map.buses[bus].protocol == 1 {
        Protocol::V1
    } else {
        Protocol::V2
    }
}

/// A simulator for every bus of `robot`'s servo map, at its baud, by bus name.
pub fn simulate(
    map: &ServoMap,
    faults: &BusFaults,
    seed: u64,
) -> Result<Vec<(String, BusSimulator)>, ServosError> {
    by_bus(map)?
        .into_iter()
        .map(|(bus, servos)| {
            let config = BusConfig {
                protocol: protocol(map, &bus),
                servos: servos.iter().map(|s| (s.servo.id, s.model)).collect(),
                baud: Some(map.buses[&bus].baud),
                faults: faults.clone(),
                seed,
            };
            let sim = BusSimulator::start(config).map_err(|source| ServosError::Sim {
                bus: bus.clone(),
                source,
            })?;
            Ok((bus, sim))
        })
        .collect()
}

/// What a ping of one servo found.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// The bus.
    pub bus: String,
    /// The joint.
    pub joint: String,
    /// Its id.
    pub id: u8,
    /// The model the map says.
    pub expected: &'static str,
    /// The model the servo reports (`None`: no answer; a number adverb does not know is
    /// given as such).
    pub found: Option<Result<&'static str, u16>>,
}

/// A robot's buses, open.
pub struct Servos {
    buses: Vec<(String, BusDriver, Vec<JointServo>)>,
}

impl Servos {
    /// Opens every bus of `robot`'s servo map on its port (`ports`: bus name → device).
    pub fn open(
        robot: &RobotProfile,
        ports: &BTreeMap<String, String>,
        options: BusOptions,
    ) -> Result<Servos, ServosError> {
        let map = robot
            .servos
            .as_ref()
            .expect("a robot file's robot has a servo map");
        let names: Vec<String> = map.buses.keys().cloned().collect();
        let mut buses = Vec::new();
        for (bus, servos) in by_bus(map)? {
            let port = ports.get(&bus).ok_or_else(|| ServosError::NoPort {
                bus: bus.clone(),
                buses: names.clone(),
            })?;
            let driver = BusDriver::open(port, protocol(map, &bus), map.buses[&bus].baud, options)
                .map_err(|source| ServosError::Bus {
                    bus: bus.clone(),
                    source,
                })?;
            buses.push((bus, driver, servos));
        }
        Ok(Servos { buses })
    }

    /// Pings every servo of the map.
    pub fn ping(&mut self) -> Result<Vec<Found>, ServosError> {
        let mut out = Vec::new();
        for (bus, driver, servos) in &mut self.buses {
            for s in servos.iter() {
                let found = driver
                    .ping(s.servo.id)
                    .map_err(|source| ServosError::Bus {
                        bus: bus.clone(),
                        source,
                    })?
                    .map(|n| Model::numbered(n).map(|m| m.name).ok_or(n));
                out.push(Found {
                    bus: bus.clone(),
                    joint: s.joint.clone(),
                    id: s.servo.id,
                    expected: s.model.name,
                    found,
                });
            }
        }
        Ok(out)
    }

    /// Every joint's angle now, degrees (the servo's position, its direction and offset
    /// undone), bus by bus.
    pub fn positions(&mut self) -> Result<Vec<(String, f64)>, ServosError> {
        let mut out = Vec::new();
        for (bus, driver, servos) in &mut self.buses {
            let err = |source| ServosError::Bus {
                bus: bus.clone(),
                source,
            };
            // AX servos have no bulk read: read one by one where the bus has one.
            let one_by_one = driver.protocol() == Protocol::V1
                && servos.iter().any(|s| s.model.positions == 1024);
            let table = servos.first().map(|s| s.model.table);
            let Some(table) = table else { continue };
            let ids: Vec<u8> = servos.iter().map(|s| s.servo.id).collect();
            let raw = driver
                .read_many(table.present_position, &ids, one_by_one)
                .map_err(err)?;
            for (s, p) in servos.iter().zip(raw) {
                out.push((s.joint.clone(), s.servo.joint_deg(s.model.degrees(p))));
            }
        }
        Ok(out)
    }
}
