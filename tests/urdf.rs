//! A robot from its URDF: the bundled Poppy Humanoid's forward kinematics against yourdfpy's
//! (`tests/reference/urdf_fk.py` wrote `tests/fixtures/robots/poppy-fk.csv` from the poses in
//! `poppy-poses.csv`), through the library and through `adverb kinematics`; its robot file's
//! limits in a chain's clamp.

use adverb_motion::formats::csv;
use adverb_motion::robot::RobotProfile;

use crate::support::{adverb, repo};

/// The reference table: per pose, (link, x, y, z).
fn reference() -> Vec<Vec<(String, [f64; 3])>> {
    let text = std::fs::read_to_string(repo().join("tests/fixtures/robots/poppy-fk.csv")).unwrap();
    let mut poses: Vec<Vec<(String, [f64; 3])>> = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let pose: usize = f[0].parse().unwrap();
        if poses.len() <= pose {
            poses.resize(pose + 1, Vec::new());
        }
        let n = |i: usize| f[i].parse::<f64>().unwrap();
        poses[pose].push((f[1].to_string(), [n(2), n(3), n(4)]));
    }
    poses
}

/// The largest distance between two tables of the same links, metres.
fn worst(ours: &[(String, [f64; 3])], theirs: &[(String, [f64; 3])]) -> f64 {
    assert_eq!(
        ours.iter().map(|(l, _)| l).collect::<Vec<_>>(),
        theirs.iter().map(|(l, _)| l).collect::<Vec<_>>(),
        "the same links in the same order"
    );
    ours.iter()
        .zip(theirs)
        .map(|((_, a), (_, b))| (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
}

#[test]
fn the_poppy_humanoids_links_are_where_yourdfpy_puts_them() {
    let urdf = RobotProfile::resolve("poppy-humanoid")
        .unwrap()
        .urdf
        .unwrap();
    let path = repo().join("tests/fixtures/robots/poppy-poses.csv");
    let motion = csv::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
    let reference = reference();
    assert_eq!(reference.len(), motion.frames());
    assert_eq!(motion.channels.len(), 25);
    for (frame, theirs) in reference.iter().enumerate() {
        let ours: Vec<(String, [f64; 3])> = urdf
            .link_positions(|j| {
                let v = motion.channel(j)?.samples[frame];
                Some(f64::from(v).to_radians())
            })
            .into_iter()
            .map(|(l, p)| (l, [p.x, p.y, p.z]))
            .collect();
        let d = worst(&ours, theirs);
        assert!(d <= 1e-6, "pose {frame}: {d:e} m from yourdfpy");
    }
}

#[test]
fn adverb_kinematics_prints_the_same_table() {
    let reference = reference();
    for frame in [0, 3] {
        let out = adverb(&[
            "kinematics",
            "tests/fixtures/robots/poppy-poses.csv",
            "--robot",
            "poppy-humanoid",
            "--frame",
            &frame.to_string(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("link,x,y,z"));
        let ours: Vec<(String, [f64; 3])> = lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                let n = |i: usize| f[i].parse::<f64>().unwrap();
                (f[0].to_string(), [n(1), n(2), n(3)])
            })
            .collect();
        let d = worst(&ours, &reference[frame]);
        assert!(d <= 1e-6, "frame {frame}: {d:e} m from yourdfpy");
    }
    // A frame past the end, and a robot that is neither, are errors that say so.
    fails_with(
        &[
            "kinematics",
            "tests/fixtures/robots/poppy-poses.csv",
            "--robot",
            "poppy-humanoid",
            "--frame",
            "5",
        ],
        "frame 5 is past the motion's last frame 4",
    );
    fails_with(
        &["kinematics", "motions/wave-right-arm.csv", "--robot", "nao"],
        "no bundled robot `nao`",
    );
}

/// Runs `adverb ARGS`, which must fail saying `what`.
fn fails_with(args: &[&str], what: &str) {
    let out = adverb(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(err.contains(what), "{err}");
}

#[test]
fn the_khr1s_limbs_are_printed_in_metres() {
    // The wave's frame 0 is the KHR-1 at home; the head's base sits 140 mm over the body's
    // origin (motions/robots/khr1.toml: the head limb's origin).
    let out = adverb(&["kinematics", "motions/wave-right-arm.csv", "--frame", "0"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.lines()
            .any(|l| l == "head/base,0.000000000,0.000000000,0.140000000"),
        "{text}"
    );
}

#[test]
fn the_poppy_humanoids_robot_file_clamps_to_its_urdf() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("knee.csv");
    // The right knee's URDF range is -134..3.5 degrees.
    std::fs::write(&input, "# rate_hz: 2\nr_knee_y,head_z\n10,0\n-20,30\n").unwrap();
    let output = dir.path().join("out.csv");
    let out = adverb(&[
        "apply",
        input.to_str().unwrap(),
        "--robot",
        "poppy-humanoid",
        "-o",
        output.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("r_knee_y: 1 by up to 6.5°"), "{err}");
    let written = csv::parse(&std::fs::read_to_string(&output).unwrap(), &output).unwrap();
    assert_eq!(written.channel("r_knee_y").unwrap().samples, [3.5, -20.0]);
    // Its servos are on two Dynamixel buses: one device is no port for it (tests/dynamixel_play.rs
    // plays it).
    let input = input.to_str().unwrap();
    fails_with(
        &[
            "play",
            input,
            "--robot",
            "poppy-humanoid",
            "--port",
            "/dev/ttyUSB0",
        ],
        "the Poppy Humanoid has Dynamixel buses, so the port is BUS=DEVICE,… (its buses: lower, upper)",
    );
}

/// `adverb figure` draws the Poppy from its robot file's `[figure]`: limbs as paths of its
/// URDF's links, in a view sized to it (robot::body's unit tests hold the points to the URDF).
#[test]
fn the_poppy_is_drawn_from_its_urdf() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("wave.svg");
    let out = adverb(&[
        "figure",
        "tests/fixtures/poppy/wave.csv",
        "--robot",
        "poppy-humanoid",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("frame 6 (0.30 s), side"),
        "the last frame is drawn"
    );
    // Blue left limbs and red right ones, as the KHR-1's.
    assert!(
        text.contains("#1E5AC8") && text.contains("#C83C28"),
        "both sides are drawn"
    );
}
