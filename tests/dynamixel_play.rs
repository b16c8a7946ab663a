//! The player and the performer on the Poppy Humanoid's two simulated Dynamixel buses: a
//! motion clamped to the robot file's limits, every servo where the robot file's formula puts
//! it when the motion's time is over, one sync write a frame a bus, and cues played in the
//! background as for the KHR-1.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use adverb_motion::Motion;
use adverb_motion::robot::RobotProfile;
use adverb_robot::driver::DriverOptions;
use adverb_robot::line::{RobotPort, Sim};
use adverb_robot::performer::{Cue, Event, Performer};
use adverb_robot::player::{Frames, play};

fn poppy() -> RobotProfile {
    RobotProfile::resolve("poppy-humanoid").unwrap()
}

fn bus_sim() -> RobotPort {
    RobotPort::BusSim {
        faults: Default::default(),
        seed: 0,
    }
}

/// tests/fixtures/poppy/wave.csv: seven frames at 20 Hz; the left elbow bends 20° a frame to
/// −120°, the head turns to 40° and back to 20°, the left shoulder opens 20° a frame to 120°
/// (past its 110° limit).
fn wave() -> Motion {
    let path = crate::support::repo().join(WAVE);
    adverb_motion::formats::csv::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap()
}

const WAVE: &str = "tests/fixtures/poppy/wave.csv";

/// `adverb COMMAND… --robot poppy-humanoid --port sim FLAGS… ACTION…`: a command on the Poppy's
/// buses simulated in its own process.
fn on_simulated_poppy(command: &[&str], flags: &[&str], action: &[&str]) -> std::process::Output {
    let poppy = ["--robot", "poppy-humanoid", "--port", "sim"];
    crate::support::adverb(&[command, &poppy[..], flags, action].concat())
}

#[test]
fn a_motion_plays_on_the_poppys_buses_clamped_and_on_time() {
    let robot = poppy();
    let mut line = bus_sim().open(&robot, DriverOptions::default()).unwrap();
    // The simulated servos start at their centres: each joint reads minus its offset.
    let start = line.output.pose(&robot).unwrap();
    let at = |pose: &[f32], joint: &str| pose[robot.joint(joint).unwrap().slot];
    assert_eq!(at(&start, "head_y"), -20.0);
    assert_eq!(at(&start, "l_shoulder_x"), 90.0);
    let frames = Frames::new(&wave(), &robot, Some(&start), None, None).unwrap();
    // The URDF's limit of l_shoulder_x is 1.91986 rad (110°): only the last sample is past it.
    assert_eq!(frames.clamped.total(), 1);
    assert!((frames.clamped.clamped[0].worst_deg - 10.0).abs() < 1e-3);
    let report = play(&mut line.output, &frames, &AtomicBool::new(false), false).unwrap();
    assert_eq!(report.frames, 7);
    // Read at once when the last frame's time is over: each servo was sent the speed that gets
    // it to its goal within its frame, so it is there (to within a position step and the
    // read's own time).
    let end = line.output.pose(&robot).unwrap();
    for j in &robot.joints {
        let expected = match j.name.as_str() {
            "l_elbow_y" => -120.0,
            "head_z" => 20.0,
            "l_shoulder_x" => 110.0,
            _ => robot.home[j.slot],
        };
        let got = at(&end, &j.name);
        assert!(
            (got - expected).abs() < 0.35,
            "{}: {got}° where {expected}° was sent",
            j.name
        );
    }
    let Some(Sim::Buses(buses)) = &line.sim else {
        panic!("the buses are simulated")
    };
    for (bus, sim) in buses {
        // Goals held and torque on (two), then one a frame.
        assert_eq!(
            sim.stats().sync_writes.load(Ordering::Relaxed),
            2 + 7,
            "{bus}"
        );
    }
    let upper = &buses.iter().find(|(b, _)| b == "upper").unwrap().1;
    // By the robot file's formula, servo = direction × (joint + offset): l_shoulder_x (id 42,
    // direction −1, offset −90) at 110° is −20°; head_z (id 36) at 20° is 20°; an MX-28's step
    // is 360/4096°, an AX-12's 300/1024°.
    assert!((upper.degrees(42).unwrap() + 20.0).abs() <= 360.0 / 4096.0);
    assert!((upper.degrees(36).unwrap() - 20.0).abs() <= 300.0 / 1024.0);
}

#[test]
fn lost_status_packets_are_asked_for_again_on_the_buses() {
    let robot = poppy();
    let port = RobotPort::BusSim {
        faults: adverb_robot::dynamixel::sim::BusFaults {
            drop_percent: 5.0,
            ..Default::default()
        },
        seed: 3,
    };
    let options = DriverOptions {
        timeout: Duration::from_millis(20),
        tries: 8,
    };
    let mut line = port.open(&robot, options).unwrap();
    for _ in 0..5 {
        let pose = line.output.pose(&robot).unwrap();
        assert_eq!(pose[robot.joint("head_y").unwrap().slot], -20.0);
    }
    assert!(line.output.retries() > 0, "one status in twenty was lost");
}

