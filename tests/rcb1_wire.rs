//! Every RCB-1 command's bytes against frames computed by hand from docs/rcb1.md, with a decoder
//! of this test's own: the simulator shares the crate's codec, so a wrong checksum or field
//! order in `rcb1.rs` would pass every test that only has the two talk to each other.
//!
//! Checksums by hand: the low seven bits of the sum of the bytes before it (docs/rcb1.md). Board
//! 0's factory home `05 00 5A 00 00 5A AF B4 5A 00 00 00` sums to 630 (0x276), board 1's
//! `58 73 73 5A 5C 00 5C 41 41 5A 58 00` to 900 (0x384).

use std::io::{Read, Write};
use std::time::Duration;

use adverb_robot::driver::{Driver, DriverOptions};
use adverb_robot::rcb1::{Reply, Request};
use adverb_robot::sim::{Faults, SimConfig, Simulator};
use serialport::{SerialPort, TTYPort};

const HOME0: [u8; 12] = [5, 0, 90, 0, 0, 90, 175, 180, 90, 0, 0, 0];
const HOME1: [u8; 12] = [88, 115, 115, 90, 92, 0, 92, 65, 65, 90, 88, 0];

fn bytes(hex: &str) -> Vec<u8> {
    hex.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap())
        .collect()
}

/// The length of a command by its first byte, checksum included (docs/rcb1.md's table).
fn command_len(code: u8) -> usize {
    match code {
        0xFE => 2,
        0xFC | 0xFB | 0xFA | 0xF0 | 0xE8 => 3,
        0xFF | 0xF6 | 0xF2 | 0xF1 | 0xEF | 0xEE | 0xEC => 4,
        0xF8 | 0xF7 | 0xF4 | 0xF3 => 5,
        0xF5 => 6,
        0xED => 7,
        0xE9 => 15,
        0xFD => 16,
        0xF9 => 18,
        other => panic!("no RCB-1 command starts with {other:02X}"),
    }
}

