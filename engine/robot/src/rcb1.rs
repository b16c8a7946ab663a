//! The RCB-1 servo board protocol (see `../shared/RCB1.md`): every command as a typed
//! [`Request`] with its typed [`Reply`], and both directions of the wire format.
//!
//! A command on the wire is its bytes followed by a 7-bit checksum (the sum of all preceding bytes
//! `& 0x7F`). A reply is either `board ACK`, or `board data… checksum`. The host encodes requests
//! and decodes replies ([`Request::encode`], [`Request::decode_reply`]); the simulator does the
//! opposite ([`Request::decode`], [`Request::encode_reply`]). Values are range-checked on encode,
//! so a position the servo cannot take is never put on the line.

/// The acknowledge byte a board sends after a command that returns no data.
pub const ACK: u8 = 0x06;
/// Servo channels per board.
pub const CHANNELS: usize = 12;
/// Motions a board can store.
pub const MOTIONS: u8 = 40;
/// Positions (keyframes) per stored motion.
pub const POSITIONS: u8 = 100;
/// Scenario banks per board.
pub const SCENARIOS: u8 = 4;
/// Motion indices per scenario.
pub const SCENARIO_ENTRIES: u8 = 200;
/// The slowest servo speed (0 is fastest).
pub const SLOWEST_SPEED: u8 = 7;
/// The highest servo angle in degrees.
pub const MAX_ANGLE: u8 = 180;
/// The red-version servos' special position codes (free, position 1/2/3, low, high).
pub const SPECIAL_POSITIONS: std::ops::RangeInclusive<u8> = 0xDD..=0xE2;
/// Servo trims are −20..=19 degrees, sent as value + 20.
pub const TRIM_RANGE: std::ops::RangeInclusive<i8> = -20..=19;
/// Software switch bit: the board sleeps.
pub const SWITCH_SLEEP: u8 = 0x01;
/// Software switch bit: stored motions are enabled.
pub const SWITCH_MOTION: u8 = 0x02;

/// The 7-bit checksum of a command or reply: the sum of its bytes, `& 0x7F`.
pub fn checksum(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0u8, |s, &b| s.wrapping_add(b)) & 0x7F
}

/// Twelve servo positions (degrees 0..=180, or a special code) of one board.
pub type Positions = [u8; CHANNELS];
/// Twelve servo trims of one board, degrees.
pub type Trims = [i8; CHANNELS];

/// One command to a board. `board` is the target board's ID (0: upper body, 1: legs on a KHR-1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Request {
    /// `FF 5A`: give the first board on the line a new ID.
    SetBoardId { id: u8 },
    /// `FE`: ask the first board on the line for its ID.
    GetBoardId,
    /// `FD`: move the servos now, at `speed` (0 fastest ..= 7 slowest).
    SetPositions {
        board: u8,
        speed: u8,
        positions: Positions,
    },
    /// `FC`: read the current positions.
    GetPositions { board: u8 },
    /// `FB`: make the current position the home position.
    SetHomeFromCurrent { board: u8 },
    /// `FA`: read the home position.
    GetHome { board: u8 },
    /// `F9`: write keyframe `position` of stored `motion`.
    WriteMotionPosition {
        board: u8,
        motion: u8,
        position: u8,
        speed: u8,
        positions: Positions,
    },
    /// `F8`: read keyframe `position` of stored `motion`.
    ReadMotionPosition { board: u8, motion: u8, position: u8 },
    /// `F7`: set how many keyframes stored `motion` has.
    SetMotionCount { board: u8, motion: u8, count: u8 },
    /// `F6`: read how many keyframes stored `motion` has.
    GetMotionCount { board: u8, motion: u8 },
    /// `F5`: set entry `index` of `scenario` to a stored motion.
    SetScenarioEntry {
        board: u8,
        scenario: u8,
        index: u8,
        motion: u8,
    },
    /// `F4`: read entry `index` of `scenario`.
    GetScenarioEntry { board: u8, scenario: u8, index: u8 },
    /// `F3`: set how many entries `scenario` has.
    SetScenarioCount { board: u8, scenario: u8, count: u8 },
    /// `F2`: read how many entries `scenario` has.
    GetScenarioCount { board: u8, scenario: u8 },
    /// `F1`: set the software switch bits ([`SWITCH_SLEEP`], [`SWITCH_MOTION`]).
    SetSwitches { board: u8, bits: u8 },
    /// `F0`: read the software switch bits.
    GetSwitches { board: u8 },
    /// `EF`: play a stored motion.
    PlayMotion { board: u8, motion: u8 },
    /// `EE`: play a stored scenario.
    PlayScenario { board: u8, scenario: u8 },
    /// `ED`: set the remote-control entry of `key` (three bytes, passed through).
    SetRemoteKey { board: u8, key: u8, entry: [u8; 3] },
    /// `EC`: read the remote-control entry of `key`.
    GetRemoteKey { board: u8, key: u8 },
    /// `E9`: set the servo trims.
    SetTrims { board: u8, trims: Trims },
    /// `E8`: read the servo trims.
    GetTrims { board: u8 },
}

