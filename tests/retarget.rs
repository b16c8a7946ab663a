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
    goes_the_performers_way(&map, &robot, &cases);
}

/// Each case `(channel, degrees, limb, axis, way)`: from the performer at rest (every mapped
/// channel 0), the channel alone at `degrees` moves the end of the robot's `limb` (its figure:
/// body frame, x forward, y left, z up) along `axis`, up it when `way` is +1. No case may need
/// a clamp.
fn goes_the_performers_way(
    map: &adverb_motion::retarget::Retarget,
    robot: &RobotProfile,
    cases: &[(&str, f32, &str, usize, f64)],
) {
    use adverb_motion::Channel;
    let figure = robot.figure().unwrap();
    for &(moved, degrees, limb, axis, way) in cases {
        let channels = map
            .joints
            .iter()
            .map(|m| {
                let v = if m.from == moved { degrees } else { 0.0 };
                Channel::new(m.from.clone(), vec![0.0, v])
            })
            .collect();
        let mut motion = map.apply(&Motion::new(1.0, channels), robot).unwrap();
        let report = robot.clamp(&mut motion);
        assert_eq!(report.total(), 0, "{moved}: {report}");
        let at = |f: usize| {
            let slots = adverb_motion::figure::slots_at(&motion, robot, f);
            let pose = figure.pose(&slots, robot).unwrap();
            let p = *pose
                .iter()
                .find(|l| l.name == limb)
                .unwrap()
                .points
                .last()
                .unwrap();
            [p.x, p.y, p.z][axis]
        };
        let moved_by = (at(1) - at(0)) * way;
        assert!(
            moved_by > 10.0,
            "{} {moved} {degrees}: {limb}'s end moved {moved_by} mm along axis {axis}",
            robot.name
        );
    }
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

/// The mocapbank capture on the Poppy Humanoid through `mocapbank-poppy`: values by the map's
/// formula on the capture's numbers (the offsets are the Poppy's home), and each movement's
/// direction against the Poppy's forward kinematics (its URDF figure; the knees excepted, see
/// the map's header).
#[test]
fn the_mocapbank_capture_moves_the_poppy_as_the_performer_moved() {
    use adverb_motion::retarget::Retarget;
    let robot = RobotProfile::resolve("poppy-humanoid").unwrap();
    let map = Retarget::resolve("mocapbank-poppy").unwrap();
    let human = capture();
    let poppy = map.apply(&human, &robot).unwrap();
    assert_eq!(poppy.frames(), human.frames());
    assert_eq!(
        poppy.channels.len(),
        25,
        "every joint, the unmapped ones at home"
    );
    let h = |c: &str, f: usize| human.channel(c).unwrap().samples[f];
    let r = |c: &str, f: usize| poppy.channel(c).unwrap().samples[f];
    for f in [0, 100, 300] {
        // l_shoulder_y = 85 + LeftShoulder.X, r_shoulder_x = 85 + RightShoulder.Z,
        // abs_y = −Chest.X; bust_y is not mapped and stays at 0.
        assert!((r("l_shoulder_y", f) - (85.0 + h("LeftShoulder.Xrotation", f))).abs() < 1e-3);
        assert!((r("r_shoulder_x", f) - (85.0 + h("RightShoulder.Zrotation", f))).abs() < 1e-3);
        assert!((r("abs_y", f) + h("Chest.Xrotation", f)).abs() < 1e-3);
        assert_eq!(r("bust_y", f), 0.0);
    }
    // (channel, degrees, limb, axis, +1 if the limb's end moves up that axis)
    let cases = [
        ("LeftShoulder.Xrotation", -60.0, "left_arm", 0, 1.0),
        ("RightShoulder.Xrotation", -60.0, "right_arm", 0, 1.0),
        ("LeftShoulder.Zrotation", 60.0, "left_arm", 2, 1.0),
        ("LeftShoulder.Zrotation", 60.0, "left_arm", 1, 1.0),
        ("RightShoulder.Zrotation", -60.0, "right_arm", 2, 1.0),
        ("RightShoulder.Zrotation", -60.0, "right_arm", 1, -1.0),
        ("LeftElbow.Xrotation", -60.0, "left_arm", 0, 1.0),
        ("RightElbow.Xrotation", -60.0, "right_arm", 0, 1.0),
        ("LeftHip.Xrotation", -60.0, "left_leg", 0, 1.0),
        ("RightHip.Xrotation", -60.0, "right_leg", 0, 1.0),
        ("Chest.Xrotation", 30.0, "head", 0, 1.0),
    ];
    goes_the_performers_way(&map, &robot, &cases);
}

/// The Rigify capture (tests/fixtures/bvh/bvhtools_test3, a T-pose at rest) on both robots
/// through `rigify-khr1` and `rigify-poppy`: values by each map's formula on the capture's
/// numbers, and each line's direction against the robot's forward kinematics.
#[test]
fn the_rigify_capture_moves_both_robots_as_the_performer_moved() {
    use adverb_motion::retarget::Retarget;
    let path = repo().join("tests/fixtures/bvh/bvhtools_test3_first120.bvh");
    let human = formats::read(&path, Format::Bvh, &RobotProfile::khr1())
        .unwrap()
        .motion;
    let h = |c: &str, f: usize| human.channel(c).unwrap().samples[f];
    let khr1 = RobotProfile::khr1();
    let map = Retarget::resolve("rigify-khr1").unwrap();
    let on = map.apply(&human, &khr1).unwrap();
    let r = |m: &Motion, c: &str, f: usize| m.channel(c).unwrap().samples[f];
    for f in [0, 60, 119] {
        // left_shoulder_flexion = 90 + upper_arm.L.Z; left_hip_flexion = 115 − thigh.L.X.
        assert!(
            (r(&on, "left_shoulder_flexion", f) - (90.0 + h("upper_arm.L.Zrotation", f))).abs()
                < 1e-3
        );
        assert!((r(&on, "left_hip_flexion", f) - (115.0 - h("thigh.L.Xrotation", f))).abs() < 1e-3);
    }
    // At rest the KHR-1 holds its arms out to the sides and bends a lowered arm's elbow the
    // way it raises it: up at the T-pose.
    let cases = [
        ("upper_arm.L.Zrotation", -60.0, "left_arm", 2, -1.0),
        ("upper_arm.R.Zrotation", 60.0, "right_arm", 2, -1.0),
        ("forearm.L.Zrotation", 60.0, "left_arm", 2, 1.0),
        ("forearm.R.Zrotation", -60.0, "right_arm", 2, 1.0),
        ("thigh.L.Xrotation", -60.0, "left_leg", 0, 1.0),
        ("thigh.R.Xrotation", -60.0, "right_leg", 0, 1.0),
        ("shin.L.Xrotation", 60.0, "left_leg", 0, -1.0),
        ("shin.R.Xrotation", 60.0, "right_leg", 0, -1.0),
    ];
    goes_the_performers_way(&map, &khr1, &cases);

    let poppy = RobotProfile::resolve("poppy-humanoid").unwrap();
    let map = Retarget::resolve("rigify-poppy").unwrap();
    let on = map.apply(&human, &poppy).unwrap();
    for f in [0, 60, 119] {
        // l_shoulder_x = −5 − upper_arm.L.Z; abs_y = −spine.001.X.
        assert!((r(&on, "l_shoulder_x", f) - (-5.0 - h("upper_arm.L.Zrotation", f))).abs() < 1e-3);
        assert!((r(&on, "abs_y", f) + h("spine.001.Xrotation", f)).abs() < 1e-3);
    }
    let cases = [
        ("upper_arm.L.Zrotation", -60.0, "left_arm", 2, -1.0),
        ("upper_arm.R.Zrotation", 60.0, "right_arm", 2, -1.0),
        ("forearm.L.Yrotation", -60.0, "left_arm", 0, 1.0),
        ("forearm.R.Yrotation", 60.0, "right_arm", 0, 1.0),
        ("thigh.L.Xrotation", -60.0, "left_leg", 0, 1.0),
        ("thigh.R.Xrotation", -60.0, "right_leg", 0, 1.0),
        ("spine.001.Xrotation", 30.0, "head", 0, 1.0),
    ];
    goes_the_performers_way(&map, &poppy, &cases);
}
