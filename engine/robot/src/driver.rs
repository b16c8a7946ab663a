//! The serial driver: RCB-1 commands over a real serial port (or the simulator's pseudo-terminal),
//! with timeouts and retries, and the operations a KHR-1 needs over all its boards.

use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use serialport::{ClearBuffer, DataBits, FlowControl, Parity, SerialPort, StopBits};

use crate::rcb1::{self, CHANNELS, Positions, ProtocolError, Reply, Request, Trims};

/// The RCB-1's baud rate.
pub const BAUD: u32 = 115_200;

/// How the driver talks to the boards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverOptions {
    /// How long to wait for a whole reply (RCB-1 boards answer within about 30 ms).
    pub timeout: Duration,
    /// Tries per command before giving up (input is flushed between tries).
    pub tries: u32,
}

impl Default for DriverOptions {
    fn default() -> Self {
        DriverOptions {
            timeout: Duration::from_millis(30),
            tries: 4,
        }
    }
}

/// Why a command did not go through.
#[derive(Debug, thiserror::Error)]
pub enum DriverError {
    /// The port could not be opened or configured.
    #[error("cannot open {port}: {source}")]
    Open {
        port: String,
        #[source]
        source: serialport::Error,
    },
    /// A value the board cannot take; nothing was sent.
    #[error("not sent: {0}")]
    Invalid(#[from] ProtocolError),
    /// Every try timed out or got a bad reply.
    #[error("board {board} did not answer {command} after {tries} tries (last: {last})")]
    NoReply {
        command: &'static str,
        board: u8,
        tries: u32,
        last: String,
    },
    /// The port went away (cable pulled, simulator closed).
    #[error("the port is gone: {0}")]
    Gone(#[source] io::Error),
    /// A stored motion that the boards cannot hold.
    #[error("{0}")]
    Memory(String),
}

/// Counters of the driver's work.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DriverStats {
    /// Commands that got a good reply.
    pub commands: u64,
    /// Tries repeated after a timeout or a bad reply.
    pub retries: u64,
}

/// The boards of one robot on one serial line.
pub struct Driver {
    port: Box<dyn SerialPort>,
    options: DriverOptions,
    boards: u8,
    stats: DriverStats,
}

impl Driver {
    /// Opens `path` at 115200 8N1 and drives DTR low (the Kondo cable ties the robot's TX to
    /// DTR; a pseudo-terminal has no modem lines, so there it is skipped).
    pub fn open(path: &str, boards: u8, options: DriverOptions) -> Result<Driver, DriverError> {
        let open_err = |source| DriverError::Open {
            port: path.to_string(),
            source,
        };
        let mut port = serialport::new(path, BAUD)
            .data_bits(DataBits::Eight)
            .parity(Parity::None)
            .stop_bits(StopBits::One)
            .flow_control(FlowControl::None)
            .timeout(options.timeout)
            .open()
            .map_err(open_err)?;
        if let Err(e) = port.write_data_terminal_ready(false)
            && !is_pty(path)
        {
            return Err(open_err(e));
        }
        port.clear(ClearBuffer::All).map_err(open_err)?;
        Ok(Driver::from_port(port, boards, options))
    }

    /// A driver over an already open port.
    pub fn from_port(port: Box<dyn SerialPort>, boards: u8, options: DriverOptions) -> Driver {
        Driver {
            port,
            options,
            boards,
            stats: DriverStats::default(),
        }
    }

    /// How many boards share the line.
    pub fn boards(&self) -> u8 {
        self.boards
    }

    /// What the driver has done so far.
    pub fn stats(&self) -> DriverStats {
        self.stats
    }

    /// Sends one command and returns its reply, retrying on a timeout or a bad reply.
    pub fn call(&mut self, request: &Request) -> Result<Reply, DriverError> {
        let bytes = request.encode()?;
        let mut last = String::new();
        for attempt in 0..self.options.tries.max(1) {
            if attempt > 0 {
                self.stats.retries += 1;
            }
            self.port
                .clear(ClearBuffer::Input)
                .map_err(|e| DriverError::Gone(e.into()))?;
            self.port.write_all(&bytes).map_err(DriverError::Gone)?;
            match self.await_reply(request).map_err(DriverError::Gone)? {
                Ok(reply) => {
                    self.stats.commands += 1;
                    return Ok(reply);
                }
                Err(why) => last = why,
            }
        }
        Err(DriverError::NoReply {
            command: request.name(),
            board: request.board(),
            tries: self.options.tries.max(1),
            last,
        })
    }

