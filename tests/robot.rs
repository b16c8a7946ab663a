//! The robot layer end to end: the driver against the simulator on a real pseudo-terminal,
//! the player's frames as the simulator logged them, and every fault kind.

use std::io::{Read, Write};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use adverb_motion::robot::RobotProfile;
use adverb_motion::{Channel, Motion};
use adverb_robot::driver::{Driver, DriverError, DriverOptions};
use adverb_robot::line::Output;
use adverb_robot::player::{Frames, PlayError, PlayReport, play};
use adverb_robot::rcb1::{Reply, Request};
use adverb_robot::sim::{Faults, SimConfig, Simulator};

fn khr1_home() -> Vec<u8> {
    RobotProfile::khr1().home_positions()
}

fn sim(faults: Faults, log: Option<&std::path::Path>) -> Simulator {
    let mut config = SimConfig::khr1(&RobotProfile::khr1());
    config.faults = faults;
    config.seed = 7;
    config.log = log.map(|p| p.to_path_buf());
    Simulator::start(config).unwrap()
}

/// A driver for a line without injected faults. Its reply timeout is generous: on a loaded test
/// machine the simulator's thread can be held past the 30 ms a real board gets, and a retried
/// command would count its EEPROM write twice.
fn driver(sim: &Simulator) -> Driver {
    let options = DriverOptions {
        timeout: Duration::from_secs(2),
        ..DriverOptions::default()
    };
    Driver::open(sim.path(), 2, options).unwrap()
}

/// A driver with the real boards' 30 ms timeout, for the lines with injected faults.
fn strict_driver(sim: &Simulator) -> Driver {
    Driver::open(sim.path(), 2, DriverOptions::default()).unwrap()
}

/// Reads the positions until they are `want` (the servos are travelling), for up to 5 s.
fn await_positions(d: &mut Driver, want: &[u8]) {
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let now = d.positions().unwrap();
        if now == want {
            return;
        }
        assert!(Instant::now() < deadline, "still at {now:?}, want {want:?}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The simulator's frame log: (speed, 24 slots) per row.
fn read_log(path: &std::path::Path) -> Vec<(u8, Vec<u8>)> {
    read_timed_log(path)
        .into_iter()
        .map(|r| (r.speed, r.slots))
        .collect()
}

/// One row of the simulator's frame log.
pub struct LogRow {
    /// When the frame arrived, and when the timing model has the servos reach it, seconds.
    pub time_s: f64,
    pub reached_s: f64,
    pub speed: u8,
    pub slots: Vec<u8>,
}

pub fn read_timed_log(path: &std::path::Path) -> Vec<LogRow> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("time_s,speed,reached_s,p0,p1"),
        "{header}"
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 27, "{l}");
            LogRow {
                time_s: f[0].parse().unwrap(),
                speed: f[1].parse().unwrap(),
                reached_s: f[2].parse().unwrap(),
                slots: f[3..].iter().map(|v| v.parse().unwrap()).collect(),
            }
        })
        .collect()
}

#[test]
fn driver_reads_and_writes_every_kind_of_board_state() {
    let sim = sim(Faults::default(), None);
    let mut d = driver(&sim);
    assert_eq!(d.positions().unwrap(), khr1_home());
    assert_eq!(d.home().unwrap(), khr1_home());
    assert_eq!(d.call(&Request::GetBoardId).unwrap(), Reply::BoardId(0));

    let mut pose = khr1_home();
    pose[5] = 60;
    pose[20] = 100;
    d.set_positions(&pose, 7).unwrap();
    // The servos travel at the speed byte's pace: 35° (slot 20) at 0.0178 s/° is 623 ms by the
    // timing model. Read at once, the pose is on the way; read after it, it is there.
    let on_the_way = d.positions().unwrap();
    assert!(on_the_way[20] < 100 && on_the_way[5] > 60, "{on_the_way:?}");
    await_positions(&mut d, &pose);

    let trims: Vec<i8> = (0..24).map(|i| i as i8 - 12).collect();
    d.set_trims(&trims).unwrap();
    assert_eq!(d.trims().unwrap(), trims);

    d.set_switches(0x03).unwrap();
    assert_eq!(d.switches().unwrap(), vec![3, 3]);
    d.set_switches(0x02).unwrap();

    d.set_home_from_current().unwrap();
    assert_eq!(d.home().unwrap(), pose);
    d.set_positions(&khr1_home(), 0).unwrap();
    d.go_home(0).unwrap();
    // 35° at speed 0 (2.8 ms/°) by the timing model: there within 98 ms.
    await_positions(&mut d, &pose);
    // trims (2 boards) + home (2 boards) were EEPROM writes; positions and switches are not.
    assert_eq!(
        sim.stats()
            .eeprom_writes
            .load(std::sync::atomic::Ordering::Relaxed),
        4
    );
    assert_eq!(d.stats().retries, 0);
}

