//! Dynamixel servos as a bus simulator runs them: each servo's control table, the instructions
//! that read and write it, and its position moving toward the goal at the speed asked. The bus
//! answers as real servos do: the servo addressed answers alone; after a sync or bulk read each
//! servo asked answers in turn; a broadcast write or a sync write is answered by none, a 2.0
//! broadcast ping by every servo.

use std::collections::BTreeMap;

use super::model::{Model, Register};
use super::{BROADCAST, Packet, PacketError, Protocol, Request, Status, instruction};

/// The firmware version a simulated servo reports.
pub const FIRMWARE: u8 = 42;

/// 1.0's error bits and 2.0's error numbers the simulated servos raise.
mod error {
    pub const V1_RANGE: u8 = 1 << 3;
    pub const V1_INSTRUCTION: u8 = 1 << 6;
    pub const V2_INSTRUCTION: u8 = 2;
    pub const V2_RANGE: u8 = 4;
    pub const V2_LENGTH: u8 = 5;
    pub const V2_ACCESS: u8 = 7;
}

/// One simulated servo.
#[derive(Debug, Clone, PartialEq)]
pub struct Servo {
    /// Its model.
    pub model: &'static Model,
    table: Vec<u8>,
    /// Where it is, in positions (fractional while it moves).
    position: f64,
}

impl Servo {
    /// A servo of `model` with id `id`, at its centre, torque off, its limits the whole range.
    pub fn new(model: &'static Model, id: u8) -> Servo {
        let t = &model.table;
        let mut servo = Servo {
            model,
            table: vec![0; usize::from(t.size)],
            position: f64::from(model.center()),
        };
        servo.set(t.model_number, u32::from(model.number));
        servo.set(t.id, u32::from(id));
        servo.set(t.baud, 1);
        servo.set(t.return_delay, 250);
        servo.set(t.min_position, 0);
        servo.set(t.max_position, model.positions - 1);
        servo.set(t.goal_position, model.center());
        servo.sync_present();
        servo
    }

    /// Its id.
    pub fn id(&self) -> u8 {
        self.get(self.model.table.id) as u8
    }

    /// A register's value.
    pub fn get(&self, r: Register) -> u32 {
        let at = usize::from(r.address);
        self.table[at..at + usize::from(r.width)]
            .iter()
            .rev()
            .fold(0, |v, &b| (v << 8) | u32::from(b))
    }

    fn set(&mut self, r: Register, v: u32) {
        let at = usize::from(r.address);
        for (i, b) in self.table[at..at + usize::from(r.width)]
            .iter_mut()
            .enumerate()
        {
            *b = (v >> (8 * i)) as u8;
        }
    }

    fn sync_present(&mut self) {
        let t = self.model.table;
        self.set(t.present_position, self.position.round() as u32);
        let goal = f64::from(self.get(t.goal_position));
        self.set(t.moving, u32::from((goal - self.position).abs() >= 0.5));
    }

    /// Where it is, degrees from its centre.
    pub fn degrees(&self) -> f64 {
        self.model
            .degrees(self.get(self.model.table.present_position))
    }

    /// Moves `dt_s` seconds toward the goal: at the speed register's rate, or at the model's
    /// top speed (taken as 60 rpm) when the register is 0. A servo with torque off stays.
    pub fn step(&mut self, dt_s: f64) {
        let t = self.model.table;
        if self.get(t.torque_enable) == 0 {
            self.sync_present();
            return;
        }
        let speed = self.get(t.speed);
        let rpm = if speed == 0 {
            60.0
        } else {
            f64::from(speed) * self.model.rpm_per_unit
        };
        let per_s = rpm * f64::from(self.model.positions) / 60.0 * 360.0 / self.model.range_deg;
        let goal = f64::from(self.get(t.goal_position));
        let reach = per_s * dt_s;
        self.position = if (goal - self.position).abs() <= reach {
            goal
        } else {
            self.position + reach * (goal - self.position).signum()
        };
        self.sync_present();
    }

    /// Carries out `request` (addressed to this servo or broadcast); the status it answers
    /// with, if it answers (reads of a sync or bulk read are answered by [`Bus`]).
    fn execute(&mut self, protocol: Protocol, request: &Request) -> Option<Status> {
        let v1 = protocol == Protocol::V1;
        let (range, access) = if v1 {
            (error::V1_RANGE, error::V1_RANGE)
        } else {
            (error::V2_RANGE, error::V2_ACCESS)
        };
        let id = self.id();
        let status = |error: u8, params: Vec<u8>| Some(Status { id, error, params });
        match request {
            Request::Ping { .. } => {
                let params = if v1 {
                    vec![]
                } else {
                    let n = self.model.number.to_le_bytes();
                    vec![n[0], n[1], FIRMWARE]
                };
                status(0, params)
            }
            Request::Read {
                address, length, ..
            } => match self.read(*address, *length) {
                Some(bytes) => status(0, bytes),
                None => status(range, vec![]),
            },
            Request::Write {
                id: to,
                address,
                data,
            } => {
                let e = self
                    .write(protocol, *address, data)
                    .err()
                    .map(|e| if e == Refused::Range { range } else { access });
                (*to != BROADCAST).then(|| Status {
                    id,
                    error: e.unwrap_or(0),
                    params: vec![],
                })
            }
            Request::SyncWrite { address, items, .. } => {
                if let Some((_, data)) = items.iter().find(|(to, _)| *to == id) {
                    // A sync write is answered by none, a refusal too.
                    let _ = self.write(protocol, *address, data);
                }
                None
            }
            Request::Reboot { .. } => {
                self.set(self.model.table.torque_enable, 0);
                status(0, vec![])
            }
            Request::SyncRead { .. } | Request::BulkRead { .. } => None,
        }
    }

