//! The RCB-1 servo board protocol (`docs/rcb1.md` has every command's bytes): every command as a typed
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
/// The slowest servo speed (0 is fastest), as the robot model declares it.
pub use adverb_motion::robot::SLOWEST_SPEED;
/// The highest servo angle in degrees.
pub const MAX_ANGLE: u8 = 180;
/// A position's step: the boards take whole degrees.
pub const DEGREES_PER_STEP: f64 = 1.0;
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
        range: String,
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

/// `value` within 0..=`max`.
fn check(field: &'static str, value: u8, max: u8) -> Result<(), ProtocolError> {
    if value > max {
        return Err(ProtocolError::OutOfRange {
            field,
            value: value.into(),
            range: format!("0..={max}"),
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
                range: "0..=180 or a special code 0xDD..=0xE2".into(),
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
                range: "-20..=19".into(),
            });
        }
    }
    Ok(())
}

/// A value as it travels on the line: how many bytes it takes, and both directions.
trait Wire: Sized {
    /// Bytes on the line.
    const LEN: usize;
    fn put(&self, out: &mut Vec<u8>);
    /// Reads the value from exactly [`Wire::LEN`] bytes.
    fn take(bytes: &[u8]) -> Result<Self, ProtocolError>;
}

impl Wire for u8 {
    const LEN: usize = 1;
    fn put(&self, out: &mut Vec<u8>) {
        out.push(*self);
    }
    fn take(bytes: &[u8]) -> Result<Self, ProtocolError> {
        Ok(bytes[0])
    }
}

impl<const N: usize> Wire for [u8; N] {
    const LEN: usize = N;
    fn put(&self, out: &mut Vec<u8>) {
        out.extend(self);
    }
    fn take(bytes: &[u8]) -> Result<Self, ProtocolError> {
        Ok(bytes.try_into().expect("take gets exactly LEN bytes"))
    }
}

/// Trims travel as value + 20 (0..=39).
impl Wire for Trims {
    const LEN: usize = CHANNELS;
    fn put(&self, out: &mut Vec<u8>) {
        out.extend(self.map(|t| (t + 20) as u8));
    }
    fn take(bytes: &[u8]) -> Result<Self, ProtocolError> {
        if let Some(&t) = bytes.iter().find(|&&t| t > 39) {
            return Err(ProtocolError::OutOfRange {
                field: "trim (on the wire)",
                value: t.into(),
                range: "0..=39".into(),
            });
        }
        let wire: Positions = bytes.try_into().expect("take gets exactly LEN bytes");
        Ok(wire.map(|b| b as i8 - 20))
    }
}

/// The shape of a command's reply.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Answer {
    /// `board ACK`.
    Ack,
    /// `id checksum` (to `GetBoardId`: the answering board names itself).
    BoardId,
    /// `board data×12 checksum`.
    Positions,
    /// `board speed data×12 checksum`.
    MotionPosition,
    /// `board data checksum`.
    Byte,
    /// `board data×3 checksum`.
    RemoteKey,
    /// `board trim×12 checksum` (trims + 20).
    Trims,
}

impl Answer {
    /// The reply's wire length, checksum included.
    const fn len(self) -> usize {
        match self {
            Answer::Ack | Answer::BoardId => 2,
            Answer::Byte => 3,
            Answer::RemoteKey => 5,
            Answer::Positions | Answer::Trims => 2 + CHANNELS,
            Answer::MotionPosition => 3 + CHANNELS,
        }
    }
}