/// What a board answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reply {
    /// `board ACK`: done.
    Ack,
    /// The board's ID (to [`Request::GetBoardId`]).
    BoardId(u8),
    /// Twelve positions (current or home).
    Positions(Positions),
    /// A stored keyframe.
    MotionPosition { speed: u8, positions: Positions },
    /// A count, a scenario entry or the switch bits: one data byte.
    Byte(u8),
    /// A remote-control entry.
    RemoteKey([u8; 3]),
    /// Twelve trims.
    Trims(Trims),
}

/// What is wrong with bytes on the line or a value to be sent.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    /// A value outside what the RCB-1 accepts; nothing was encoded.
    #[error("{field} = {value} is outside {range}")]
    OutOfRange {
        field: &'static str,
        value: i32,
        range: &'static str,
    },
    /// A reply shorter than the command's reply.
    #[error("short reply: {got} of {expected} bytes")]
    Short { expected: usize, got: usize },
    /// A reply longer than the command's reply.
    #[error("long reply: {got} bytes, expected {expected}")]
    Long { expected: usize, got: usize },
    /// The checksum byte does not match the bytes before it.
    #[error("bad checksum: got {got:#04x}, expected {expected:#04x}")]
    Checksum { expected: u8, got: u8 },
    /// The reply came from (or names) another board.
    #[error("reply from board {got}, expected board {expected}")]
    WrongBoard { expected: u8, got: u8 },
    /// A two-byte reply whose second byte is not ACK.
    #[error("expected ACK (0x06), got {0:#04x}")]
    NotAck(u8),
    /// A command byte this protocol does not have.
    #[error("unknown command byte {0:#04x}")]
    UnknownCommand(u8),
}

fn check(
    field: &'static str,
    value: u8,
    max: u8,
    range: &'static str,
) -> Result<(), ProtocolError> {
    if value > max {
        return Err(ProtocolError::OutOfRange {
            field,
            value: value.into(),
            range,
        });
    }
    Ok(())
}

fn check_positions(positions: &Positions) -> Result<(), ProtocolError> {
    for &p in positions {
        if p > MAX_ANGLE && !SPECIAL_POSITIONS.contains(&p) {
            return Err(ProtocolError::OutOfRange {
                field: "position",
                value: p.into(),
                range: "0..=180 or a special code 0xDD..=0xE2",
            });
        }
    }
    Ok(())
}

fn check_trims(trims: &Trims) -> Result<(), ProtocolError> {
    for &t in trims {
        if !TRIM_RANGE.contains(&t) {
            return Err(ProtocolError::OutOfRange {
                field: "trim",
                value: t.into(),
                range: "-20..=19",
            });
        }
    }
    Ok(())
}

fn twelve(bytes: &[u8]) -> Positions {
    let mut out = [0; CHANNELS];
    out.copy_from_slice(&bytes[..CHANNELS]);
    out
}

fn trims_from_wire(bytes: &[u8]) -> Trims {
    twelve(bytes).map(|b| b as i8 - 20)
}

/// The wire length (checksum included) of a command that starts with `code`, or `None` if no
/// command starts with that byte.
pub fn request_len(code: u8) -> Option<usize> {
    Some(match code {
        0xFF => 4,
        0xFE => 2,
        0xFD => 16,
        0xFC | 0xFB | 0xFA | 0xF0 | 0xE8 => 3,
        0xF9 => 18,
        0xF8 | 0xF7 | 0xF4 | 0xF3 => 5,
        0xF6 | 0xF2 | 0xF1 | 0xEF | 0xEE | 0xEC => 4,
        0xF5 => 6,
        0xED => 7,
        0xE9 => 15,
        _ => return None,
    })
}

