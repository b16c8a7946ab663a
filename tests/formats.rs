//! Conversions without loss: BVH (the real motion capture in tests/fixtures/bvh), H2H CSV and
//! Fusion .scr, each to adverb CSV and back.

use std::path::Path;

use adverb_motion::formats::{self, Format, bvh, csv, h2h, scr};
use adverb_motion::robot::RobotProfile;

use crate::support::fixtures;

fn via_csv(motion: &adverb_motion::Motion) -> adverb_motion::Motion {
    csv::parse(&csv::write(motion), Path::new("via.csv")).unwrap()
}

#[test]
fn real_bvh_files_round_trip_through_bvh_and_csv() {
    let robot = RobotProfile::khr1();
    // Joint and channel counts from `grep -cE "(JOINT|ROOT)"` and the sum of the CHANNELS lines.
    for (file, joints, channels, frames, rate) in [
        ("bvhtoolbox_test_mocapbank.bvh", 19, 60, 455, 1.0 / 0.033333),
        ("bvhtools_test3_first120.bvh", 19, 111, 120, 1.0 / 0.041667),
    ] {
        let path = fixtures().join("bvh").join(file);
        let loaded = formats::read(&path, Format::Bvh, &robot).unwrap();
        let skeleton = loaded.skeleton.unwrap();
        let motion = loaded.motion;
        assert_eq!(skeleton.joints.len(), joints, "{file}");
        assert_eq!(motion.channels.len(), channels, "{file}");
        assert_eq!(motion.frames(), frames, "{file}");
        assert_eq!(motion.rate_hz, rate, "{file}");

        // BVH -> BVH keeps the hierarchy and every value.
        let text = bvh::write(&skeleton, &motion, Path::new("out.bvh")).unwrap();
        let (skeleton2, motion2) = bvh::parse(&text, Path::new("out.bvh")).unwrap();
        assert_eq!(skeleton2, skeleton, "{file}");
        assert_eq!(motion2, motion, "{file}");

        // BVH -> adverb CSV -> BVH (with the original hierarchy) as well.
        let back = via_csv(&motion);
        assert_eq!(back, motion, "{file}");
        let text2 = bvh::write(&skeleton, &back, Path::new("out.bvh")).unwrap();
        assert_eq!(text2, text, "{file}");
    }
}

#[test]
fn a_real_bvh_value_is_where_the_file_has_it() {
    let path = fixtures().join("bvh/bvhtoolbox_test_mocapbank.bvh");
    let (_, motion) =
        bvh::parse(&std::fs::read_to_string(path).unwrap(), Path::new("m.bvh")).unwrap();
    // First motion row: -44.0003 93.5663 229.0256 -7.98 -20.33 -7.46 5.71 ...
    assert_eq!(motion.channels[0].name, "Hips.Xposition");
    assert_eq!(motion.channels[0].samples[0], -44.0003);
    assert_eq!(motion.channels[3].name, "Hips.Zrotation");
    assert_eq!(motion.channels[3].samples[0], -7.98);
    assert_eq!(motion.channels[6].name, "Chest.Zrotation");
    assert_eq!(motion.channels[6].samples[0], 5.71);
}

fn h2h_row(speed: u8, rel: &[i32; 24]) -> String {
    let cells: Vec<String> = rel.iter().map(i32::to_string).collect();
    format!("1,0,{speed},{}\n", cells.join(","))
}

#[test]
fn h2h_converts_to_csv_and_back() {
    let robot = RobotProfile::khr1();
    let mut a = [225; 24];
    let mut b = [225; 24];
    for joint in &robot.joints {
        a[joint.slot] = 0;
        b[joint.slot] = if joint.slot < 12 { 20 } else { -5 };
    }
    b[5] = 225; // the neck unused in one row holds home
    let text = format!(
        "header\n{}{}{}",
        h2h_row(4, &a),
        h2h_row(2, &b),
        h2h_row(7, &a)
    );
    let (motion, warning) = h2h::parse(&text, Path::new("m.csv"), &robot).unwrap();
    assert_eq!(motion.channels.len(), 17);
    // Home 175 + 20 is past the servo's 180: clamped as the board clamps it, and said.
    assert_eq!(
        motion.channel("right_shoulder_rotation").unwrap().samples,
        vec![175.0, 180.0, 175.0]
    );
    assert!(warning.unwrap().contains("line 3 slot 6 (195)"));
    assert_eq!(
        motion.channel("neck").unwrap().samples,
        vec![90.0, 90.0, 90.0]
    );
    let back = via_csv(&motion);
    assert_eq!(back, motion);
    let (again, _) = h2h::parse(
        &h2h::write(&back, &robot, Path::new("o.csv")).unwrap(),
        Path::new("o.csv"),
        &robot,
    )
    .unwrap();
    assert_eq!(again, motion, "speed bytes and keyframe timing come back");
}