    /// Reads until a good reply to `request` ends the input or the reply timeout passes.
    /// Only the newest bytes count: a late reply to an earlier try (or command) that arrives
    /// first is skipped, not taken for this one. The inner error says why this try failed.
    fn await_reply(&mut self, request: &Request) -> io::Result<Result<Reply, String>> {
        let n = request.reply_len();
        let deadline = Instant::now() + self.options.timeout;
        let mut got: Vec<u8> = Vec::with_capacity(2 * n);
        let mut buf = [0u8; 64];
        let mut why = None;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            self.port.set_timeout(left).map_err(io::Error::from)?;
            match self.port.read(&mut buf) {
                Ok(0) => return Err(io::Error::new(io::ErrorKind::UnexpectedEof, "end of file")),
                Ok(k) => got.extend_from_slice(&buf[..k]),
                Err(e) if e.kind() == io::ErrorKind::TimedOut => break,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            }
            if got.len() >= n {
                match request.decode_reply(&got[got.len() - n..]) {
                    Ok(reply) => return Ok(Ok(reply)),
                    Err(e) => why = Some(e.to_string()),
                }
            }
        }
        Ok(Err(why.unwrap_or_else(|| {
            format!(
                "timed out after {} ms with {} of {n} bytes",
                self.options.timeout.as_millis(),
                got.len()
            )
        })))
    }

    fn ack(&mut self, request: Request) -> Result<(), DriverError> {
        match self.call(&request)? {
            Reply::Ack => Ok(()),
            other => unreachable!("decode_reply gives Ack for {request:?}, got {other:?}"),
        }
    }

    fn positions_of(&mut self, request: Request) -> Result<Positions, DriverError> {
        match self.call(&request)? {
            Reply::Positions(p) => Ok(p),
            other => unreachable!("decode_reply gives positions for {request:?}, got {other:?}"),
        }
    }

    /// Moves all servos: one `FD` per board. `slots` holds every slot of every board.
    pub fn set_positions(&mut self, slots: &[u8], speed: u8) -> Result<(), DriverError> {
        for (board, chunk) in self.chunks(slots)?.into_iter().enumerate() {
            self.ack(Request::SetPositions {
                board: board as u8,
                speed,
                positions: chunk,
            })?;
        }
        Ok(())
    }

    fn chunks(&self, slots: &[u8]) -> Result<Vec<Positions>, DriverError> {
        let want = usize::from(self.boards) * CHANNELS;
        if slots.len() != want {
            return Err(DriverError::Memory(format!(
                "{} slot values given, the boards have {want}",
                slots.len()
            )));
        }
        Ok(slots
            .chunks(CHANNELS)
            .map(|c| c.try_into().expect("12 a board"))
            .collect())
    }

    /// The current positions of all slots.
    pub fn positions(&mut self) -> Result<Vec<u8>, DriverError> {
        self.each_board(|board| Request::GetPositions { board })
    }

    /// The positions once the servos stopped moving: read until two reads 50 ms apart agree
    /// (the boards, and the simulator, report servos still on their way), at most `within`.
    /// Whether they settled, and where they were.
    pub fn settled_positions(&mut self, within: Duration) -> Result<(Vec<u8>, bool), DriverError> {
        crate::clock::settled(within, || self.positions())
    }

    /// The home positions of all slots.
    pub fn home(&mut self) -> Result<Vec<u8>, DriverError> {
        self.each_board(|board| Request::GetHome { board })
    }

    fn each_board(&mut self, request: impl Fn(u8) -> Request) -> Result<Vec<u8>, DriverError> {
        let mut out = Vec::new();
        for board in 0..self.boards {
            out.extend(self.positions_of(request(board))?);
        }
        Ok(out)
    }

    /// Makes the current pose the boards' home pose (an EEPROM write).
    pub fn set_home_from_current(&mut self) -> Result<(), DriverError> {
        for board in 0..self.boards {
            self.ack(Request::SetHomeFromCurrent { board })?;
        }
        Ok(())
    }

    /// Moves to the boards' stored home pose.
    pub fn go_home(&mut self, speed: u8) -> Result<(), DriverError> {
        let home = self.home()?;
        self.set_positions(&home, speed)
    }

