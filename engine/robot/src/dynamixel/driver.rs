//! The Dynamixel driver: one bus on a serial port. Each instruction is written, then the status
//! packets it asks for are read, each within the timeout; a packet lost or garbled is asked for
//! again (the retries), and a status with error bits is an error that names the servo and the
//! fault.

use std::io::{Read, Write as _};
use std::time::{Duration, Instant};

use serialport::{ClearBuffer, DataBits, FlowControl, Parity, SerialPort, StopBits};

use super::model::Register;
use super::{PacketError, Protocol, Read as Found, Request, Status, read};

/// How patient the driver is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BusOptions {
    /// How long to wait for one status packet.
    pub timeout: Duration,
    /// How many times an instruction whose answer is lost or garbled is sent again.
    pub retries: u32,
}

impl Default for BusOptions {
    fn default() -> Self {
        // At 1 Mbps a status takes a fraction of a millisecond after the servo's 0.5 ms return
        // delay; 20 ms is patient even at 57600 baud.
        BusOptions {
            timeout: Duration::from_millis(20),
            retries: 2,
        }
    }
}

/// What went wrong on the bus.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// The port did not open.
    #[error("opening {port}: {source}")]
    Open {
        /// The device.
        port: String,
        /// Why.
        #[source]
        source: serialport::Error,
    },
    /// Reading or writing the port failed.
    #[error("the bus's port: {0}")]
    Io(#[from] std::io::Error),
    /// The instruction cannot be said in the bus's protocol.
    #[error(transparent)]
    Packet(#[from] PacketError),
    /// No status came from a servo (after every retry).
    #[error("servo {id} did not answer {what} within {timeout_ms} ms ({tries} tries)")]
    NoAnswer {
        /// The servo.
        id: u8,
        /// The instruction.
        what: &'static str,
        /// The timeout.
        timeout_ms: u64,
        /// How many times it was sent.
        tries: u32,
    },
    /// A servo answered with error bits.
    #[error("servo {id}: {}", faults.join(", "))]
    Fault {
        /// The servo.
        id: u8,
        /// What its error byte says.
        faults: Vec<&'static str>,
    },
}

/// Counters of one driver.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct BusStats {
    /// Instructions written (retries included).
    pub sent: u64,
    /// Instructions sent again after a lost or garbled answer.
    pub retries: u64,
    /// Status packets read whole.
    pub statuses: u64,
}

/// One Dynamixel bus.
pub struct BusDriver {
    port: Box<dyn SerialPort>,
    protocol: Protocol,
    baud: u32,
    options: BusOptions,
    /// What the driver did.
    pub stats: BusStats,
}

impl BusDriver {
    /// Opens the bus on `path` at `baud`.
    pub fn open(
        path: &str,
        protocol: Protocol,
        baud: u32,
        options: BusOptions,
    ) -> Result<BusDriver, BusError> {
        let open_err = |source| BusError::Open {
            port: path.to_string(),
            source,
        };
        let port = serialport::new(path, baud)
            .data_bits(DataBits::Eight)
            .parity(Parity::None)
            .stop_bits(StopBits::One)
            .flow_control(FlowControl::None)
            .timeout(Duration::from_millis(1))
            .open()
            .map_err(open_err)?;
        port.clear(ClearBuffer::All).map_err(open_err)?;
        Ok(BusDriver {
            port,
            protocol,
            baud,
            options,
            stats: BusStats::default(),
        })
    }

    /// The bus's protocol.
    pub fn protocol(&self) -> Protocol {
        self.protocol
    }

    /// Sends `request` and reads every status it asks for, in order: sent again whole when a
    /// status is lost or garbled, up to the retries.
    pub fn transact(
        &mut self,
        request: &Request,
        what: &'static str,
    ) -> Result<Vec<Status>, BusError> {
        let bytes = request.encode(self.protocol)?;
        let expected = request.answers(self.protocol);
        let mut tries = 0;
        loop {
            tries += 1;
            self.port
                .clear(ClearBuffer::Input)
                .map_err(std::io::Error::from)?;
            self.write(&bytes)?;
            self.stats.sent += 1;
            match self.statuses(&expected)? {
                Ok(statuses) => {
                    if let Some(bad) = statuses.iter().find(|s| s.error != 0) {
                        return Err(BusError::Fault {
                            id: bad.id,
                            faults: bad.faults(self.protocol),
                        });
                    }
                    return Ok(statuses);
                }
                Err(missing) if tries > self.options.retries => {
                    return Err(BusError::NoAnswer {
                        id: missing,
                        what,
                        timeout_ms: self.options.timeout.as_millis() as u64,
                        tries,
                    });
                }
                Err(_) => self.stats.retries += 1,
            }
        }
    }

