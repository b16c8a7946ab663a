//! Human motion capture on a robot: the mocapbank capture (tests/fixtures/bvh) through the
//! bundled `mocapbank-khr1` map, its values against the map's formula worked on the capture's
//! own numbers, and each movement's direction against the KHR-1's forward kinematics.

use adverb_motion::Motion;
use adverb_motion::formats::{self, Format, csv};
use adverb_motion::robot::RobotProfile;

use crate::support::{adverb, repo};

const CAPTURE: &str = "tests/fixtures/bvh/bvhtoolbox_test_mocapbank.bvh";

fn capture() -> Motion {
    let path = repo().join(CAPTURE);
    formats::read(&path, Format::Bvh, &RobotProfile::khr1())
        .unwrap()
        .motion
}

#[test]
fn the_mocapbank_capture_moves_the_khr1_as_the_performer_moved() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("khr1.csv");
    let run = adverb(&[
        "apply",
        CAPTURE,
        "--retarget",
        "mocapbank-khr1",
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    // The knees bend further than the KHR-1's (home 115, at most 180): clamped, and said.
    assert!(
        err.contains("samples clamped to joint limits") && err.contains("left_knee"),
        "{err}"
    );
    let robot_motion = csv::parse(&std::fs::read_to_string(&out).unwrap(), &out).unwrap();
    let human = capture();
    assert_eq!(robot_motion.frames(), human.frames());
    assert_eq!(
        robot_motion.channels.len(),
        17,
        "every joint, the unmapped ones at home"
    );
    assert!((robot_motion.rate_hz - human.rate_hz).abs() < 1e-9);
    // By the map's lines, on the capture's own numbers: left elbow = 90 − LeftElbow.X,
    // right shoulder rotation = 175 + RightShoulder.X; the neck is not mapped and stays at 90.
    let h = |c: &str, f: usize| human.channel(c).unwrap().samples[f];
    let r = |c: &str, f: usize| robot_motion.channel(c).unwrap().samples[f];
    for f in [0, 100, 300] {
        assert!((r("left_elbow", f) - (90.0 - h("LeftElbow.Xrotation", f))).abs() < 1e-3);
        assert!(
            (r("right_shoulder_rotation", f) - (175.0 + h("RightShoulder.Xrotation", f))).abs()
                < 1e-3
        );
        assert_eq!(r("neck", f), 90.0);
    }
}

/// The map's signs, one channel at a time: from the performer at rest (every channel 0, the
/// KHR-1 at home), each movement moves the KHR-1's hand or toe the performer's way, by its
/// forward kinematics (x forward, y to its left, z up).
#[test]
fn each_mapped_movement_goes_the_performers_way() {
    use adverb_motion::Channel;
    use adverb_motion::retarget::Retarget;
    let map = Retarget::resolve("mocapbank-khr1").unwrap();
    let robot = RobotProfile::khr1();
    // (channel, degrees, limb, axis, +1 if the limb's end moves up that axis)
    let cases = [
        ("LeftShoulder.Xrotation", -60.0, "left_arm", 0, 1.0),
        ("RightShoulder.Xrotation", -60.0, "right_arm", 0, 1.0),
        ("LeftShoulder.Zrotation", 60.0, "left_arm", 1, 1.0),
        ("RightShoulder.Zrotation", -60.0, "right_arm", 1, -1.0),
        // The KHR-1's elbow bends in the plane the arm is raised in: its hand goes outward.
        ("LeftElbow.Xrotation", -60.0, "left_arm", 1, 1.0),
        ("RightElbow.Xrotation", -60.0, "right_arm", 1, -1.0),
        ("LeftHip.Xrotation", -60.0, "left_leg", 0, 1.0),
        ("RightHip.Xrotation", -60.0, "right_leg", 0, 1.0),
        ("LeftKnee.Xrotation", 60.0, "left_leg", 0, -1.0),
        ("RightKnee.Xrotation", 60.0, "right_leg", 0, -1.0),
    ];
    for (moved, degrees, limb, axis, way) in cases {
        let channels = map
            .joints
            .iter()
            .map(|m| {
                let v = if m.from == moved { degrees } else { 0.0 };
                Channel::new(m.from.clone(), vec![0.0, v])
            })
            .collect();
        let mut motion = map.apply(&Motion::new(1.0, channels), &robot).unwrap();
        let report = robot.clamp(&mut motion);
        assert_eq!(report.total(), 0, "{moved}: {report}");
        let at = |f: usize| end_of(&motion, f, limb)[axis];
        let moved_by = (at(1) - at(0)) * way;
        assert!(
            moved_by > 0.01,
            "{moved} {degrees}: {limb}'s end moved {moved_by} m along axis {axis}"
        );
    }
}

/// The end of `limb` of the KHR-1 (body frame, metres) at `frame` of `motion`.
fn end_of(motion: &Motion, frame: usize, limb: &str) -> [f64; 3] {
    let robot = RobotProfile::khr1();
    let body = robot.kinematics.as_ref().unwrap();
    let pose = body
        .pose(
            &adverb_motion::figure::slots_at(motion, &robot, frame),
            &robot.home,
            |n| robot.joint(n).map(|j| j.slot),
        )
        .unwrap();
    let p = pose
        .iter()
        .find(|l| l.name == limb)
        .unwrap()
        .points
        .last()
        .copied()
        .unwrap();
    [p.x / 1000.0, p.y / 1000.0, p.z / 1000.0]
}

#[test]
fn another_skeletons_capture_is_refused_by_channel() {
    let run = adverb(&[
        "apply",
        "tests/fixtures/bvh/bvhtools_test3_first120.bvh",
        "--retarget",
        "mocapbank-khr1",
        "-o",
        "/dev/null",
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(
        err.contains(
            "the motion has no channel `LeftShoulder.Xrotation` (for `left_shoulder_rotation`)"
        ),
        "{err}"
    );
}
