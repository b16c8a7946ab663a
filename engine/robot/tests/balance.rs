//! Balance on the bundled Poppy Humanoid against pinocchio: every frame of every bundled verb
//! and posture, played as `adverb play` plays it, has the centre of mass, the zero-moment
//! point and both margins that `tests/reference/balance_pin.py` computed from the same URDF with
//! pinocchio (its masses, inertias, kinematics and centerOfMass) and a convex hull of its own
//! (`tests/fixtures/robots/poppy-balance.csv`).

use std::collections::BTreeMap;
use std::path::PathBuf;

use adverb_motion::formats::csv;
use adverb_motion::robot::RobotProfile;
use adverb_robot::balance::played;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .unwrap()
        .to_path_buf()
}

/// The reference: per motion, its rows of numbers after `motion,frame`.
fn reference() -> BTreeMap<String, Vec<Vec<f64>>> {
    let path = repo().join("tests/fixtures/robots/poppy-balance.csv");
    let text = std::fs::read_to_string(path).unwrap();
    let mut out: BTreeMap<String, Vec<Vec<f64>>> = BTreeMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let frame: usize = f[1].parse().unwrap();
        let rows = out.entry(f[0].to_string()).or_default();
        assert_eq!(rows.len(), frame, "{line}");
        rows.push(f[2..].iter().map(|x| x.parse().unwrap()).collect());
    }
    out
}

#[test]
fn every_bundled_poppy_frame_balances_as_pinocchio_computes() {
    let robot = RobotProfile::resolve("poppy-humanoid").unwrap();
    let reference = reference();
    assert_eq!(reference.len(), 11, "8 verbs and 3 postures");
    let mut frames = 0;
    for (name, rows) in &reference {
        let path = repo().join(format!("motions/robots/poppy-humanoid/{name}.csv"));
        let motion = csv::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
        let report = played(&motion, &robot).unwrap();
        assert_eq!(report.rows.len(), rows.len(), "{name}");
        for (k, (ours, theirs)) in report.rows.iter().zip(rows).enumerate() {
            let [time, cx, cy, cz, gx, gy, zx, zy, com_margin, zmp_margin] = theirs[..] else {
                panic!("{name}: a row of 10 numbers");
            };
            let at = format!("{name} frame {k}");
            assert!(
                (ours.time_s - time).abs() < 1e-6,
                "{at}: time {} vs {time}",
                ours.time_s
            );
            // The centre of mass: 1e-6 m, as the issue asks (they agree to 1e-12).
            for (got, want) in ours.com_root.iter().zip([cx, cy, cz]) {
                assert!(
                    (got - want).abs() < 1e-6,
                    "{at}: COM {:?} vs {:?}",
                    ours.com_root,
                    [cx, cy, cz]
                );
            }
            for (got, want) in [(ours.com_ground[0], gx), (ours.com_ground[1], gy)] {
                assert!(
                    (got - want).abs() < 1e-6,
                    "{at}: COM on the ground {got} vs {want}"
                );
            }
            // The static margin within 1 mm of the independent hull's (they agree to 1e-9).
            assert!(
                (ours.com.distance - com_margin).abs() < 1e-3,
                "{at}: {} vs {com_margin}",
                ours.com.distance
            );
            assert!(
                (ours.com.distance - com_margin).abs() < 1e-9,
                "{at}: {} vs {com_margin}",
                ours.com.distance
            );
            for (got, want) in [
                (ours.zmp[0], zx),
                (ours.zmp[1], zy),
                (ours.zmp_margin.distance, zmp_margin),
            ] {
                assert!(
                    (got - want).abs() < 1e-6,
                    "{at}: ZMP {:?} margin {} vs {:?} {zmp_margin}",
                    ours.zmp,
                    ours.zmp_margin.distance,
                    [zx, zy]
                );
            }
            frames += 1;
        }
    }
    assert_eq!(frames, 73);
}

#[test]
fn a_robot_without_masses_says_balance_is_not_checked() {
    let khr1 = RobotProfile::khr1();
    let motion = khr1.basic_motion("wave-right-arm").unwrap();
    let e = played(&motion, &khr1).unwrap_err();
    assert_eq!(
        e.to_string(),
        "no masses: balance not checked (the KHR-1 has no URDF with link masses)"
    );
}
