//! A robot file's servos on their buses: each joint's servo found by bus, id and model, its
//! position read as the joint's angle (the servo map's direction and offset undone), a whole
//! pose sent as one sync write a bus (each servo's goal with the speed that reaches it in the
//! frame's time), and the buses simulated for a robot without hardware.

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
    /// A joint whose limits reach past its servo's range (the map's offset or the limits are
    /// wrong): refused before anything moves.
    #[error(
        "servo `{joint}` ({model}): joint angles {min}..{max}° are servo angles past its range of \
         ±{half_range}° (check the robot file's offset, direction and limits)"
    )]
    PastRange {
        /// The joint.
        joint: String,
        /// Its model.
        model: &'static str,
        /// The joint's limits, degrees.
        min: f32,
        /// The joint's limits, degrees.
        max: f32,
        /// Half the servo's range, degrees.
        half_range: f64,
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
    /// The joint's slot in the robot's poses.
    pub slot: usize,
    /// Its entry in the servo map.
    pub servo: Servo,
    /// Its model.
    pub model: &'static Model,
}

/// The servos of `robot`'s map, bus by bus (in the map's order of buses, each in the order of
/// ids).
pub fn by_bus(robot: &RobotProfile) -> Result<BTreeMap<String, Vec<JointServo>>, ServosError> {
    let map = servo_map(robot);
    let mut out: BTreeMap<String, Vec<JointServo>> =
        map.buses.keys().map(|b| (b.clone(), Vec::new())).collect();
    for joint in &robot.joints {
        let Some(servo) = map.servos.get(&joint.name) else {
            continue;
        };
        let model = Model::named(&servo.model).ok_or_else(|| ServosError::UnknownModel {
            joint: joint.name.clone(),
            model: servo.model.clone(),
        })?;
        let half_range = model.range_deg / 2.0;
        let (a, b) = (
            servo.servo_deg(f64::from(joint.min)),
            servo.servo_deg(f64::from(joint.max)),
        );
        // The last position is one step short of the far end.
        if model.position(a).is_none() || model.position(b).is_none() {
            return Err(ServosError::PastRange {
                joint: joint.name.clone(),
                model: model.name,
                min: joint.min,
                max: joint.max,
                half_range,
            });
        }
        out.entry(servo.bus.clone()).or_default().push(JointServo {
            joint: joint.name.clone(),
            slot: joint.slot,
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

/// The servo map of a robot file's robot.
fn servo_map(robot: &RobotProfile) -> &ServoMap {
    robot
        .servos
        .as_ref()
        .expect("a robot on Dynamixel buses has a servo map")
}

/// A simulator for every bus of `robot`'s servo map, at its baud, by bus name (without the
/// servos `faults.missing` names).
pub fn simulate(
    robot: &RobotProfile,
    faults: &BusFaults,
    seed: u64,
) -> Result<Vec<(String, BusSimulator)>, ServosError> {
    let map = servo_map(robot);
    by_bus(robot)?
        .into_iter()
        .map(|(bus, servos)| {
            let config = BusConfig {
                protocol: protocol(map, &bus),
                servos: servos
                    .iter()
                    .filter(|s| !faults.missing.contains(&s.servo.id))
                    .map(|s| (s.servo.id, s.model))
                    .collect(),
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

/// One bus, open, with its servos and the goal last sent to each.
struct OpenBus {
    name: String,
    driver: BusDriver,
    servos: Vec<JointServo>,
    /// Each servo's last goal as a joint angle, degrees (`None` before the first).
    goals: Vec<Option<f64>>,
}

/// A robot's buses, open.
pub struct Servos {
    buses: Vec<OpenBus>,
    /// The robot's top joint speed, degrees per second: the speed of a servo's first goal.
    max_velocity_dps: f64,
}

/// The speed register's value that turns `degrees` in `seconds` (a servo angle), in `model`'s
/// unit: at least 1, since 0 is the servo's top speed, and at most 1023 (1.0's largest).
fn speed_units(model: &Model, degrees: f64, seconds: f64) -> u32 {
    let rpm = degrees.abs() / seconds.max(1e-3) / 6.0;
    (rpm / model.rpm_per_unit).ceil().clamp(1.0, 1023.0) as u32
}

/// `goal` and `speed` as the bytes of the block they share in `model`'s control table (side
/// by side in both: 1.0's goal at 30 and moving speed at 32, 2.0's profile velocity at 112 and
/// goal at 116): the block's address, then the bytes.
fn goal_and_speed(model: &Model, goal: u32, speed: u32) -> (u16, Vec<u8>) {
    let t = &model.table;
    let mut fields = [(t.goal_position, goal), (t.speed, speed)];
    fields.sort_by_key(|(r, _)| r.address);
    let [(first, a), (second, b)] = fields;
    debug_assert_eq!(first.address + u16::from(first.width), second.address);
    let mut bytes = a.to_le_bytes()[..usize::from(first.width)].to_vec();
    bytes.extend_from_slice(&b.to_le_bytes()[..usize::from(second.width)]);
    (first.address, bytes)
}

impl Servos {
    /// Opens every bus of `robot`'s servo map on its port (`ports`: bus name → device).
    pub fn open(
        robot: &RobotProfile,
        ports: &BTreeMap<String, String>,
        options: BusOptions,
    ) -> Result<Servos, ServosError> {
        let map = servo_map(robot);
        let names: Vec<String> = map.buses.keys().cloned().collect();
        let mut buses = Vec::new();
        for (bus, servos) in by_bus(robot)? {
            let port = ports.get(&bus).ok_or_else(|| ServosError::NoPort {
                bus: bus.clone(),
                buses: names.clone(),
            })?;
            let driver = BusDriver::open(port, protocol(map, &bus), map.buses[&bus].baud, options)
                .map_err(|source| ServosError::Bus {
                    bus: bus.clone(),
                    source,
                })?;
            buses.push(OpenBus {
                goals: vec![None; servos.len()],
                name: bus,
                driver,
                servos,
            });
        }
        Ok(Servos {
            buses,
            max_velocity_dps: f64::from(robot.max_velocity_dps),
        })
    }

    /// Makes every servo hold where it is: its goal set to its present position, then its
    /// torque turned on (a servo with torque off does not move; one turned on with an old goal
    /// would jump to it). What a player does before its first pose.
    pub fn hold(&mut self) -> Result<(), ServosError> {
        for bus in &mut self.buses {
            let Some(table) = bus.servos.first().map(|s| s.model.table) else {
                continue;
            };
            let present = bus.present()?;
            let goals: Vec<(u8, u32)> =
                bus.ids().into_iter().zip(present.iter().copied()).collect();
            let on: Vec<(u8, u32)> = bus.ids().into_iter().map(|id| (id, 1)).collect();
            for (register, values) in [(table.goal_position, goals), (table.torque_enable, on)] {
                bus.driver
                    .sync_write(register, &values)
                    .map_err(|source| bus.error(source))?;
            }
            for ((goal, s), p) in bus.goals.iter_mut().zip(&bus.servos).zip(present) {
                *goal = Some(s.servo.joint_deg(s.model.degrees(p)));
            }
        }
        Ok(())
    }

    /// Sends `pose` (joint angles, degrees, by slot): one sync write a bus, each servo's goal
    /// with the speed that gets it there from its last goal in `seconds` (the RCB-1's speed
    /// byte does the same on the boards), or the robot's top speed for a first goal. The
    /// angles are inside the joints' limits, which [`by_bus`] checked are inside the servos'
    /// ranges; the goal is the nearest position step.
    pub fn send(&mut self, pose: &[f32], seconds: f64) -> Result<(), ServosError> {
        let top = self.max_velocity_dps;
        for bus in &mut self.buses {
            let Some(first) = bus.servos.first() else {
                continue;
            };
            let mut address = 0;
            let mut items = Vec::with_capacity(bus.servos.len());
            for (s, last) in bus.servos.iter().zip(&mut bus.goals) {
                let joint = f64::from(pose[s.slot]);
                let degrees = s.servo.servo_deg(joint);
                let position = s.model.position(degrees).unwrap_or(if degrees < 0.0 {
                    0
                } else {
                    s.model.positions - 1
                });
                let speed = match *last {
                    Some(before) => speed_units(s.model, joint - before, seconds),
                    None => speed_units(s.model, top, 1.0),
                };
                let (at, bytes) = goal_and_speed(s.model, position, speed);
                address = at;
                items.push((s.servo.id, bytes));
                *last = Some(joint);
            }
            let length = items.first().map_or(0, |(_, b)| b.len() as u16);
            debug_assert!(
                bus.servos
                    .iter()
                    .all(|s| s.model.table == first.model.table)
            );
            bus.driver
                .sync_write_bytes(address, length, items)
                .map_err(|source| bus.error(source))?;
        }
        Ok(())
    }

    /// Retries the buses' drivers needed so far.
    pub fn retries(&self) -> u64 {
        self.buses.iter().map(|b| b.driver.stats.retries).sum()
    }

    /// Pings every servo of the map.
    pub fn ping(&mut self) -> Result<Vec<Found>, ServosError> {
        let mut out = Vec::new();
        for bus in &mut self.buses {
            for s in &bus.servos {
                let found = bus
                    .driver
                    .ping(s.servo.id)
                    .map_err(|source| bus.error(source))?
                    .map(|n| Model::numbered(n).map(|m| m.name).ok_or(n));
                out.push(Found {
                    bus: bus.name.clone(),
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
    /// undone), bus by bus: `(joint, slot, degrees)`.
    pub fn positions(&mut self) -> Result<Vec<(String, usize, f64)>, ServosError> {
        let mut out = Vec::new();
        for bus in &mut self.buses {
            let present = bus.present()?;
            for (s, p) in bus.servos.iter().zip(present) {
                out.push((
                    s.joint.clone(),
                    s.slot,
                    s.servo.joint_deg(s.model.degrees(p)),
                ));
            }
        }
        Ok(out)
    }

    /// The pose now: each joint's angle by slot (a slot without a servo at `robot`'s home).
    pub fn pose(&mut self, robot: &RobotProfile) -> Result<Vec<f32>, ServosError> {
        let mut pose = robot.home_pose();
        for (_, slot, deg) in self.positions()? {
            pose[slot] = deg as f32;
        }
        Ok(pose)
    }
}

impl OpenBus {
    fn ids(&self) -> Vec<u8> {
        self.servos.iter().map(|s| s.servo.id).collect()
    }

    /// Its servos' present positions, in one read where the bus has one.
    fn present(&mut self) -> Result<Vec<u32>, ServosError> {
        let Some(first) = self.servos.first() else {
            return Ok(Vec::new());
        };
        let register = first.model.table.present_position;
        let (ids, one_by_one) = (self.ids(), one_by_one(self));
        self.driver
            .read_many(register, &ids, one_by_one)
            .map_err(|source| self.error(source))
    }

    fn error(&self, source: BusError) -> ServosError {
        ServosError::Bus {
            bus: self.name.clone(),
            source,
        }
    }
}

/// Whether a bus is read servo by servo: AX servos have no bulk read (1.0's, which MX servos
/// have).
fn one_by_one(bus: &OpenBus) -> bool {
    bus.driver.protocol() == Protocol::V1 && bus.servos.iter().any(|s| s.model.positions == 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goal_and_speed_share_one_block_in_either_order() {
        let mx = Model::named("MX-28").unwrap();
        // 1.0: goal 2048 at 30..32, then speed 100 at 32..34.
        assert_eq!(
            goal_and_speed(mx, 2048, 100),
            (30, vec![0x00, 0x08, 100, 0])
        );
        let x = Model::named("XM430-W350").unwrap();
        // 2.0: profile velocity 100 at 112..116, then goal 2048 at 116..120.
        assert_eq!(
            goal_and_speed(x, 2048, 100),
            (112, vec![100, 0, 0, 0, 0x00, 0x08, 0, 0])
        );
    }

    #[test]
    fn speed_reaches_the_goal_in_the_frames_time() {
        let mx = Model::named("MX-28").unwrap();
        // 6° in 0.02 s is 300 °/s, 50 rpm; 50 / 0.114 = 438.6, rounded up to 439.
        assert_eq!(speed_units(mx, 6.0, 0.02), 439);
        // No move is the slowest speed, never 0 (the top speed).
        assert_eq!(speed_units(mx, 0.0, 0.02), 1);
        // Faster than the register holds is its largest value.
        assert_eq!(speed_units(mx, 180.0, 0.001), 1023);
    }
}