    /// Writes `bytes` whole. The port's timeout is short (it paces the reads); a line that is
    /// still sending what came before may take the bytes' own line time, plus the timeout,
    /// before it takes them.
    fn write(&mut self, bytes: &[u8]) -> Result<(), BusError> {
        let line = Duration::from_secs_f64(10.0 * bytes.len() as f64 / f64::from(self.baud));
        let deadline = Instant::now() + 2 * line + self.options.timeout;
        let mut sent = 0;
        while sent < bytes.len() {
            match self.port.write(&bytes[sent..]) {
                Ok(n) => sent += n,
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut && Instant::now() < deadline => {
                }
                Err(e) => return Err(e.into()),
            }
        }
        self.port.flush()?;
        Ok(())
    }

    /// Reads the statuses `expected` (id, parameter bytes) in order; `Err(id)` names the first
    /// servo whose status did not come whole within the timeout.
    fn statuses(&mut self, expected: &[(u8, usize)]) -> Result<Result<Vec<Status>, u8>, BusError> {
        let mut pending: Vec<u8> = Vec::new();
        let mut out = Vec::with_capacity(expected.len());
        let mut buf = [0u8; 256];
        for &(id, length) in expected {
            let deadline = Instant::now() + self.options.timeout;
            let status = loop {
                match read(self.protocol, &pending) {
                    Found::Packet(p, used) => {
                        pending.drain(..used);
                        match Status::from_packet(self.protocol, &p) {
                            Ok(s) if s.id == id && (s.params.len() == length || s.error != 0) => {
                                break Some(s);
                            }
                            // Another servo's, or the wrong shape: not this one's answer.
                            _ => continue,
                        }
                    }
                    Found::Bad { skip, .. } => {
                        pending.drain(..skip.min(pending.len()));
                        continue;
                    }
                    Found::More => {}
                }
                if Instant::now() >= deadline {
                    break None;
                }
                match self.port.read(&mut buf) {
                    Ok(n) => pending.extend_from_slice(&buf[..n]),
                    Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                    Err(e) => return Err(e.into()),
                }
            };
            match status {
                Some(s) => {
                    self.stats.statuses += 1;
                    out.push(s);
                }
                None => return Ok(Err(id)),
            }
        }
        Ok(Ok(out))
    }