#[test]
fn the_performer_plays_cues_and_captures_poses_on_the_poppy() {
    let robot = poppy();
    let mut performer = Performer::start(bus_sim(), &robot, DriverOptions::default()).unwrap();
    assert!(
        performer.port().starts_with("lower=/dev/"),
        "{}",
        performer.port()
    );
    performer.cue(Cue {
        id: 1,
        motion: wave(),
        interruptible: false,
        speed: None,
    });
    let events = performer.wait_idle(&AtomicBool::new(false));
    assert!(
        events.iter().any(|e| matches!(e, Event::Started { id: 1, adjustments: Some(a), .. } if a.contains("l_shoulder_x"))),
        "{events:?}"
    );
    assert!(
        events.iter().any(|e| matches!(
            e,
            Event::Finished {
                id: 1,
                sent: 7,
                interrupted: false
            }
        )),
        "{events:?}"
    );
    let captured = performer.capture().unwrap();
    assert!(captured.settled);
    let elbow = captured.positions[robot.joint("l_elbow_y").unwrap().slot];
    assert!((elbow + 120.0).abs() < 0.1, "{elbow}");
    let (events, summary) = performer.finish(4);
    assert!(
        events.iter().any(|e| matches!(e, Event::Homing { .. })),
        "{events:?}"
    );
    let summary = summary.unwrap();
    assert!(
        summary.contains("lower:") && summary.contains("upper:"),
        "{summary}"
    );
}

/// `adverb play --robot poppy-humanoid --port sim` plays a motion file on the simulated buses
/// and reports it as on the KHR-1.
#[test]
fn adverb_play_streams_a_motion_file_to_the_poppy() {
    let out = on_simulated_poppy(&["play", WAVE], &[], &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("playing 7 frames (20 Hz"), "{stderr}");
    assert!(stderr.contains("(9 sync writes)"), "{stderr}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.starts_with("7 frames in "), "{stdout}");
    // A flag of the RCB-1 simulator is refused by name, not ignored.
    let out = on_simulated_poppy(&["play", WAVE], &["--vanish-after", "3"], &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("--vanish-after is for the RCB-1 simulator"),
        "{stderr}"
    );
}

/// A servo missing from the bus (`--missing`, as if unplugged): `ping` says which, and `play`
/// stops before the first frame, naming it.
#[test]
fn a_missing_servo_is_named_before_anything_moves() {
    let missing = ["--missing", "37", "--timeout-ms", "20"];
    let out = on_simulated_poppy(&["robot"], &missing, &["ping"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("1 servos did not answer"));
    let line = stdout.lines().find(|l| l.contains(" 37 ")).unwrap();
    assert!(
        line.contains("head_y") && line.ends_with("no answer"),
        "{stdout}"
    );
    let out = on_simulated_poppy(&["play", WAVE], &missing, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("bus `upper`: servo 37 did not answer"),
        "{stderr}"
    );
    assert!(!stderr.contains("playing 7 frames"), "{stderr}");
    // An error bit on every status: the servo and its fault are named.
    let out = on_simulated_poppy(&["robot"], &["--error-bit", "100"], &["get-pos"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("overheating"), "{stderr}");
    // An id the robot file does not have is a typo, said as such.
    let out = on_simulated_poppy(&["robot"], &["--missing", "99"], &["ping"]);
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("--missing 99: the Poppy Humanoid has no servo 99")
    );
}

/// `adverb robot capture` on the Poppy's simulated buses: its joints' angles as a one-frame CSV,
/// saved by name as a posture of the data folder.
#[test]
fn a_pose_is_captured_from_the_buses() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().to_str().unwrap();
    let out = on_simulated_poppy(
        &["robot"],
        &[],
        &["capture", "--save-posture", "rest", "--data", data],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let saved = dir.path().join("postures/rest.csv");
    let text = std::fs::read_to_string(&saved).unwrap();
    assert!(text.contains("absolute joint degrees"), "{text}");
    let posture = adverb_motion::posture::Posture::parse(&text, &saved).unwrap();
    let robot = poppy();
    assert_eq!(posture.angles.len(), robot.joints.len());
    // The simulated servos sit at their centres: each joint reads minus its offset.
    let angle = |j: &str| posture.angles.iter().find(|(n, _)| n == j).unwrap().1;
    assert_eq!(angle("head_y"), -20.0);
    assert_eq!(angle("l_shoulder_x"), 90.0);
    assert_eq!(angle("l_knee_y"), 0.0);
}