#[test]
fn upload_stores_the_motion_and_play_stored_moves_there() {
    let sim = sim(Faults::default(), None);
    let mut d = driver(&sim);
    let home = khr1_home();
    let mut a = home.clone();
    a[5] = 70;
    let mut b = home.clone();
    b[5] = 80;
    b[14] = 125;
    d.upload(3, &[(0, a.clone()), (1, b.clone())]).unwrap();
    let snap = sim.snapshot();
    assert_eq!(
        snap[0].motions[3],
        vec![
            (0, a[..12].try_into().unwrap()),
            (1, b[..12].try_into().unwrap())
        ]
    );
    assert_eq!(snap[1].motions[3][1], (1, b[12..].try_into().unwrap()));
    // 2 keyframes x 2 boards (F9) + 2 counts (F7).
    assert_eq!(
        sim.stats()
            .eeprom_writes
            .load(std::sync::atomic::Ordering::Relaxed),
        6
    );

    d.play_stored(3).unwrap();
    // Each keyframe takes max(|delta|, 10) x k(speed): 20 x 2.8 ms + 10 x 3.0 ms, under 0.1 s.
    await_positions(&mut d, &b);

    // Scenario 1 = [motion 3]; play it from home.
    for board in 0..2 {
        d.call(&Request::SetScenarioEntry {
            board,
            scenario: 1,
            index: 0,
            motion: 3,
        })
        .unwrap();
        d.call(&Request::SetScenarioCount {
            board,
            scenario: 1,
            count: 1,
        })
        .unwrap();
    }
    d.set_positions(&home, 0).unwrap();
    d.play_scenario(1).unwrap();
    await_positions(&mut d, &b);

    let too_long = vec![(4, home.clone()); 101];
    let e = d.upload(0, &too_long).unwrap_err().to_string();
    assert!(e.contains("at most 100"), "{e}");
    let e = d.upload(40, &[(4, home.clone())]).unwrap_err().to_string();
    assert!(e.contains("motion slot 40 does not exist"), "{e}");
    let mut unsafe_pose = home.clone();
    unsafe_pose[0] = 200;
    assert!(matches!(
        d.upload(0, &[(4, unsafe_pose)]),
        Err(DriverError::Invalid(_))
    ));
    // Nothing of the refused uploads reached the boards.
    assert_eq!(sim.snapshot()[0].motions[0], vec![]);
}

#[test]
fn a_bad_checksum_gets_no_reply() {
    let sim = sim(Faults::default(), None);
    let mut port = serialport::new(sim.path(), 115_200)
        .timeout(Duration::from_millis(60))
        .open()
        .unwrap();
    let mut bytes = Request::GetPositions { board: 0 }.encode().unwrap();
    *bytes.last_mut().unwrap() ^= 1;
    port.write_all(&bytes).unwrap();
    let mut buf = [0u8; 14];
    let e = port.read(&mut buf).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::TimedOut);
    // The board is not confused: the next good command is answered.
    port.set_timeout(Duration::from_secs(2)).unwrap();
    port.write_all(&Request::GetPositions { board: 0 }.encode().unwrap())
        .unwrap();
    let mut got: Vec<u8> = Vec::new();
    while got.len() < 14 {
        let n = port.read(&mut buf).unwrap();
        got.extend(&buf[..n]);
    }
    assert_eq!(&got[1..13], &khr1_home()[..12]);
}

/// Six frames at 50 Hz that exercise clamping, velocity limiting and holding home.
fn test_motion() -> Motion {
    Motion::new(
        50.0,
        vec![
            // neck: limits 0..180 (khr1.toml).
            Channel::new("neck", vec![90.0, 95.0, 200.0, 150.0, 140.0, 20.0]),
            // left knee: 0..180; home 115.
            Channel::new("left_knee", vec![115.0, 116.4, 118.6, 120.0, 125.0, -4.0]),
        ],
    )
}

/// The frames `test_motion` must arrive as, derived by hand: clamped to 0..180, rounded to whole
/// degrees, every pose sent whole (the velocity limit stretches time instead); all other slots
/// hold home.
fn expected_frames() -> Vec<Vec<u8>> {
    let neck = [90, 95, 180, 150, 140, 20];
    let knee = [115, 116, 119, 120, 125, 0];
    (0..6)
        .map(|i| {
            let mut s = khr1_home();
            s[5] = neck[i];
            s[14] = knee[i];
            s
        })
        .collect()
}