impl Request {
    /// The command byte.
    pub fn code(&self) -> u8 {
        use Request::*;
        match self {
            SetBoardId { .. } => 0xFF,
            GetBoardId => 0xFE,
            SetPositions { .. } => 0xFD,
            GetPositions { .. } => 0xFC,
            SetHomeFromCurrent { .. } => 0xFB,
            GetHome { .. } => 0xFA,
            WriteMotionPosition { .. } => 0xF9,
            ReadMotionPosition { .. } => 0xF8,
            SetMotionCount { .. } => 0xF7,
            GetMotionCount { .. } => 0xF6,
            SetScenarioEntry { .. } => 0xF5,
            GetScenarioEntry { .. } => 0xF4,
            SetScenarioCount { .. } => 0xF3,
            GetScenarioCount { .. } => 0xF2,
            SetSwitches { .. } => 0xF1,
            GetSwitches { .. } => 0xF0,
            PlayMotion { .. } => 0xEF,
            PlayScenario { .. } => 0xEE,
            SetRemoteKey { .. } => 0xED,
            GetRemoteKey { .. } => 0xEC,
            SetTrims { .. } => 0xE9,
            GetTrims { .. } => 0xE8,
        }
    }

    /// The board that answers: the addressed board, or the first board on the line (ID 0) for
    /// the two ID commands, which carry no address.
    pub fn board(&self) -> u8 {
        use Request::*;
        match *self {
            SetBoardId { id } => id,
            GetBoardId => 0,
            SetPositions { board, .. }
            | GetPositions { board }
            | SetHomeFromCurrent { board }
            | GetHome { board }
            | WriteMotionPosition { board, .. }
            | ReadMotionPosition { board, .. }
            | SetMotionCount { board, .. }
            | GetMotionCount { board, .. }
            | SetScenarioEntry { board, .. }
            | GetScenarioEntry { board, .. }
            | SetScenarioCount { board, .. }
            | GetScenarioCount { board, .. }
            | SetSwitches { board, .. }
            | GetSwitches { board }
            | PlayMotion { board, .. }
            | PlayScenario { board, .. }
            | SetRemoteKey { board, .. }
            | GetRemoteKey { board, .. }
            | SetTrims { board, .. }
            | GetTrims { board } => board,
        }
    }

    /// The wire length of this command's reply.
    pub fn reply_len(&self) -> usize {
        use Request::*;
        match self {
            GetPositions { .. } | GetHome { .. } | GetTrims { .. } => 14,
            ReadMotionPosition { .. } => 15,
            GetMotionCount { .. }
            | GetScenarioEntry { .. }
            | GetScenarioCount { .. }
            | GetSwitches { .. } => 3,
            GetRemoteKey { .. } => 5,
            _ => 2,
        }
    }

    /// Checks every value against the RCB-1's ranges.
    pub fn validate(&self) -> Result<(), ProtocolError> {
        use Request::*;
        let motion = |m| check("motion", m, MOTIONS - 1, "0..=39");
        let scenario = |s| check("scenario", s, SCENARIOS - 1, "0..=3");
        let speed = |s| check("speed", s, SLOWEST_SPEED, "0..=7");
        match *self {
            SetPositions {
                speed: s,
                ref positions,
                ..
            } => {
                speed(s)?;
                check_positions(positions)
            }
            WriteMotionPosition {
                motion: m,
                position,
                speed: s,
                ref positions,
                ..
            } => {
                motion(m)?;
                check("position index", position, POSITIONS - 1, "0..=99")?;
                speed(s)?;
                check_positions(positions)
            }
            ReadMotionPosition {
                motion: m,
                position,
                ..
            } => {
                motion(m)?;
                check("position index", position, POSITIONS - 1, "0..=99")
            }
            SetMotionCount {
                motion: m, count, ..
            } => {
                motion(m)?;
                check("position count", count, POSITIONS, "0..=100")
            }
            GetMotionCount { motion: m, .. } | PlayMotion { motion: m, .. } => motion(m),
            SetScenarioEntry {
                scenario: s,
                index,
                motion: m,
                ..
            } => {
                scenario(s)?;
                check("scenario index", index, SCENARIO_ENTRIES - 1, "0..=199")?;
                motion(m)
            }
            GetScenarioEntry {
                scenario: s, index, ..
            } => {
                scenario(s)?;
                check("scenario index", index, SCENARIO_ENTRIES - 1, "0..=199")
            }
            SetScenarioCount {
                scenario: s, count, ..
            } => {
                scenario(s)?;
                check("scenario count", count, SCENARIO_ENTRIES, "0..=200")
            }
            GetScenarioCount { scenario: s, .. } | PlayScenario { scenario: s, .. } => scenario(s),
            SetSwitches { bits, .. } => check("switch bits", bits, 0x03, "0..=3"),
            SetTrims { ref trims, .. } => check_trims(trims),
            _ => Ok(()),
        }
    }

