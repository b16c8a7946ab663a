//! Dynamixel packets, byte for byte: every instruction the driver uses and the status packets
//! that answer them, in Protocol 1.0 and 2.0, against `tests/fixtures/dynamixel/packets.csv`.
//! That table is built by hand in `tests/reference/dynamixel_packets.py` (its own checksum,
//! CRC-16 and byte stuffing), and its 2.0 packets that ROBOTIS's e-manual shows are the manual's
//! bytes.

use adverb_robot::dynamixel::{Packet, Protocol, Read, Request, Status, read};

use crate::support::repo;

enum Expected {
    Request(Request),
    Status(Status),
}

fn le16(v: u16) -> Vec<u8> {
    v.to_le_bytes().to_vec()
}

fn le32(v: u32) -> Vec<u8> {
    v.to_le_bytes().to_vec()
}

/// What each row of the table is, in adverb's types.
fn expected(name: &str, protocol: Protocol) -> Expected {
    use Expected::{Request as Q, Status as S};
    let status = |id: u8, error: u8, params: Vec<u8>| S(Status { id, error, params });
    match (name, protocol) {
        ("ping", _) => Q(Request::Ping { id: 1 }),
        ("ping-status", Protocol::V2) => status(1, 0, [le16(1030), vec![0x26]].concat()),
        ("ping-status", Protocol::V1) => status(1, 0, vec![]),
        ("read", Protocol::V2) => Q(Request::Read {
            id: 1,
            address: 132,
            length: 4,
        }),
        ("read", Protocol::V1) => Q(Request::Read {
            id: 1,
            address: 36,
            length: 2,
        }),
        ("read-status", Protocol::V2) => status(1, 0, le32(166)),
        ("read-status", Protocol::V1) => status(1, 0, le16(512)),
        ("write", Protocol::V2) => Q(Request::Write {
            id: 1,
            address: 116,
            data: le32(512),
        }),
        ("write", Protocol::V1) => Q(Request::Write {
            id: 1,
            address: 30,
            data: le16(512),
        }),
        ("write-status", _) => status(1, 0, vec![]),
        ("sync-write", Protocol::V2) => Q(Request::SyncWrite {
            address: 116,
            length: 4,
            items: vec![(1, le32(150)), (2, le32(170))],
        }),
        ("sync-write", Protocol::V1) => Q(Request::SyncWrite {
            address: 30,
            length: 2,
            items: vec![(11, le16(2048)), (12, le16(1024))],
        }),
        ("sync-read", _) => Q(Request::SyncRead {
            address: 132,
            length: 4,
            ids: vec![1, 2],
        }),
        ("bulk-read", Protocol::V2) => Q(Request::BulkRead {
            items: vec![(1, 132, 4), (2, 126, 2)],
        }),
        ("bulk-read", Protocol::V1) => Q(Request::BulkRead {
            items: vec![(11, 36, 2), (12, 36, 2)],
        }),
        ("reboot", _) => Q(Request::Reboot { id: 1 }),
        ("stuffed-write", _) => Q(Request::Write {
            id: 1,
            address: 116,
            data: vec![0xFF, 0xFF, 0xFD, 0x00],
        }),
        ("error-status", Protocol::V2) => status(3, 0x84, vec![]),
        ("error-status", Protocol::V1) => status(7, 0x24, vec![]),
        _ => panic!("no expectation for {name} ({protocol:?})"),
    }
}

#[test]
fn every_packet_is_the_hand_built_bytes_and_reads_back() {
    let table =
        std::fs::read_to_string(repo().join("tests/fixtures/dynamixel/packets.csv")).unwrap();
    let mut rows = 0;
    for line in table.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let protocol = if f[1] == "1" {
            Protocol::V1
        } else {
            Protocol::V2
        };
        let bytes: Vec<u8> = f[2]
            .split(' ')
            .map(|h| u8::from_str_radix(h, 16).unwrap())
            .collect();
        let packet: Packet = match read(protocol, &bytes) {
            Read::Packet(p, n) if n == bytes.len() => p,
            other => panic!("{line}: read as {other:?}"),
        };
        match expected(f[0], protocol) {
            Expected::Request(r) => {
                assert_eq!(r.encode(protocol).unwrap(), bytes, "{line}");
                assert_eq!(
                    Request::from_packet(protocol, &packet).unwrap(),
                    r,
                    "{line}"
                );
            }
            Expected::Status(s) => {
                assert_eq!(
                    s.packet(protocol).encode(protocol).unwrap(),
                    bytes,
                    "{line}"
                );
                assert_eq!(Status::from_packet(protocol, &packet).unwrap(), s, "{line}");
            }
        }
        rows += 1;
    }
    assert_eq!(rows, 21);
}