    /// The servo trims of all slots.
    pub fn trims(&mut self) -> Result<Vec<i8>, DriverError> {
        let mut out = Vec::new();
        for board in 0..self.boards {
            match self.call(&Request::GetTrims { board })? {
                Reply::Trims(t) => out.extend(t),
                other => unreachable!("decode_reply gives trims, got {other:?}"),
            }
        }
        Ok(out)
    }

    /// Sets the servo trims of all slots (−20..=19 each).
    pub fn set_trims(&mut self, trims: &[i8]) -> Result<(), DriverError> {
        let want = usize::from(self.boards) * CHANNELS;
        if trims.len() != want {
            return Err(DriverError::Memory(format!(
                "{} trims given, the boards have {want} slots",
                trims.len()
            )));
        }
        for (board, chunk) in trims.chunks(CHANNELS).enumerate() {
            let trims: Trims = chunk.try_into().expect("12 a board");
            self.ack(Request::SetTrims {
                board: board as u8,
                trims,
            })?;
        }
        Ok(())
    }

    /// Stores a motion in board memory as motion `slot`: one `F9` per keyframe and board, then
    /// the position count (`F7`). `keyframes` are `(speed, all slots)`.
    pub fn upload(&mut self, slot: u8, keyframes: &[(u8, Vec<u8>)]) -> Result<(), DriverError> {
        if slot >= rcb1::MOTIONS {
            return Err(DriverError::Memory(format!(
                "motion slot {slot} does not exist: the boards store motions 0..={}",
                rcb1::MOTIONS - 1
            )));
        }
        if keyframes.len() > usize::from(rcb1::POSITIONS) {
            return Err(DriverError::Memory(format!(
                "the motion has {} positions; a stored motion holds at most {} \
                 (stream it with `adverb play` instead)",
                keyframes.len(),
                rcb1::POSITIONS
            )));
        }
        // Check every keyframe before writing any, so a bad one leaves the memory untouched.
        let mut all = Vec::with_capacity(keyframes.len());
        for (speed, slots) in keyframes {
            let chunks = self.chunks(slots)?;
            for (board, positions) in chunks.iter().enumerate() {
                Request::WriteMotionPosition {
                    board: board as u8,
                    motion: slot,
                    position: 0,
                    speed: *speed,
                    positions: *positions,
                }
                .validate()?;
            }
            all.push((*speed, chunks));
        }
        for (i, (speed, chunks)) in all.into_iter().enumerate() {
            for (board, positions) in chunks.into_iter().enumerate() {
                self.ack(Request::WriteMotionPosition {
                    board: board as u8,
                    motion: slot,
                    position: i as u8,
                    speed,
                    positions,
                })?;
            }
        }
        for board in 0..self.boards {
            self.ack(Request::SetMotionCount {
                board,
                motion: slot,
                count: keyframes.len() as u8,
            })?;
        }
        Ok(())
    }

    /// Plays stored motion `motion` on every board.
    pub fn play_stored(&mut self, motion: u8) -> Result<(), DriverError> {
        for board in 0..self.boards {
            self.ack(Request::PlayMotion { board, motion })?;
        }
        Ok(())
    }

    /// Plays stored scenario `scenario` on every board.
    pub fn play_scenario(&mut self, scenario: u8) -> Result<(), DriverError> {
        for board in 0..self.boards {
            self.ack(Request::PlayScenario { board, scenario })?;
        }
        Ok(())
    }

    /// The software switch bits of every board.
    pub fn switches(&mut self) -> Result<Vec<u8>, DriverError> {
        let mut out = Vec::new();
        for board in 0..self.boards {
            match self.call(&Request::GetSwitches { board })? {
                Reply::Byte(b) => out.push(b),
                other => unreachable!("decode_reply gives a byte, got {other:?}"),
            }
        }
        Ok(out)
    }

    /// Sets the software switch bits of every board.
    pub fn set_switches(&mut self, bits: u8) -> Result<(), DriverError> {
        for board in 0..self.boards {
            self.ack(Request::SetSwitches { board, bits })?;
        }
        Ok(())
    }
}

/// Pseudo-terminals (the simulator) have no modem lines.
/// Is `path` (or what a symlink at `path` points to) a pseudo-terminal?
fn is_pty(path: &str) -> bool {
    std::fs::canonicalize(path).is_ok_and(|p| p.starts_with("/dev/pts/"))
}