    /// The command's bytes, checksum included. Refuses values the board cannot take.
    pub fn encode(&self) -> Result<Vec<u8>, ProtocolError> {
        use Request::*;
        self.validate()?;
        let mut out = vec![self.code()];
        match *self {
            SetBoardId { id } => out.extend([0x5A, id]),
            GetBoardId => {}
            SetPositions {
                board,
                speed,
                positions,
            } => {
                out.extend([board, speed]);
                out.extend(positions);
            }
            GetPositions { board }
            | SetHomeFromCurrent { board }
            | GetHome { board }
            | GetSwitches { board }
            | GetTrims { board } => out.push(board),
            WriteMotionPosition {
                board,
                motion,
                position,
                speed,
                positions,
            } => {
                out.extend([board, motion, position, speed]);
                out.extend(positions);
            }
            ReadMotionPosition {
                board,
                motion,
                position,
            } => out.extend([board, motion, position]),
            SetMotionCount {
                board,
                motion,
                count,
            } => out.extend([board, motion, count]),
            GetMotionCount { board, motion } | PlayMotion { board, motion } => {
                out.extend([board, motion])
            }
            SetScenarioEntry {
                board,
                scenario,
                index,
                motion,
            } => out.extend([board, scenario, index, motion]),
            GetScenarioEntry {
                board,
                scenario,
                index,
            } => out.extend([board, scenario, index]),
            SetScenarioCount {
                board,
                scenario,
                count,
            } => out.extend([board, scenario, count]),
            GetScenarioCount { board, scenario } | PlayScenario { board, scenario } => {
                out.extend([board, scenario])
            }
            SetSwitches { board, bits } => out.extend([board, bits]),
            SetRemoteKey { board, key, entry } => {
                out.extend([board, key]);
                out.extend(entry);
            }
            GetRemoteKey { board, key } => out.extend([board, key]),
            SetTrims { board, trims } => {
                out.push(board);
                out.extend(trims.map(|t| (t + 20) as u8));
            }
        }
        out.push(checksum(&out));
        debug_assert_eq!(Some(out.len()), request_len(out[0]));
        Ok(out)
    }

    /// Parses one whole command (checksum included), as a board does. Values outside the
    /// RCB-1's ranges are errors, so a board never acts on them.
    pub fn decode(bytes: &[u8]) -> Result<Request, ProtocolError> {
        use Request::*;
        let Some(&code) = bytes.first() else {
            return Err(ProtocolError::Short {
                expected: 1,
                got: 0,
            });
        };
        let expected = request_len(code).ok_or(ProtocolError::UnknownCommand(code))?;
        length(bytes, expected)?;
        let (body, chk) = bytes.split_at(expected - 1);
        let want = checksum(body);
        if chk[0] != want {
            return Err(ProtocolError::Checksum {
                expected: want,
                got: chk[0],
            });
        }
        let b = &body[1..];
        let request = match code {
            0xFF if b[0] != 0x5A => return Err(ProtocolError::UnknownCommand(code)),
            0xFF => SetBoardId { id: b[1] },
            0xFE => GetBoardId,
            0xFD => SetPositions {
                board: b[0],
                speed: b[1],
                positions: twelve(&b[2..]),
            },
            0xFC => GetPositions { board: b[0] },
            0xFB => SetHomeFromCurrent { board: b[0] },
            0xFA => GetHome { board: b[0] },
            0xF9 => WriteMotionPosition {
                board: b[0],
                motion: b[1],
                position: b[2],
                speed: b[3],
                positions: twelve(&b[4..]),
            },
            0xF8 => ReadMotionPosition {
                board: b[0],
                motion: b[1],
                position: b[2],
            },
            0xF7 => SetMotionCount {
                board: b[0],
                motion: b[1],
                count: b[2],
            },
            0xF6 => GetMotionCount {
                board: b[0],
                motion: b[1],
            },
            0xF5 => SetScenarioEntry {
                board: b[0],
                scenario: b[1],
                index: b[2],
                motion: b[3],
            },
            0xF4 => GetScenarioEntry {
                board: b[0],
                scenario: b[1],
                index: b[2],
            },
            0xF3 => SetScenarioCount {
                board: b[0],
                scenario: b[1],
                count: b[2],
            },
            0xF2 => GetScenarioCount {
                board: b[0],
                scenario: b[1],
            },
            0xF1 => SetSwitches {
                board: b[0],
                bits: b[1],
            },
            0xF0 => GetSwitches { board: b[0] },
            0xEF => PlayMotion {
                board: b[0],
                motion: b[1],
            },
            0xEE => PlayScenario {
                board: b[0],
                scenario: b[1],
            },
            0xED => SetRemoteKey {
                board: b[0],
                key: b[1],
                entry: [b[2], b[3], b[4]],
            },
            0xEC => GetRemoteKey {
                board: b[0],
                key: b[1],
            },
            0xE9 => {
                let wire = twelve(&b[1..]);
                if let Some(&t) = wire.iter().find(|&&t| t > 39) {
                    return Err(ProtocolError::OutOfRange {
                        field: "trim (on the wire)",
                        value: t.into(),
                        range: "0..=39",
                    });
                }
                SetTrims {
                    board: b[0],
                    trims: trims_from_wire(&wire),
                }
            }
            0xE8 => GetTrims { board: b[0] },
            _ => unreachable!("request_len knows only these codes"),
        };
        request.validate()?;
        Ok(request)
    }