    fn read(&self, address: u16, length: u16) -> Option<Vec<u8>> {
        let (from, to) = (
            usize::from(address),
            usize::from(address) + usize::from(length),
        );
        (length > 0 && to <= self.table.len()).then(|| self.table[from..to].to_vec())
    }

    fn write(&mut self, protocol: Protocol, address: u16, data: &[u8]) -> Result<(), Refused> {
        let t = self.model.table;
        let (from, to) = (address, usize::from(address) + data.len());
        if data.is_empty() || to > usize::from(t.size) {
            return Err(Refused::Range);
        }
        if from < t.id.address || to > usize::from(t.writable_end) {
            return Err(Refused::Access);
        }
        // 2.0's EEPROM (everything before torque enable) is written only with the torque off.
        if protocol == Protocol::V2
            && from < t.torque_enable.address
            && self.get(t.torque_enable) != 0
        {
            return Err(Refused::Access);
        }
        let before = self.table.clone();
        self.table[usize::from(from)..to].copy_from_slice(data);
        let goal = self.get(t.goal_position);
        if !(self.get(t.min_position)..=self.get(t.max_position)).contains(&goal)
            || goal >= self.model.positions
        {
            self.table = before;
            return Err(Refused::Range);
        }
        self.sync_present();
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Refused {
    Range,
    Access,
}

/// The servos on one bus, by id.
#[derive(Debug, Clone, PartialEq)]
pub struct Bus {
    /// The bus's protocol.
    pub protocol: Protocol,
    servos: BTreeMap<u8, Servo>,
}

impl Bus {
    /// A bus of `protocol` with `servos` (`(id, model)`).
    pub fn new(protocol: Protocol, servos: &[(u8, &'static Model)]) -> Bus {
        Bus {
            protocol,
            servos: servos
                .iter()
                .map(|&(id, m)| (id, Servo::new(m, id)))
                .collect(),
        }
    }

    /// Servo `id`.
    pub fn servo(&self, id: u8) -> Option<&Servo> {
        self.servos.get(&id)
    }

    /// Every servo moves `dt_s` seconds toward its goal.
    pub fn step(&mut self, dt_s: f64) {
        for s in self.servos.values_mut() {
            s.step(dt_s);
        }
    }

    /// Everything the servos answer to one packet, in order (none for a servo the bus lacks;
    /// an instruction error for an instruction adverb does not use).
    pub fn answer(&mut self, packet: &Packet) -> Vec<Status> {
        let protocol = self.protocol;
        let request = match Request::from_packet(protocol, packet) {
            Ok(r) => r,
            Err(PacketError::Malformed { .. }) => {
                // The servo addressed says it could not take the instruction.
                let error = match protocol {
                    Protocol::V1 => error::V1_INSTRUCTION,
                    Protocol::V2 if packet.instruction == instruction::SYNC_WRITE => {
                        error::V2_LENGTH
                    }
                    Protocol::V2 => error::V2_INSTRUCTION,
                };
                return self
                    .servos
                    .get(&packet.id)
                    .map(|s| Status {
                        id: s.id(),
                        error,
                        params: vec![],
                    })
                    .into_iter()
                    .collect();
            }
            Err(_) => return vec![],
        };
        let reads: Vec<(u8, u16, u16)> = match &request {
            Request::SyncRead {
                address,
                length,
                ids,
            } => ids.iter().map(|&id| (id, *address, *length)).collect(),
            Request::BulkRead { items } => items.clone(),
            _ => {
                let to = packet.id;
                return self
                    .servos
                    .values_mut()
                    .filter(|s| to == BROADCAST || s.id() == to)
                    .filter_map(|s| s.execute(protocol, &request))
                    .filter(|_| {
                        // 2.0's broadcast ping is answered by every servo; 1.0's by none.
                        to != BROADCAST
                            || (protocol == Protocol::V2 && matches!(request, Request::Ping { .. }))
                    })
                    .collect();
            }
        };
        // Each servo asked answers in turn; a missing one leaves a gap the host times out on,
        // and the servos after it still answer.
        reads
            .into_iter()
            .filter_map(|(id, address, length)| {
                let s = self.servos.get(&id)?;
                Some(match s.read(address, length) {
                    Some(bytes) => Status {
                        id,
                        error: 0,
                        params: bytes,
                    },
                    None => Status {
                        id,
                        error: if protocol == Protocol::V1 {
                            error::V1_RANGE
                        } else {
                            error::V2_RANGE
                        },
                        params: vec![],
                    },
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poppy_leg() -> Bus {
        let mx28 = Model::named("MX-28").unwrap();
        Bus::new(Protocol::V1, &[(11, mx28), (12, mx28), (14, mx28)])
    }

    fn say(bus: &mut Bus, r: Request) -> Vec<Status> {
        let p = bus.protocol;
        bus.answer(&r.packet(p).unwrap())
    }

    #[test]
    fn a_sync_write_moves_each_servo_and_a_bulk_read_answers_in_turn() {
        let mut bus = poppy_leg();
        say(
            &mut bus,
            Request::Write {
                id: BROADCAST,
                address: 24,
                data: vec![1],
            },
        );
        let goal = |p: u16| p.to_le_bytes().to_vec();
        let sync = Request::SyncWrite {
            address: 30,
            length: 2,
            items: vec![(11, goal(3072)), (12, goal(1024)), (13, goal(10))],
        };
        assert!(
            say(&mut bus, sync).is_empty(),
            "a sync write is answered by none"
        );
        // 60 rpm is 4096 positions a second: 0.1 s moves 409.6 of the 1024 to go.
        bus.step(0.1);
        assert_eq!(
            bus.servo(11)
                .unwrap()
                .get(Model::named("MX-28").unwrap().table.present_position),
            2458
        );
        bus.step(1.0);
        assert_eq!(bus.servo(11).unwrap().degrees(), 90.0);
        assert_eq!(bus.servo(12).unwrap().degrees(), -90.0);
        assert_eq!(
            bus.servo(14).unwrap().degrees(),
            0.0,
            "not in the sync write"
        );
        // Servo 13 is missing: the others still answer, in the order asked.
        let read = Request::BulkRead {
            items: vec![(12, 36, 2), (13, 36, 2), (11, 36, 2)],
        };
        let answers = say(&mut bus, read);
        let ids: Vec<u8> = answers.iter().map(|s| s.id).collect();
        assert_eq!(ids, [12, 11]);
        assert_eq!(answers[1].params, 3072u16.to_le_bytes());
    }

    #[test]
    fn refusals_are_the_protocols_error_bits() {
        let mut bus = poppy_leg();
        // Past the table, and a goal past the angle limit, are range errors (1.0's bit 3).
        let past = say(
            &mut bus,
            Request::Read {
                id: 11,
                address: 48,
                length: 4,
            },
        );
        assert_eq!(past[0].error, 1 << 3);
        say(
            &mut bus,
            Request::Write {
                id: 11,
                address: 8,
                data: 3000u16.to_le_bytes().to_vec(),
            },
        );
        let far = say(
            &mut bus,
            Request::Write {
                id: 11,
                address: 30,
                data: 3500u16.to_le_bytes().to_vec(),
            },
        );
        assert_eq!(far[0].error, 1 << 3);
        assert_eq!(
            bus.servo(11)
                .unwrap()
                .get(Model::named("MX-28").unwrap().table.goal_position),
            2048,
            "refused: unchanged"
        );
        // A servo the bus lacks answers nothing; nor does 1.0's broadcast ping.
        assert!(say(&mut bus, Request::Ping { id: 99 }).is_empty());
        assert!(say(&mut bus, Request::Ping { id: BROADCAST }).is_empty());

        // 2.0: the EEPROM is closed while the torque is on; the model answers a ping.
        let xm = Model::named("XM430-W210").unwrap();
        let mut x = Bus::new(Protocol::V2, &[(1, xm)]);
        let ping = say(&mut x, Request::Ping { id: BROADCAST });
        assert_eq!(
            (ping[0].id, &ping[0].params[..]),
            (1, &[0x06, 0x04, FIRMWARE][..])
        );
        say(
            &mut x,
            Request::Write {
                id: 1,
                address: 64,
                data: vec![1],
            },
        );
        let eeprom = say(
            &mut x,
            Request::Write {
                id: 1,
                address: 9,
                data: vec![0],
            },
        );
        assert_eq!(eeprom[0].error, 7, "access error");
        let present = say(
            &mut x,
            Request::Write {
                id: 1,
                address: 132,
                data: vec![0; 4],
            },
        );
        assert_eq!(present[0].error, 7, "present position is read-only");
        let sync = Request::SyncRead {
            address: 132,
            length: 4,
            ids: vec![1],
        };
        assert_eq!(say(&mut x, sync)[0].params, 2048u32.to_le_bytes());
    }
}