#[test]
fn played_frames_arrive_clamped_and_velocity_limited() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("frames.csv");
    let sim = sim(Faults::default(), Some(&log));
    let mut d = Output::Boards(driver(&sim));
    let start = d.pose(&RobotProfile::khr1()).unwrap();
    let frames = Frames::new(
        &test_motion(),
        &RobotProfile::khr1(),
        Some(&start),
        Some(1),
        None,
    )
    .unwrap();
    let report = play(&mut d, &frames, &AtomicBool::new(false), false).unwrap();
    assert_eq!(report.frames, 6);
    assert!(!report.interrupted);
    sim.stop().unwrap();
    let logged = read_timed_log(&log);
    assert_eq!(
        logged.iter().map(|r| r.slots.clone()).collect::<Vec<_>>(),
        expected_frames()
    );
    assert!(logged.iter().all(|r| r.speed == 1));
    // By hand at 360 °/s, over the 20 ms of a 50 Hz frame: neck 95 -> 180 needs 85/360 s,
    // 180 -> 150 30/360 s, 150 -> 140 10/360 s, knee 125 -> 0 125/360 s; the frame after each
    // is sent no earlier.
    for (frame, seconds) in [
        (2, 85.0 / 360.0),
        (3, 30.0 / 360.0),
        (4, 10.0 / 360.0),
        (5, 125.0 / 360.0),
    ] {
        assert!(
            (frames.durations[frame] - seconds).abs() < 1e-9,
            "{:?}",
            frames.durations
        );
    }
    // The simulator stamps a frame when its last byte arrives; on a loaded box (the tests run
    // in parallel) its thread can stamp frame 2 a few ms late, which shortens the gap. 20 ms of
    // slack still tells the stretched frame (0.236 s) from an unstretched one (0.02 s).
    let gap = logged[3].time_s - logged[2].time_s;
    assert!(
        gap >= 85.0 / 360.0 - 0.02,
        "frame 3 came {gap} s after frame 2"
    );
    assert_eq!(frames.stretched, 4);
    assert_eq!(frames.clamped.total(), 2);
}

/// What a faulty run gave: the player's result, the frames the simulator logged (consecutive
/// repeats, i.e. a retried frame the board had already accepted, removed), and the frames sent.
struct FaultyRun {
    result: Result<PlayReport, PlayError>,
    logged: Vec<Vec<u8>>,
    sent: Vec<Vec<u8>>,
}

/// Plays 40 frames through a line with `faults`.
fn play_through(faults: Faults) -> FaultyRun {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("frames.csv");
    let sim = sim(faults, Some(&log));
    let mut d = Output::Boards(strict_driver(&sim));
    let robot = RobotProfile::khr1();
    // 40 frames at 50 Hz whose consecutive frames all differ: from home (90) the neck sweeps
    // 92..132 and back to 94, 2 degrees a frame (under the 7 the velocity limit allows).
    let neck: Vec<f32> = (0..40).map(|i| 92.0 + 2.0 * i.min(40 - i) as f32).collect();
    let motion = Motion::new(50.0, vec![Channel::new("neck", neck)]);
    let start: Vec<f32> = khr1_home().into_iter().map(f32::from).collect();
    let frames = Frames::new(&motion, &robot, Some(&start), Some(0), None).unwrap();
    let result = play(&mut d, &frames, &AtomicBool::new(false), false);
    drop(d);
    let _ = sim.stop();
    let mut logged: Vec<Vec<u8>> = read_log(&log).into_iter().map(|(_, s)| s).collect();
    logged.dedup();
    FaultyRun {
        result,
        logged,
        sent: frames
            .poses()
            .map(|p| p.iter().map(|&v| v as u8).collect())
            .collect(),
    }
}

#[test]
fn dropped_bytes_are_retried_and_every_frame_arrives() {
    let FaultyRun {
        result,
        logged,
        sent,
    } = play_through(Faults {
        drop_percent: 1.0,
        ..Faults::default()
    });
    let report = result.unwrap();
    assert!(
        report.retries > 0,
        "1% of ~1500 bytes dropped must cause retries"
    );
    assert_eq!(logged, sent);
}

#[test]
fn corrupted_bytes_are_retried_and_every_frame_arrives() {
    let FaultyRun {
        result,
        logged,
        sent,
    } = play_through(Faults {
        corrupt_percent: 1.0,
        ..Faults::default()
    });
    let report = result.unwrap();
    assert!(report.retries > 0);
    assert_eq!(logged, sent);
}

#[test]
fn late_replies_are_retried_and_every_frame_arrives() {
    let FaultyRun {
        result,
        logged,
        sent,
    } = play_through(Faults {
        delay_percent: 5.0,
        delay_ms: 40.0,
        ..Faults::default()
    });
    let report = result.unwrap();
    assert!(report.retries > 0);
    assert_eq!(logged, sent);
}

#[test]
fn a_vanished_port_stops_the_player_with_the_frame_and_the_reason() {
    let FaultyRun {
        result,
        logged,
        sent,
    } = play_through(Faults {
        vanish_after_frames: Some(5),
        ..Faults::default()
    });
    let e = result.unwrap_err();
    let text = e.to_string();
    assert!(
        matches!(
            e,
            PlayError::Line {
                frame: 5,
                frames: 40,
                ..
            }
        ),
        "{text}"
    );
    assert!(text.starts_with("stopped at frame 5 of 40:"), "{text}");
    assert_eq!(logged, sent[..5]);
}

#[test]
fn a_line_that_never_answers_gives_up_after_four_tries() {
    // Every reply held back past the timeout.
    let sim = sim(
        Faults {
            delay_percent: 100.0,
            delay_ms: 200.0,
            ..Faults::default()
        },
        None,
    );
    let mut d = strict_driver(&sim);
    let e = d.positions().unwrap_err().to_string();
    assert!(
        e.contains("board 0 did not answer get-positions (FC) after 4 tries"),
        "{e}"
    );
    assert!(e.contains("timed out after 30 ms"), "{e}");
}