/// An implementation of Protocol 2.0 that is not adverb's (the `dynamixel2` crate) pings,
/// writes, sync-writes and sync-reads adverb's simulated servos over a pseudo-terminal: the
/// simulator speaks the protocol as others read it.
#[test]
fn the_dynamixel2_crate_drives_the_simulated_bus() {
    use adverb_robot::dynamixel::model::Model;
    use adverb_robot::dynamixel::sim::{BusConfig, BusSimulator};
    use dynamixel2::instructions::SyncWriteData;

    let xm = Model::named("XM430-W350").unwrap();
    let sim = BusSimulator::start(BusConfig {
        protocol: Protocol::V2,
        servos: vec![(1, xm), (2, xm)],
        baud: Some(1_000_000),
        faults: Default::default(),
        seed: 1,
    })
    .unwrap();
    let mut bus = dynamixel2::Bus::open(sim.path(), 1_000_000).unwrap();
    // A loaded machine can miss the crate's 34 ms margin: each call gets three tries.
    macro_rules! tried {
        ($e:expr) => {{
            let mut last = None;
            let mut got = None;
            for _ in 0..3 {
                match $e {
                    Ok(v) => {
                        got = Some(v);
                        break;
                    }
                    Err(e) => last = Some(format!("{e}")),
                }
            }
            got.unwrap_or_else(|| panic!("{}", last.unwrap()))
        }};
    }
    let ping = tried!(bus.ping(2));
    assert_eq!((ping.motor_id, ping.data.model), (2, 1020));
    tried!(bus.write_u8(dynamixel2::instructions::packet_id::BROADCAST, 64, 1));
    let goals = [
        SyncWriteData {
            motor_id: 1,
            data: 2048 + 512,
        },
        SyncWriteData {
            motor_id: 2,
            data: 2048 - 1024,
        },
    ];
    tried!(bus.sync_write_u32(116, &goals));
    // 60 rpm: 90 degrees in 0.25 s.
    std::thread::sleep(std::time::Duration::from_millis(400));
    let at = tried!(bus.sync_read_u32(&[1, 2], 132));
    let positions: Vec<(u8, u32)> = at.iter().map(|r| (r.motor_id, r.data)).collect();
    assert_eq!(positions, [(1, 2560), (2, 1024)]);
    assert_eq!(sim.degrees(2), Some(-90.0));
}

/// `adverb sim --robot poppy-humanoid` runs its two buses as simulators; `adverb robot` finds
/// its 25 servos on them and reads every joint's angle, its direction and offset undone.
#[test]
fn the_poppy_humanoids_buses_are_simulated_pinged_and_read() {
    use std::io::{BufRead, BufReader};
    let mut sim = std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args(["sim", "--robot", "poppy-humanoid"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(sim.stdout.take().unwrap()).lines();
    let ports: Vec<String> = (0..2).map(|_| lines.next().unwrap().unwrap()).collect();
    assert!(
        ports[0].starts_with("lower=/dev/") && ports[1].starts_with("upper=/dev/"),
        "{ports:?}"
    );
    let port = ports.join(",");
    let run = |action: &str| {
        let out = crate::support::adverb(&[
            "robot",
            "--robot",
            "poppy-humanoid",
            "--port",
            &port,
            "--timeout-ms",
            "200",
            action,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let ping = run("ping");
    assert_eq!(ping.lines().count(), 25, "{ping}");
    assert!(ping.lines().any(|l| l.split_whitespace().collect::<Vec<_>>() == ["upper", "37", "head_y", "AX-12"]), "{ping}");
    let pose = run("get-pos");
    let angle = |joint: &str| -> f64 {
        pose.lines()
            .find_map(|l| l.strip_prefix(joint).map(|v| v.trim().parse().unwrap()))
            .unwrap()
    };
    // Every servo sits at its centre (0°), so each joint reads 0 − its offset.
    assert_eq!(angle("l_hip_y"), -2.0);
    assert_eq!(angle("head_y"), -20.0);
    assert_eq!(angle("r_shoulder_x"), -90.0);
    assert_eq!(angle("l_knee_y"), 0.0);
    sim.kill().unwrap();
    sim.wait().unwrap();
}