/// The one table of the protocol: each command's variant, code byte, fixed bytes after the code,
/// fields in wire order with their types, its name in messages, the board that answers, and the
/// shape of its reply.
/// Request and reply lengths, encoding and decoding all follow from it, so a command added here
/// cannot get a length that disagrees with its fields.
macro_rules! commands {
    ($(
        $(#[doc = $doc:literal])*
        $name:ident = $code:literal $([$($fixed:literal),*])? $({ $($field:ident: $ty:ty),* })?
            named $label:literal, board $board:expr, answer $answer:ident;
    )*) => {
        /// One command to a board. `board` is the target board's ID (0: upper body, 1: legs on a
        /// KHR-1).
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Request {
            $($(#[doc = $doc])* $name $({ $($field: $ty),* })?,)*
        }

        /// The wire length (checksum included) of a command that starts with `code`, or `None`
        /// if no command starts with that byte.
        pub fn request_len(code: u8) -> Option<usize> {
            match code {
                $($code => Some(1 $($(+ { let _ = $fixed; 1 })*)? $($(+ <$ty as Wire>::LEN)*)? + 1),)*
                _ => None,
            }
        }

        impl Request {
            /// The command byte.
            pub fn code(&self) -> u8 {
                match self {
                    $(Request::$name { .. } => $code,)*
                }
            }

            /// A readable name, with the code bytes, for errors (`set-positions (FD)`).
            pub fn name(&self) -> &'static str {
                match self {
                    $(Request::$name { .. } => $label,)*
                }
            }

            /// The board that answers: the addressed board, or the first board on the line (ID
            /// 0) for the two ID commands, which carry no address.
            #[allow(unused_variables)]
            pub fn board(&self) -> u8 {
                match *self {
                    $(Request::$name { $($($field),*)? } => $board,)*
                }
            }

            fn answer(&self) -> Answer {
                match self {
                    $(Request::$name { .. } => Answer::$answer,)*
                }
            }

            /// The bytes after the code, before the checksum.
            fn put_body(&self, out: &mut Vec<u8>) {
                match self {
                    $(Request::$name { $($($field),*)? } => {
                        $($(out.push($fixed);)*)?
                        $($(Wire::put($field, out);)*)?
                    })*
                }
            }

            /// Reads the bytes after the code (checksum excluded) of a command with this code.
            #[allow(unused_assignments, unused_mut, unused_variables)]
            fn take_body(code: u8, body: &[u8]) -> Result<Request, ProtocolError> {
                match code {
                    $($code => {
                        let mut at = 0;
                        $($(
                            if body[at] != $fixed {
                                return Err(ProtocolError::UnknownCommand(code));
                            }
                            at += 1;
                        )*)?
                        $($(
                            let $field = <$ty as Wire>::take(&body[at..at + <$ty as Wire>::LEN])?;
                            at += <$ty as Wire>::LEN;
                        )*)?
                        Ok(Request::$name { $($($field),*)? })
                    })*
                    _ => Err(ProtocolError::UnknownCommand(code)),
                }
            }
        }
    };
}

commands! {
    /// `FF 5A`: give the first board on the line a new ID.
    SetBoardId = 0xFF [0x5A] { id: u8 }
        named "set-board-id (FF 5A)", board id, answer Ack;
    /// `FE`: ask the first board on the line for its ID.
    GetBoardId = 0xFE
        named "get-board-id (FE)", board 0, answer BoardId;
    /// `FD`: move the servos now, at `speed` (0 fastest ..= 7 slowest).
    SetPositions = 0xFD { board: u8, speed: u8, positions: Positions }
        named "set-positions (FD)", board board, answer Ack;
    /// `FC`: read the current positions.
    GetPositions = 0xFC { board: u8 }
        named "get-positions (FC)", board board, answer Positions;
    /// `FB`: make the current position the home position.
    SetHomeFromCurrent = 0xFB { board: u8 }
        named "set-home (FB)", board board, answer Ack;
    /// `FA`: read the home position.
    GetHome = 0xFA { board: u8 }
        named "get-home (FA)", board board, answer Positions;
    /// `F9`: write keyframe `position` of stored `motion`.
    WriteMotionPosition = 0xF9 { board: u8, motion: u8, position: u8, speed: u8, positions: Positions }
        named "write-motion-position (F9)", board board, answer Ack;
    /// `F8`: read keyframe `position` of stored `motion`.
    ReadMotionPosition = 0xF8 { board: u8, motion: u8, position: u8 }
        named "read-motion-position (F8)", board board, answer MotionPosition;
    /// `F7`: set how many keyframes stored `motion` has.
    SetMotionCount = 0xF7 { board: u8, motion: u8, count: u8 }
        named "set-motion-count (F7)", board board, answer Ack;
    /// `F6`: read how many keyframes stored `motion` has.
    GetMotionCount = 0xF6 { board: u8, motion: u8 }
        named "get-motion-count (F6)", board board, answer Byte;
    /// `F5`: set entry `index` of `scenario` to a stored motion.
    SetScenarioEntry = 0xF5 { board: u8, scenario: u8, index: u8, motion: u8 }
        named "set-scenario-entry (F5)", board board, answer Ack;
    /// `F4`: read entry `index` of `scenario`.
    GetScenarioEntry = 0xF4 { board: u8, scenario: u8, index: u8 }
        named "get-scenario-entry (F4)", board board, answer Byte;
    /// `F3`: set how many entries `scenario` has.
    SetScenarioCount = 0xF3 { board: u8, scenario: u8, count: u8 }
        named "set-scenario-count (F3)", board board, answer Ack;
    /// `F2`: read how many entries `scenario` has.
    GetScenarioCount = 0xF2 { board: u8, scenario: u8 }
        named "get-scenario-count (F2)", board board, answer Byte;
    /// `F1`: set the software switch bits ([`SWITCH_SLEEP`], [`SWITCH_MOTION`]).
    SetSwitches = 0xF1 { board: u8, bits: u8 }
        named "set-switches (F1)", board board, answer Ack;
    /// `F0`: read the software switch bits.
    GetSwitches = 0xF0 { board: u8 }
        named "get-switches (F0)", board board, answer Byte;
    /// `EF`: play a stored motion.
    PlayMotion = 0xEF { board: u8, motion: u8 }
        named "play-motion (EF)", board board, answer Ack;
    /// `EE`: play a stored scenario.
    PlayScenario = 0xEE { board: u8, scenario: u8 }
        named "play-scenario (EE)", board board, answer Ack;
    /// `ED`: set the remote-control entry of `key` (three bytes, passed through).
    SetRemoteKey = 0xED { board: u8, key: u8, entry: [u8; 3] }
        named "set-remote-key (ED)", board board, answer Ack;
    /// `EC`: read the remote-control entry of `key`.
    GetRemoteKey = 0xEC { board: u8, key: u8 }
        named "get-remote-key (EC)", board board, answer RemoteKey;
    /// `E9`: set the servo trims.
    SetTrims = 0xE9 { board: u8, trims: Trims }
        named "set-trims (E9)", board board, answer Ack;
    /// `E8`: read the servo trims.
    GetTrims = 0xE8 { board: u8 }
        named "get-trims (E8)", board board, answer Trims;
}

impl Request {
    /// The wire length of this command's reply.
    pub fn reply_len(&self) -> usize {
        self.answer().len()
    }

    /// Checks every value against the RCB-1's ranges.
    pub fn validate(&self) -> Result<(), ProtocolError> {
        use Request::*;
        let motion = |m| check("motion", m, MOTIONS - 1);
        let scenario = |s| check("scenario", s, SCENARIOS - 1);
        let speed = |s| check("speed", s, SLOWEST_SPEED);
        let position_index = |p| check("position index", p, POSITIONS - 1);
        let scenario_index = |i| check("scenario index", i, SCENARIO_ENTRIES - 1);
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
                position_index(position)?;
                speed(s)?;
                check_positions(positions)
            }
            ReadMotionPosition {
                motion: m,
                position,
                ..
            } => {
                motion(m)?;
                position_index(position)
            }
            SetMotionCount {
                motion: m, count, ..
            } => {
                motion(m)?;
                check("position count", count, POSITIONS)
            }
            GetMotionCount { motion: m, .. } | PlayMotion { motion: m, .. } => motion(m),
            SetScenarioEntry {
                scenario: s,
                index,
                motion: m,
                ..
            } => {
                scenario(s)?;
                scenario_index(index)?;
                motion(m)
            }
            GetScenarioEntry {
                scenario: s, index, ..
            } => {
                scenario(s)?;
                scenario_index(index)
            }
            SetScenarioCount {
                scenario: s, count, ..
            } => {
                scenario(s)?;
                check("scenario count", count, SCENARIO_ENTRIES)
            }
            GetScenarioCount { scenario: s, .. } | PlayScenario { scenario: s, .. } => scenario(s),
            SetSwitches { bits, .. } => check("switch bits", bits, 0x03),
            SetTrims { ref trims, .. } => check_trims(trims),
            // Commands whose every value is valid.
            SetBoardId { .. }
            | GetBoardId
            | GetPositions { .. }
            | SetHomeFromCurrent { .. }
            | GetHome { .. }
            | GetSwitches { .. }
            | SetRemoteKey { .. }
            | GetRemoteKey { .. }
            | GetTrims { .. } => Ok(()),
        }
    }

    /// The command's bytes, checksum included. Refuses values the board cannot take.
    pub fn encode(&self) -> Result<Vec<u8>, ProtocolError> {
        self.validate()?;
        let mut out = vec![self.code()];
        self.put_body(&mut out);
        out.push(checksum(&out));
        debug_assert_eq!(Some(out.len()), request_len(out[0]));
        Ok(out)
    }

    /// Parses one whole command (checksum included), as a board does. Values outside the
    /// RCB-1's ranges are errors, so a board never acts on them.
    pub fn decode(bytes: &[u8]) -> Result<Request, ProtocolError> {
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
        let request = Request::take_body(code, &body[1..])?;
        request.validate()?;
        Ok(request)
    }

    /// The bytes a board sends as `reply` to this command (what the simulator writes).
    ///
    /// # Panics
    /// If `reply` is not a kind of reply this command has: that is a bug in the caller.
    pub fn encode_reply(&self, reply: &Reply) -> Vec<u8> {
        let mut out = vec![self.board()];
        match (self.answer(), *reply) {
            (Answer::Ack, Reply::Ack) => {
                out.push(ACK);
                return out;
            }
            (Answer::BoardId, Reply::BoardId(id)) => out[0] = id,
            (Answer::Positions, Reply::Positions(p)) => p.put(&mut out),
            (Answer::MotionPosition, Reply::MotionPosition { speed, positions }) => {
                out.push(speed);
                positions.put(&mut out);
            }
            (Answer::Byte, Reply::Byte(v)) => out.push(v),
            (Answer::RemoteKey, Reply::RemoteKey(e)) => e.put(&mut out),
            (Answer::Trims, Reply::Trims(t)) => t.put(&mut out),
            (_, reply) => panic!("{reply:?} is not a reply to {self:?}"),
        }
        out.push(checksum(&out));
        out
    }

    /// Parses this command's reply as the host receives it.
    pub fn decode_reply(&self, bytes: &[u8]) -> Result<Reply, ProtocolError> {
        let answer = self.answer();
        length(bytes, answer.len())?;
        if answer == Answer::BoardId {
            let want = checksum(&bytes[..1]);
            if bytes[1] != want {
                return Err(ProtocolError::Checksum {
                    expected: want,
                    got: bytes[1],
                });
            }
            return Ok(Reply::BoardId(bytes[0]));
        }
        let board = self.board();
        if bytes[0] != board {
            return Err(ProtocolError::WrongBoard {
                expected: board,
                got: bytes[0],
            });
        }
        if answer == Answer::Ack {
            return match bytes[1] {
                ACK => Ok(Reply::Ack),
                other => Err(ProtocolError::NotAck(other)),
            };
        }
        let (body, chk) = bytes.split_at(answer.len() - 1);
        let want = checksum(body);
        if chk[0] != want {
            return Err(ProtocolError::Checksum {
                expected: want,
                got: chk[0],
            });
        }
        let d = &body[1..];
        Ok(match answer {
            Answer::Positions => Reply::Positions(Wire::take(d)?),
            Answer::Trims => Reply::Trims(Wire::take(d)?),
            Answer::MotionPosition => Reply::MotionPosition {
                speed: d[0],
                positions: Wire::take(&d[1..])?,
            },
            Answer::RemoteKey => Reply::RemoteKey(Wire::take(d)?),
            Answer::Byte => Reply::Byte(d[0]),
            Answer::Ack | Answer::BoardId => unreachable!("answered above"),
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

    fn twelve(bytes: &[u8]) -> Positions {
        bytes[..CHANNELS].try_into().unwrap()
    }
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