/// Every command: what the driver is asked, the bytes that must go on the line, the board's
/// reply (by hand), and what the driver must make of it.
fn exchanges() -> Vec<(Request, &'static str, &'static str, Reply)> {
    let trims0 = [0, -3, 5, 0, 0, 0, 0, 0, 0, 0, 0, 19];
    let trims1 = [-20, -1, 0, 1, 19, 0, 0, 0, 0, 0, 0, 0];
    vec![
        (
            Request::SetBoardId { id: 1 },
            "FF 5A 01 5A",
            "01 06",
            Reply::Ack,
        ),
        (Request::GetBoardId, "FE 7E", "00 00", Reply::BoardId(0)),
        (
            Request::SetPositions {
                board: 0,
                speed: 4,
                positions: HOME0,
            },
            // docs/rcb1.md's worked example: 887 = 0x377.
            "FD 00 04 05 00 5A 00 00 5A AF B4 5A 00 00 00 77",
            "00 06",
            Reply::Ack,
        ),
        (
            Request::SetPositions {
                board: 1,
                speed: 7,
                positions: HOME1,
            },
            // 0xFD + 1 + 7 + 900 = 1161 = 0x489.
            "FD 01 07 58 73 73 5A 5C 00 5C 41 41 5A 58 00 09",
            "01 06",
            Reply::Ack,
        ),
        (
            Request::GetPositions { board: 1 },
            "FC 01 7D",
            // 1 + 900 = 0x385.
            "01 58 73 73 5A 5C 00 5C 41 41 5A 58 00 05",
            Reply::Positions(HOME1),
        ),
        (
            Request::SetHomeFromCurrent { board: 0 },
            "FB 00 7B",
            "00 06",
            Reply::Ack,
        ),
        (
            Request::GetHome { board: 0 },
            "FA 00 7A",
            "00 05 00 5A 00 00 5A AF B4 5A 00 00 00 76",
            Reply::Positions(HOME0),
        ),
        (
            Request::WriteMotionPosition {
                board: 1,
                motion: 39,
                position: 99,
                speed: 2,
                positions: HOME1,
            },
            // 0xF9 + 1 + 0x27 + 0x63 + 2 + 900 = 1290 = 0x50A.
            "F9 01 27 63 02 58 73 73 5A 5C 00 5C 41 41 5A 58 00 0A",
            "01 06",
            Reply::Ack,
        ),
        (
            Request::ReadMotionPosition {
                board: 0,
                motion: 3,
                position: 1,
            },
            "F8 00 03 01 7C",
            // speed 5 then board 0's home: 5 + 630 = 0x27B.
            "00 05 05 00 5A 00 00 5A AF B4 5A 00 00 00 7B",
            Reply::MotionPosition {
                speed: 5,
                positions: HOME0,
            },
        ),
        (
            Request::SetMotionCount {
                board: 0,
                motion: 3,
                count: 100,
            },
            "F7 00 03 64 5E",
            "00 06",
            Reply::Ack,
        ),
        (
            Request::GetMotionCount {
                board: 1,
                motion: 3,
            },
            "F6 01 03 7A",
            "01 64 65",
            Reply::Byte(100),
        ),
        (
            Request::SetScenarioEntry {
                board: 0,
                scenario: 3,
                index: 199,
                motion: 39,
            },
            "F5 00 03 C7 27 66",
            "00 06",
            Reply::Ack,
        ),
        (
            Request::GetScenarioEntry {
                board: 0,
                scenario: 3,
                index: 199,
            },
            "F4 00 03 C7 3E",
            "00 27 27",
            Reply::Byte(39),
        ),
        (
            Request::SetScenarioCount {
                board: 1,
                scenario: 2,
                count: 200,
            },
            "F3 01 02 C8 3E",
            "01 06",
            Reply::Ack,
        ),
        (
            Request::GetScenarioCount {
                board: 1,
                scenario: 2,
            },
            "F2 01 02 75",
            "01 C8 49",
            Reply::Byte(200),
        ),
        (
            Request::SetSwitches { board: 0, bits: 3 },
            "F1 00 03 74",
            "00 06",
            Reply::Ack,
        ),
        (
            Request::GetSwitches { board: 1 },
            "F0 01 71",
            "01 02 03",
            Reply::Byte(2),
        ),
        (
            Request::PlayMotion {
                board: 0,
                motion: 39,
            },
            "EF 00 27 16",
            "00 06",
            Reply::Ack,
        ),
        (
            Request::PlayScenario {
                board: 1,
                scenario: 3,
            },
            "EE 01 03 72",
            "01 06",
            Reply::Ack,
        ),
        (
            Request::SetRemoteKey {
                board: 0,
                key: 5,
                entry: [1, 2, 3],
            },
            "ED 00 05 01 02 03 78",
            "00 06",
            Reply::Ack,
        ),
        (
            Request::GetRemoteKey { board: 1, key: 5 },
            "EC 01 05 72",
            "01 01 02 03 07",
            Reply::RemoteKey([1, 2, 3]),
        ),
        (
            Request::SetTrims {
                board: 0,
                trims: trims0,
            },
            // docs/rcb1.md's worked example: trims are sent + 20.
            "E9 00 14 11 19 14 14 14 14 14 14 14 14 27 6E",
            "00 06",
            Reply::Ack,
        ),
        (
            Request::GetTrims { board: 1 },
            "E8 01 69",
            "01 00 13 14 15 27 14 14 14 14 14 14 14 70",
            Reply::Trims(trims1),
        ),
    ]
}

