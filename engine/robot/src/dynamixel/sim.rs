//! A Dynamixel bus simulator behind a pseudo-terminal: servos of the models asked for
//! ([`super::servo::Bus`]) answering the host's packets as a real bus does, at the line's byte
//! rate and after each servo's status return delay, with faults on demand (a status lost, a
//! status with a bad checksum, an error bit raised).

use std::io::{self, Read, Write};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serialport::TTYPort;

use super::model::Model;
use super::servo::Bus;
use super::{Protocol, Read as Found, read};

/// Faults the simulated bus injects, each a percentage of the status packets it would send.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BusFaults {
    /// The status is not sent (the host times out).
    pub drop_percent: f64,
    /// One byte of the status is flipped (the host sees a bad checksum or CRC).
    pub corrupt_percent: f64,
    /// The status carries an error bit (1.0: overheating; 2.0: the hardware alert).
    pub error_percent: f64,
    /// Ids of a robot file's servos that are not on the bus (unplugged): nothing answers them.
    pub missing: Vec<u8>,
}

/// What the simulated bus is.
#[derive(Debug, Clone)]
pub struct BusConfig {
    /// The protocol its servos speak.
    pub protocol: Protocol,
    /// Its servos, `(id, model)`.
    pub servos: Vec<(u8, &'static Model)>,
    /// The line's bits per second, for its byte time (10 bits a byte); `None`: no line delay.
    pub baud: Option<u32>,
    /// Faults to inject.
    pub faults: BusFaults,
    /// The faults' random seed.
    pub seed: u64,
}

/// What the simulated bus did.
#[derive(Debug, Default)]
pub struct BusStats {
    /// Packets read whole.
    pub packets: AtomicU64,
    /// Byte runs that were no packet, or failed their checksum.
    pub rejected: AtomicU64,
    /// Status packets sent.
    pub statuses: AtomicU64,
    /// Status packets dropped, corrupted or given an error bit by the faults.
    pub faulted: AtomicU64,
    /// Sync writes taken (a whole pose each).
    pub sync_writes: AtomicU64,
}

impl BusStats {
    /// The counters on one line.
    pub fn summary(&self) -> String {
        let n = |c: &AtomicU64| c.load(Ordering::Relaxed);
        format!(
            "{} packets ({} sync writes), {} statuses, {} rejected, {} faulted",
            n(&self.packets),
            n(&self.sync_writes),
            n(&self.statuses),
            n(&self.rejected),
            n(&self.faulted)
        )
    }
}

/// A running bus simulator.
pub struct BusSimulator {
    path: String,
    stats: Arc<BusStats>,
    bus: Arc<Mutex<(Bus, Instant)>>,
    worker: crate::pty::Worker,
}

impl BusSimulator {
    /// Opens a pseudo-terminal pair and starts the servos behind its master side.
    pub fn start(config: BusConfig) -> io::Result<BusSimulator> {
        let (master, path) = crate::pty::pair()?;
        let bus = Arc::new(Mutex::new((
            Bus::new(config.protocol, &config.servos),
            Instant::now(),
        )));
        let stop = Arc::new(AtomicBool::new(false));
        let stats = Arc::new(BusStats::default());
        let mut line = Line {
            rng: fastrand::Rng::with_seed(config.seed),
            config,
            master,
            bus: bus.clone(),
            stop: stop.clone(),
            stats: stats.clone(),
        };
        let worker = crate::pty::Worker::start("dynamixel-sim", stop, move || line.run())?;
        Ok(BusSimulator {
            path,
            stats,
            bus,
            worker,
        })
    }

    /// The device path the host opens.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Live counters.
    pub fn stats(&self) -> &BusStats {
        &self.stats
    }

    /// Servo `id`'s angle now, degrees from its centre.
    pub fn degrees(&self, id: u8) -> Option<f64> {
        let mut guard = self.bus.lock().expect("simulator lock");
        let (bus, at) = &mut *guard;
        bus.step(at.elapsed().as_secs_f64());
        *at = Instant::now();
        bus.servo(id).map(|s| s.degrees())
    }