    /// The bytes a board sends as `reply` to this command (what the simulator writes).
    ///
    /// # Panics
    /// If `reply` is not a kind of reply this command has: that is a bug in the caller.
    pub fn encode_reply(&self, reply: &Reply) -> Vec<u8> {
        let board = self.board();
        let mut out = vec![board];
        match (*reply, self.reply_len()) {
            (Reply::Ack, 2) => {
                out.push(ACK);
                return out;
            }
            (Reply::BoardId(id), 2) => out[0] = id,
            (Reply::Positions(p), 14) => out.extend(p),
            (Reply::MotionPosition { speed, positions }, 15) => {
                out.push(speed);
                out.extend(positions);
            }
            (Reply::Byte(v), 3) => out.push(v),
            (Reply::RemoteKey(e), 5) => out.extend(e),
            (Reply::Trims(t), 14) => out.extend(t.map(|t| (t + 20) as u8)),
            (reply, _) => panic!("{reply:?} is not a reply to {self:?}"),
        }
        out.push(checksum(&out));
        out
    }

    /// Parses this command's reply as the host receives it.
    pub fn decode_reply(&self, bytes: &[u8]) -> Result<Reply, ProtocolError> {
        use Request::*;
        let expected = self.reply_len();
        length(bytes, expected)?;
        let board = self.board();
        if let GetBoardId = self {
            let want = checksum(&bytes[..1]);
            if bytes[1] != want {
                return Err(ProtocolError::Checksum {
                    expected: want,
                    got: bytes[1],
                });
            }
            return Ok(Reply::BoardId(bytes[0]));
        }
        if bytes[0] != board {
            return Err(ProtocolError::WrongBoard {
                expected: board,
                got: bytes[0],
            });
        }
        if expected == 2 {
            return match bytes[1] {
                ACK => Ok(Reply::Ack),
                other => Err(ProtocolError::NotAck(other)),
            };
        }
        let (body, chk) = bytes.split_at(expected - 1);
        let want = checksum(body);
        if chk[0] != want {
            return Err(ProtocolError::Checksum {
                expected: want,
                got: chk[0],
            });
        }
        let d = &body[1..];
        Ok(match self {
            GetPositions { .. } | GetHome { .. } => Reply::Positions(twelve(d)),
            GetTrims { .. } => Reply::Trims(trims_from_wire(d)),
            ReadMotionPosition { .. } => Reply::MotionPosition {
                speed: d[0],
                positions: twelve(&d[1..]),
            },
            GetRemoteKey { .. } => Reply::RemoteKey([d[0], d[1], d[2]]),
            _ => Reply::Byte(d[0]),
        })
    }
}