/// The driver on one side of a pseudo-terminal, this test's board on the other: each command
/// is read by its length, its checksum checked, its bytes compared, and the hand-made reply
/// sent. A checksum or field wrong in the driver's encoder, or in its reply decoder, fails here.
#[test]
fn every_command_goes_on_the_line_as_computed_by_hand() {
    let (mut board, line) = TTYPort::pair().unwrap();
    board.set_timeout(Duration::from_secs(5)).unwrap();
    let options = DriverOptions {
        timeout: Duration::from_secs(2),
        tries: 1,
    };
    // As adverb meets a robot: the line opened by its path (raw, 115200 8N1), the simulator's
    // way too. The board reads only once it is open: with no side open, a pty's master hangs up.
    let path = line.name().unwrap();
    drop(line);
    let mut driver = Driver::open(&path, 2, options).unwrap();
    let exchanges = exchanges();
    let replies: Vec<Vec<u8>> = exchanges.iter().map(|(_, _, r, _)| bytes(r)).collect();
    let heard = std::thread::spawn(move || {
        let mut heard = Vec::new();
        for reply in replies {
            let mut code = [0u8; 1];
            board.read_exact(&mut code).unwrap();
            let mut command = vec![0u8; command_len(code[0])];
            command[0] = code[0];
            board.read_exact(&mut command[1..]).unwrap();
            let (body, checksum) = command.split_at(command.len() - 1);
            let sum: u32 = body.iter().map(|&b| u32::from(b)).sum();
            assert_eq!(
                checksum[0],
                (sum & 0x7F) as u8,
                "checksum of {command:02X?}"
            );
            board.write_all(&reply).unwrap();
            heard.push(command);
        }
        // The board stays open until the driver has read its last reply: a master closed at
        // once hangs the line up under the reader (`BrokenPipe` with the reply unread).
        (heard, board)
    });
    let mut decoded = Vec::new();
    for (request, _, _, _) in &exchanges {
        decoded.push(driver.call(request).unwrap());
    }
    let (heard, _board) = heard.join().unwrap();
    for (i, (request, sent, _, reply)) in exchanges.iter().enumerate() {
        assert_eq!(heard[i], bytes(sent), "{request:?} on the line");
        assert_eq!(&decoded[i], reply, "{request:?}'s reply");
    }
}

/// The simulator's side: bytes computed by hand sent to it raw, its replies compared with
/// replies computed by hand. A wrong checksum in the simulator's decoder (it would not answer)
/// or encoder (a wrong last byte) fails here.
#[test]
fn the_simulator_answers_hand_made_commands_with_hand_made_replies() {
    let mut config = SimConfig::khr1(&adverb_motion::robot::RobotProfile::khr1());
    config.faults = Faults::default();
    let sim = Simulator::start(config).unwrap();
    let mut port = serialport::new(sim.path(), 115_200)
        .timeout(Duration::from_secs(2))
        .open()
        .unwrap();
    let mut exchange = |sent: &str, want: &str| {
        port.write_all(&bytes(sent)).unwrap();
        let mut got = vec![0u8; bytes(want).len()];
        port.read_exact(&mut got).unwrap();
        assert_eq!(got, bytes(want), "the reply to {sent}");
    };
    exchange("FE 7E", "00 00");
    exchange("FC 00 7C", "00 05 00 5A 00 00 5A AF B4 5A 00 00 00 76");
    exchange("FA 01 7B", "01 58 73 73 5A 5C 00 5C 41 41 5A 58 00 05");
    // Factory trims are 0, sent + 20: twelve 0x14 sum to 240 (0xF0).
    exchange("E8 00 68", "00 14 14 14 14 14 14 14 14 14 14 14 14 70");
    exchange("E9 00 14 11 19 14 14 14 14 14 14 14 14 27 6E", "00 06");
    // 0x14 + 0x11 + 0x19 + eight 0x14 + 0x27 = 20 + 17 + 25 + 160 + 39 = 261 (0x105).
    exchange("E8 00 68", "00 14 11 19 14 14 14 14 14 14 14 14 27 05");
    exchange(
        "F9 00 03 00 02 05 00 5A 00 00 5A AF B4 5A 00 00 00 74",
        "00 06",
    );
    exchange(
        "F8 00 03 00 7B",
        "00 02 05 00 5A 00 00 5A AF B4 5A 00 00 00 78",
    );
    exchange("F1 01 02 74", "01 06");
    exchange("F0 01 71", "01 02 03");
    sim.stop().unwrap();
}