#[test]
fn scr_converts_to_csv_and_back_to_the_same_script() {
    let robot = RobotProfile::khr1();
    let home: Vec<String> = robot.home.iter().map(|h| h.to_string()).collect();
    let mut raised = home.clone();
    raised[7] = "90".into();
    raised[8] = "185".into(); // the board clamps it to 180, and so does the reader
    let script = format!(
        "# 2 positions, written by adverb\nmotion 0 set pos 0 speed 4 ch {}\nmotion 0 set pos 1 speed 1 ch {}\n",
        home.join(" "),
        raised.join(" ")
    );
    let (motion, warning) = scr::parse(&script, Path::new("m.scr"), &robot).unwrap();
    assert!(warning.unwrap().contains("line 3 slot 8 (185)"));
    let back = via_csv(&motion);
    assert_eq!(back, motion);
    let upload = scr::ScrForm::Upload { motion_no: 0 };
    let written = scr::write(&back, &robot, upload, Path::new("o.scr")).unwrap();
    // The same script, except that unused slots are written as 225 (as the toolkit writes them).
    let expected = script
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                return l.to_string();
            }
            let mut words: Vec<String> = l.split(' ').map(String::from).collect();
            for slot in [3, 4, 9, 10, 11, 17, 23] {
                words[8 + slot] = "225".into();
            }
            if words[8 + 8] == "185" {
                words[8 + 8] = "180".into();
            }
            words.join(" ")
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\nmotion 0 set count 2\n";
    assert_eq!(written, expected);
}

/// Every reader, on a few thousand corruptions of real files (bytes replaced, lines cut or
/// doubled): an error or a motion, never a panic.
#[test]
fn readers_never_panic_on_corrupt_input() {
    let robot = RobotProfile::khr1();
    let bvh = std::fs::read_to_string(fixtures().join("bvh/bvhtools_test3_first120.bvh")).unwrap();
    let csv = std::fs::read_to_string(crate::support::repo().join("motions/dance.csv")).unwrap();
    let home: Vec<String> = robot.home.iter().map(|h| h.to_string()).collect();
    let scr = format!("motion 0 set pos 0 speed 4 ch {}\n", home.join(" ")).repeat(3);
    let h2h = format!(
        "h\n{}",
        format!("0,0,4,{}\n", vec!["225"; 24].join(",")).repeat(3)
    );
    let pieces = [
        "", "\n", ",", " ", "-", "nan", "1e999", "{", "}", "225", "CHANNELS", "Frames:", "#",
    ];
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % n.max(1) as u64) as usize
    };
    for (text, format) in [
        (bvh, Format::Bvh),
        (csv, Format::Csv),
        (scr, Format::Scr),
        (h2h, Format::H2h),
    ] {
        let (mut ok, mut refused) = (0, 0);
        for _ in 0..300 {
            let mut t: Vec<char> = text.chars().collect();
            for _ in 0..1 + next(4) {
                let at = next(t.len());
                match next(3) {
                    0 => {
                        t.truncate(at);
                    }
                    1 => {
                        let piece: Vec<char> = pieces[next(pieces.len())].chars().collect();
                        let end = (at + next(8)).min(t.len());
                        t.splice(at..end, piece);
                    }
                    _ => {
                        let line: Vec<char> = t[at..]
                            .iter()
                            .take_while(|&&c| c != '\n')
                            .copied()
                            .collect();
                        t.splice(at..at, line);
                    }
                }
            }
            let mutated: String = t.into_iter().collect();
            let path = Path::new("mutated");
            let result = match format {
                Format::Bvh => bvh::parse(&mutated, path).map(|(_, m)| m),
                Format::Csv => csv::parse(&mutated, path),
                Format::Scr => scr::parse(&mutated, path, &robot).map(|(m, _)| m),
                Format::H2h => h2h::parse(&mutated, path, &robot).map(|(m, _)| m),
            };
            match result {
                Ok(_) => ok += 1,
                Err(e) => {
                    assert!(
                        e.to_string().starts_with("mutated"),
                        "errors name the file: {e}"
                    );
                    refused += 1;
                }
            }
        }
        // The corruptions reach both outcomes, so the readers' error paths were exercised.
        assert!(
            ok > 0 && refused > 0,
            "{format:?}: {ok} read, {refused} refused"
        );
    }
}