fn length(bytes: &[u8], expected: usize) -> Result<(), ProtocolError> {
    match bytes.len() {
        n if n < expected => Err(ProtocolError::Short { expected, got: n }),
        n if n > expected => Err(ProtocolError::Long { expected, got: n }),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn worked_examples_from_rcb1_md() {
        assert_eq!(Request::GetBoardId.encode().unwrap(), [0xFE, 0x7E]);
        assert_eq!(
            Request::SetBoardId { id: 2 }.encode().unwrap(),
            [0xFF, 0x5A, 0x02, 0x5B]
        );
        // FD: 15 bytes + checksum; FC: reply of 14.
        let set = Request::SetPositions {
            board: 1,
            speed: 4,
            positions: [90; 12],
        };
        let bytes = set.encode().unwrap();
        assert_eq!(bytes.len(), 16);
        // 0xFD + 1 + 4 + 12 * 90 = 1338 = 0x53A → 0x3A.
        assert_eq!(bytes[15], 0x3A);
        assert_eq!(Request::GetPositions { board: 0 }.reply_len(), 14);
        assert_eq!(set.decode_reply(&[1, ACK]), Ok(Reply::Ack));
    }

    #[test]
    fn reply_errors_are_typed() {
        let get = Request::GetPositions { board: 1 };
        let mut good = vec![1u8];
        good.extend([90; 12]);
        good.push(checksum(&good));
        assert!(matches!(get.decode_reply(&good), Ok(Reply::Positions(p)) if p == [90; 12]));
        assert_eq!(
            get.decode_reply(&good[..5]),
            Err(ProtocolError::Short {
                expected: 14,
                got: 5
            })
        );
        let mut long = good.clone();
        long.push(0);
        assert_eq!(
            get.decode_reply(&long),
            Err(ProtocolError::Long {
                expected: 14,
                got: 15
            })
        );
        let mut bad = good.clone();
        bad[3] ^= 0x10;
        assert!(matches!(
            get.decode_reply(&bad),
            Err(ProtocolError::Checksum { .. })
        ));
        let mut other = good.clone();
        other[0] = 0;
        other[13] = checksum(&other[..13]);
        assert_eq!(
            get.decode_reply(&other),
            Err(ProtocolError::WrongBoard {
                expected: 1,
                got: 0
            })
        );
        assert_eq!(
            Request::PlayMotion {
                board: 0,
                motion: 1
            }
            .decode_reply(&[0, 0x15]),
            Err(ProtocolError::NotAck(0x15))
        );
    }

    #[test]
    fn out_of_range_values_are_refused() {
        let mut positions = [90; 12];
        positions[4] = 181;
        let e = Request::SetPositions {
            board: 0,
            speed: 0,
            positions,
        }
        .encode()
        .unwrap_err();
        assert!(e.to_string().contains("position = 181"), "{e}");
        positions[4] = 0xE0;
        assert!(
            Request::SetPositions {
                board: 0,
                speed: 0,
                positions
            }
            .encode()
            .is_ok()
        );
        assert!(
            Request::SetPositions {
                board: 0,
                speed: 8,
                positions: [0; 12]
            }
            .encode()
            .is_err()
        );
        assert!(
            Request::PlayMotion {
                board: 0,
                motion: 40
            }
            .encode()
            .is_err()
        );
        assert!(
            Request::SetMotionCount {
                board: 0,
                motion: 0,
                count: 101
            }
            .encode()
            .is_err()
        );
        assert!(
            Request::PlayScenario {
                board: 0,
                scenario: 4
            }
            .encode()
            .is_err()
        );
        let mut trims = [0; 12];
        trims[0] = 20;
        assert!(Request::SetTrims { board: 0, trims }.encode().is_err());
        assert_eq!(
            Request::decode(&[0x00, 0x00]),
            Err(ProtocolError::UnknownCommand(0))
        );
    }

    fn positions() -> impl Strategy<Value = Positions> {
        prop::array::uniform12(prop_oneof![0u8..=180, SPECIAL_POSITIONS])
    }

    fn request() -> impl Strategy<Value = Request> {
        use Request::*;
        let b = any::<u8>();
        prop_oneof![
            any::<u8>().prop_map(|id| SetBoardId { id }),
            Just(GetBoardId),
            (b, 0u8..=7, positions()).prop_map(|(board, speed, positions)| SetPositions {
                board,
                speed,
                positions
            }),
            b.prop_map(|board| GetPositions { board }),
            b.prop_map(|board| SetHomeFromCurrent { board }),
            b.prop_map(|board| GetHome { board }),
            (b, 0u8..40, 0u8..100, 0u8..=7, positions()).prop_map(
                |(board, motion, position, speed, positions)| WriteMotionPosition {
                    board,
                    motion,
                    position,
                    speed,
                    positions
                }
            ),
            (b, 0u8..40, 0u8..100).prop_map(|(board, motion, position)| {
                ReadMotionPosition {
                    board,
                    motion,
                    position,
                }
            }),
            (b, 0u8..40, 0u8..=100).prop_map(|(board, motion, count)| SetMotionCount {
                board,
                motion,
                count
            }),
            (b, 0u8..40).prop_map(|(board, motion)| GetMotionCount { board, motion }),
            (b, 0u8..4, 0u8..200, 0u8..40).prop_map(|(board, scenario, index, motion)| {
                SetScenarioEntry {
                    board,
                    scenario,
                    index,
                    motion,
                }
            }),
            (b, 0u8..4, 0u8..200).prop_map(|(board, scenario, index)| GetScenarioEntry {
                board,
                scenario,
                index
            }),
            (b, 0u8..4, 0u8..=200).prop_map(|(board, scenario, count)| SetScenarioCount {
                board,
                scenario,
                count
            }),
            (b, 0u8..4).prop_map(|(board, scenario)| GetScenarioCount { board, scenario }),
            (b, 0u8..=3).prop_map(|(board, bits)| SetSwitches { board, bits }),
            b.prop_map(|board| GetSwitches { board }),
            (b, 0u8..40).prop_map(|(board, motion)| PlayMotion { board, motion }),
            (b, 0u8..4).prop_map(|(board, scenario)| PlayScenario { board, scenario }),
            (b, any::<u8>(), any::<[u8; 3]>()).prop_map(|(board, key, entry)| SetRemoteKey {
                board,
                key,
                entry
            }),
            (b, any::<u8>()).prop_map(|(board, key)| GetRemoteKey { board, key }),
            (b, prop::array::uniform12(-20i8..=19))
                .prop_map(|(board, trims)| SetTrims { board, trims }),
            b.prop_map(|board| GetTrims { board }),
        ]
    }

    /// A reply of the right kind for `request`, from arbitrary data.
    fn reply_for(request: &Request, data: &[u8; 16]) -> Reply {
        use Request::*;
        match request {
            GetBoardId => Reply::BoardId(data[0] & 0x7F),
            GetPositions { .. } | GetHome { .. } => Reply::Positions(twelve(data)),
            ReadMotionPosition { .. } => Reply::MotionPosition {
                speed: data[0] & 7,
                positions: twelve(&data[1..]),
            },
            GetMotionCount { .. }
            | GetScenarioEntry { .. }
            | GetScenarioCount { .. }
            | GetSwitches { .. } => Reply::Byte(data[0]),
            GetRemoteKey { .. } => Reply::RemoteKey([data[0], data[1], data[2]]),
            GetTrims { .. } => Reply::Trims(twelve(data).map(|b| (b % 40) as i8 - 20)),
            _ => Reply::Ack,
        }
    }

    proptest! {
        #[test]
        fn requests_round_trip(request in request()) {
            let bytes = request.encode().unwrap();
            prop_assert_eq!(Some(bytes.len()), request_len(bytes[0]));
            prop_assert_eq!(Request::decode(&bytes), Ok(request));
        }

        #[test]
        fn replies_round_trip(request in request(), data in any::<[u8; 16]>()) {
            let reply = reply_for(&request, &data);
            let bytes = request.encode_reply(&reply);
            prop_assert_eq!(bytes.len(), request.reply_len());
            prop_assert_eq!(request.decode_reply(&bytes), Ok(reply));
        }

        #[test]
        fn a_flipped_low_bit_is_always_caught(
            request in request(), at in 0usize..18, bit in 0u8..7,
        ) {
            // The checksum is 7 bits: a flip of bit 0..6 of any one byte changes the sum mod 128.
            let mut bytes = request.encode().unwrap();
            let at = at % bytes.len();
            bytes[at] ^= 1 << bit;
            prop_assert!(Request::decode(&bytes).is_err());
        }

        #[test]
        fn garbage_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..24)) {
            let _ = Request::decode(&bytes);
            let _ = Request::GetPositions { board: 0 }.decode_reply(&bytes);
        }
    }
}