    /// Servo `id`'s model number, or `None` when no servo answers: 2.0's ping reports it, 1.0's
    /// is read from address 0.
    pub fn ping(&mut self, id: u8) -> Result<Option<u16>, BusError> {
        let answer = match self.protocol {
            Protocol::V2 => self.transact(&Request::Ping { id }, "a ping"),
            Protocol::V1 => self.transact(
                &Request::Read {
                    id,
                    address: 0,
                    length: 2,
                },
                "a ping",
            ),
        };
        match answer {
            Ok(s) => Ok(s
                .first()
                .and_then(|s| s.params.get(..2))
                .map(|b| u16::from_le_bytes([b[0], b[1]]))),
            Err(BusError::NoAnswer { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// Register `r` of servo `id`.
    pub fn read_register(&mut self, id: u8, r: Register) -> Result<u32, BusError> {
        let s = self.transact(
            &Request::Read {
                id,
                address: r.address,
                length: u16::from(r.width),
            },
            "a read",
        )?;
        Ok(value(&s[0].params))
    }

    /// Writes `v` to register `r` of servo `id` (or of every servo: [`super::BROADCAST`]).
    pub fn write_register(&mut self, id: u8, r: Register, v: u32) -> Result<(), BusError> {
        let data = v.to_le_bytes()[..usize::from(r.width)].to_vec();
        self.transact(
            &Request::Write {
                id,
                address: r.address,
                data,
            },
            "a write",
        )?;
        Ok(())
    }

    /// Writes register `r` of several servos in one packet: a whole pose's goal positions.
    pub fn sync_write(&mut self, r: Register, values: &[(u8, u32)]) -> Result<(), BusError> {
        let items = values
            .iter()
            .map(|&(id, v)| (id, v.to_le_bytes()[..usize::from(r.width)].to_vec()))
            .collect();
        self.sync_write_bytes(r.address, u16::from(r.width), items)
    }

    /// Writes `length` bytes from `address` of several servos in one packet (`items`: each
    /// servo's id and bytes): registers side by side, such as a goal and its speed.
    pub fn sync_write_bytes(
        &mut self,
        address: u16,
        length: u16,
        items: Vec<(u8, Vec<u8>)>,
    ) -> Result<(), BusError> {
        self.transact(
            &Request::SyncWrite {
                address,
                length,
                items,
            },
            "a sync write",
        )?;
        Ok(())
    }

    /// Register `r` of each servo of `ids`, in one instruction: 2.0's sync read, 1.0's bulk
    /// read (MX servos; AX servos have none, and are read one by one).
    pub fn read_many(
        &mut self,
        r: Register,
        ids: &[u8],
        one_by_one: bool,
    ) -> Result<Vec<u32>, BusError> {
        if one_by_one {
            return ids.iter().map(|&id| self.read_register(id, r)).collect();
        }
        let length = u16::from(r.width);
        let request = match self.protocol {
            Protocol::V2 => Request::SyncRead {
                address: r.address,
                length,
                ids: ids.to_vec(),
            },
            Protocol::V1 => Request::BulkRead {
                items: ids.iter().map(|&id| (id, r.address, length)).collect(),
            },
        };
        let statuses = self.transact(&request, "a read of several servos")?;
        Ok(statuses.iter().map(|s| value(&s.params)).collect())
    }
}

/// A little-endian register value.
fn value(bytes: &[u8]) -> u32 {
    bytes.iter().rev().fold(0, |v, &b| (v << 8) | u32::from(b))
}

#[cfg(test)]
mod tests {
    use super::super::BROADCAST;
    use super::super::model::Model;
    use super::super::sim::{BusConfig, BusFaults, BusSimulator};
    use super::*;

    fn sim(protocol: Protocol, model: &str, faults: BusFaults) -> BusSimulator {
        let m = Model::named(model).unwrap();
        BusSimulator::start(BusConfig {
            protocol,
            servos: vec![(11, m), (12, m), (14, m)],
            baud: Some(1_000_000),
            faults,
            seed: 7,
        })
        .unwrap()
    }

    fn patient() -> BusOptions {
        // A loaded test machine: generous, the line itself is fast.
        BusOptions {
            timeout: Duration::from_millis(200),
            retries: 3,
        }
    }

    #[test]
    fn a_pose_is_sync_written_and_read_back_over_a_pseudo_terminal() {
        for (protocol, model) in [(Protocol::V1, "MX-28"), (Protocol::V2, "XM430-W350")] {
            let s = sim(protocol, model, BusFaults::default());
            let m = Model::named(model).unwrap();
            let t = m.table;
            let mut bus = BusDriver::open(s.path(), protocol, 1_000_000, patient()).unwrap();
            assert_eq!(bus.ping(11).unwrap(), Some(m.number));
            assert_eq!(bus.ping(13).unwrap(), None, "no servo 13");
            bus.write_register(BROADCAST, t.torque_enable, 1).unwrap();
            let goal = |deg: f64| m.position(deg).unwrap();
            bus.sync_write(
                t.goal_position,
                &[(11, goal(30.0)), (12, goal(-45.0)), (14, goal(90.0))],
            )
            .unwrap();
            // 60 rpm: 90° takes 0.25 s.
            std::thread::sleep(Duration::from_millis(400));
            let at = bus
                .read_many(t.present_position, &[11, 12, 14], false)
                .unwrap();
            let degrees: Vec<f64> = at
                .iter()
                .map(|&p| (m.degrees(p) * 10.0).round() / 10.0)
                .collect();
            assert_eq!(degrees, [30.0, -45.0, 90.0], "{protocol:?}");
            assert_eq!(s.degrees(14).map(f64::round), Some(90.0));
            assert_eq!(
                s.stats()
                    .sync_writes
                    .load(std::sync::atomic::Ordering::Relaxed),
                1
            );
        }
    }

    #[test]
    fn baud_rates_past_one_megabit_are_opened_and_paced() {
        // X-series servos run up to 4.5 Mbps: the port opens at the rate, and the simulated
        // line carries a status at it.
        for baud in [2_000_000, 3_000_000, 4_000_000] {
            let m = Model::named("XM430-W350").unwrap();
            let s = BusSimulator::start(BusConfig {
                protocol: Protocol::V2,
                servos: vec![(1, m)],
                baud: Some(baud),
                faults: BusFaults::default(),
                seed: 1,
            })
            .unwrap();
            let mut bus = BusDriver::open(s.path(), Protocol::V2, baud, patient()).unwrap();
            assert_eq!(bus.ping(1).unwrap(), Some(m.number), "{baud}");
        }
    }

    fn open(s: &BusSimulator, timeout_ms: u64, retries: u32) -> BusDriver {
        let options = BusOptions {
            timeout: Duration::from_millis(timeout_ms),
            retries,
        };
        BusDriver::open(s.path(), Protocol::V1, 1_000_000, options).unwrap()
    }

    #[test]
    fn lost_and_garbled_statuses_are_asked_again_and_faults_named() {
        let m = Model::named("MX-28").unwrap();
        let faulty = |drop_percent, corrupt_percent, error_percent| {
            let faults = BusFaults {
                drop_percent,
                corrupt_percent,
                error_percent,
                missing: Vec::new(),
            };
            sim(Protocol::V1, "MX-28", faults)
        };
        // Every status lost: the servo is named after the retries.
        let s = faulty(100.0, 0.0, 0.0);
        let e = open(&s, 30, 2)
            .read_register(12, m.table.present_position)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "servo 12 did not answer a read within 30 ms (3 tries)"
        );
        drop(s);
        // Half of them garbled: the retries get every read through.
        let s = faulty(0.0, 50.0, 0.0);
        let mut bus = open(&s, 50, 10);
        for _ in 0..10 {
            assert_eq!(
                bus.read_register(11, m.table.present_position).unwrap(),
                2048
            );
        }
        assert!(bus.stats.retries > 0, "{:?}", bus.stats);
        drop(s);
        // An error bit: the servo and the fault are named.
        let s = faulty(0.0, 0.0, 100.0);
        let e = open(&s, 200, 3)
            .read_register(14, m.table.present_position)
            .unwrap_err();
        assert_eq!(e.to_string(), "servo 14: overheating");
    }
}