    /// Stops the simulator and closes the port.
    pub fn stop(mut self) -> io::Result<()> {
        self.worker.shutdown()
    }
}

struct Line {
    config: BusConfig,
    master: TTYPort,
    bus: Arc<Mutex<(Bus, Instant)>>,
    stop: Arc<AtomicBool>,
    stats: Arc<BusStats>,
    rng: fastrand::Rng,
}

impl Line {
    fn byte_time(&self) -> Duration {
        self.config.baud.map_or(Duration::ZERO, |b| {
            Duration::from_secs_f64(10.0 / f64::from(b))
        })
    }

    fn run(&mut self) -> io::Result<()> {
        let byte_time = self.byte_time();
        let protocol = self.config.protocol;
        let mut buf = [0u8; 512];
        let mut pending: Vec<u8> = Vec::new();
        // When the last byte received has fully arrived on the emulated wire.
        let mut wire = Instant::now();
        while !self.stop.load(Ordering::Relaxed) {
            let n = match self.master.read(&mut buf) {
                Ok(n) => n,
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                    ) =>
                {
                    continue;
                }
                Err(_) => {
                    // No host has the port open: wait for one.
                    std::thread::sleep(Duration::from_millis(2));
                    continue;
                }
            };
            let arrival = Instant::now();
            wire = wire.max(arrival) + byte_time * n as u32;
            pending.extend_from_slice(&buf[..n]);
            // The bytes take the line's time to arrive: nothing more is read before then, so a
            // host that writes faster waits on the pseudo-terminal as on a real line.
            let now = Instant::now();
            if wire > now {
                std::thread::sleep(wire - now);
            }
            loop {
                match read(protocol, &pending) {
                    Found::Packet(packet, used) => {
                        pending.drain(..used);
                        bump(&self.stats.packets);
                        self.answer(&packet, wire)?;
                    }
                    Found::Bad { skip, error } => {
                        if error.is_some() {
                            bump(&self.stats.rejected);
                        }
                        pending.drain(..skip.min(pending.len()));
                    }
                    Found::More => break,
                }
            }
        }
        Ok(())
    }

    /// Answers one packet that finished arriving at `wire`: each status after its servo's
    /// return delay and the time the bytes before it took on the line.
    fn answer(&mut self, packet: &super::Packet, wire: Instant) -> io::Result<()> {
        let protocol = self.config.protocol;
        let statuses = {
            let mut guard = self.bus.lock().expect("simulator lock");
            let (bus, at) = &mut *guard;
            bus.step(at.elapsed().as_secs_f64());
            *at = Instant::now();
            if packet.instruction == super::instruction::SYNC_WRITE {
                bump(&self.stats.sync_writes);
            }
            let statuses = bus.answer(packet);
            statuses
                .into_iter()
                .map(|s| {
                    let delay = bus
                        .servo(s.id)
                        .map_or(0, |servo| servo.get(servo.model.table.return_delay));
                    (s, Duration::from_micros(2 * u64::from(delay)))
                })
                .collect::<Vec<_>>()
        };
        let mut at = wire;
        let f = self.config.faults.clone();
        for (mut status, delay) in statuses {
            at += delay;
            let roll = |rng: &mut fastrand::Rng, percent: f64| {
                percent > 0.0 && rng.f64() * 100.0 < percent
            };
            if roll(&mut self.rng, f.drop_percent) {
                bump(&self.stats.faulted);
                continue;
            }
            if roll(&mut self.rng, f.error_percent) {
                bump(&self.stats.faulted);
                status.error |= if protocol == Protocol::V1 {
                    1 << 2
                } else {
                    0x80
                };
            }
            let mut bytes = status
                .packet(protocol)
                .encode(protocol)
                .map_err(|e| io::Error::other(e.to_string()))?;
            if roll(&mut self.rng, f.corrupt_percent) {
                bump(&self.stats.faulted);
                let i = self.rng.usize(2..bytes.len());
                bytes[i] ^= 0x40;
            }
            let now = Instant::now();
            if at > now {
                std::thread::sleep(at - now);
            }
            self.master.write_all(&bytes)?;
            self.master.flush()?;
            at = at.max(Instant::now()) + self.byte_time() * bytes.len() as u32;
            bump(&self.stats.statuses);
        }
        Ok(())
    }
}

fn bump(c: &AtomicU64) {
    c.fetch_add(1, Ordering::Relaxed);
}
