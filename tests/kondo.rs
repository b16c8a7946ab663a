//! Kondo's own KHR-1 walks (RoadNarrows Fusion scripts, `tests/fixtures/kondo/`, MIT; see the
//! licence files there) imported, written back and played on the simulator as the RCB-1 plays
//! them: every row's pose reached, in order, in the time each row takes on the board.
//!
//! The expected values come from the scripts themselves: their positions, and their `wait`s,
//! which RoadNarrows wrote from the RCB-1 distance model for the walk backward (a hand check
//! of that model is `robot::profile`'s `keyframes_take_the_rcb1_time`).

use std::path::{Path, PathBuf};

use adverb_motion::formats::scr;
use adverb_motion::robot::RobotProfile;

use crate::robot::read_timed_log;
use crate::support::{adverb, repo};

const WALKS: [&str; 2] = ["walkforwards", "walkbackwards"];

fn script(name: &str) -> PathBuf {
    repo().join(format!("tests/fixtures/kondo/{name}.scr"))
}

/// The motion-defining lines of a script (`pos set …`, `wait …`), as written.
fn motion_lines(text: &str) -> Vec<&str> {
    text.lines()
        .filter(|l| l.starts_with("pos ") || l.starts_with("wait "))
        .collect()
}

/// `adverb apply INPUT -o OUTPUT`, which must succeed.
fn apply(input: &Path, output: &Path) -> std::process::Output {
    let o = adverb(&[
        "apply",
        input.to_str().unwrap(),
        "-o",
        output.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    o
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The scripts' own rows: (speed, 24 slots, wait), unused slots as written (225).
fn rows(name: &str) -> Vec<(u8, Vec<u8>, f64)> {
    let text = std::fs::read_to_string(script(name)).unwrap();
    let lines = motion_lines(&text);
    lines
        .chunks(2)
        .map(|pair| {
            let w: Vec<&str> = pair[0].split_whitespace().collect();
            let slots = w[5..].iter().map(|v| v.parse().unwrap()).collect();
            let wait = pair[1].strip_prefix("wait ").unwrap().parse().unwrap();
            (w[3].parse().unwrap(), slots, wait)
        })
        .collect()
}

#[test]
fn the_walk_backward_waits_are_the_rcb1_model() {
    let robot = RobotProfile::khr1();
    let text = std::fs::read_to_string(script("walkbackwards")).unwrap();
    let (motion, warning) = scr::parse(&text, Path::new("walkbackwards.scr"), &robot).unwrap();
    assert!(warning.is_none(), "{warning:?}");
    assert_eq!(motion.frames(), 29);
    let model = robot.keyframe_durations(&motion);
    let waits = motion.durations.as_ref().unwrap();
    for (row, (m, w)) in model.iter().zip(waits).enumerate() {
        // The script rounds the model to hundredths of a second.
        assert!(
            (m - w).abs() <= 0.005 + 1e-6,
            "row {row}: model {m}, wait {w}"
        );
    }
    // The lay-down-like sweeps of the neck slot through 0 and 180 pass unclamped.
    let neck = &motion.channel("neck").unwrap().samples;
    assert!(neck.contains(&0.0) && neck.contains(&180.0), "{neck:?}");
}

#[test]
fn scripts_round_trip_through_adverb_byte_equal_in_the_positions() {
    let dir = tempfile::tempdir().unwrap();
    for name in WALKS {
        let original = std::fs::read_to_string(script(name)).unwrap();
        let csv = dir.path().join(format!("{name}.csv"));
        let back = dir.path().join(format!("{name}.scr"));
        let o = apply(&script(name), &csv);
        assert!(
            !stderr(&o).contains("clamped"),
            "nothing is clamped: {}",
            stderr(&o)
        );
        assert!(
            stderr(&o).contains("29 frames, keyframes, "),
            "{}",
            stderr(&o)
        );
        apply(&csv, &back);
        let written = std::fs::read_to_string(&back).unwrap();
        assert_eq!(motion_lines(&written), motion_lines(&original), "{name}");
    }
}

/// `apply` then `play` on the simulator: each row arrives as the script has it, the next is
/// sent no sooner than the timing model has the servos reach it (to the script's rounding),
/// and the walk lasts as long as its waits say.
#[test]
fn every_row_is_reached_on_the_simulator_in_the_time_it_takes() {
    let robot = RobotProfile::khr1();
    let home = robot.home_positions();
    let dir = tempfile::tempdir().unwrap();
    let runs: Vec<_> = WALKS
        .iter()
        .map(|name| {
            let csv = dir.path().join(format!("{name}.csv"));
            let log = dir.path().join(format!("{name}-sim.csv"));
            apply(&script(name), &csv);
            let play = crate::support::spawn_adverb(&[
                "play",
                csv.to_str().unwrap(),
                "--port",
                "sim",
                "--sim-log",
                log.to_str().unwrap(),
            ]);
            (name, log, play)
        })
        .collect();
    for (name, log, play) in runs {
        let o = play.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            !stderr(&o).contains("note:"),
            "no clamp, no stretch: {}",
            stderr(&o)
        );
        let rows = rows(name);
        let logged = read_timed_log(&log);
        assert_eq!(logged.len(), rows.len(), "{name}: one frame per row");
        // When each row is due: the sum of the waits before it.
        let mut due = 0.0;
        let mut lateness = Vec::new();
        for (i, ((speed, slots, wait), got)) in rows.iter().zip(&logged).enumerate() {
            let want: Vec<u8> = slots
                .iter()
                .zip(&home)
                .map(|(&v, &h)| if v == 225 { h } else { v })
                .collect();
            assert_eq!(got.slots, want, "{name} row {i}: the pose");
            assert_eq!(got.speed, *speed, "{name} row {i}");
            // How late this send was (a busy test machine delays some).
            lateness.push((got.time_s - logged[0].time_s - due).max(0.0));
            // The servos reach the row within its wait, so the next row, sent a wait later,
            // comes no sooner. Measured from this row's own send: a late send shifts its reach
            // with it, and a busy machine cannot blur the check (it did, with the lateness
            // taken from the first row: that row can be late too).
            let moving = got.reached_s - got.time_s;
            assert!(
                moving <= wait + 0.005,
                "{name} row {i}: sent at {}, reached at {} ({moving} s), the wait is {wait} s",
                got.time_s,
                got.reached_s
            );
            due += wait;
        }
        // The log's timestamps follow the script's timing: most rows on time (the deadlines do
        // not drift), and the walk as long as its waits (the bound: within 20 %).
        lateness.sort_by(f64::total_cmp);
        let median = lateness[lateness.len() / 2];
        assert!(median < 0.01, "{name}: median lateness {median} s");
        let waits: f64 = rows.iter().map(|r| r.2).sum();
        let played = logged.last().unwrap().time_s - logged[0].time_s + rows.last().unwrap().2;
        assert!(
            (played / waits - 1.0).abs() < 0.2,
            "{name}: {played} s, waits {waits} s"
        );
    }
}

/// The thesis's chain on a Kondo walk keeps its timing shape: kb-interp gives each in-between
/// the duration of the keyframe it moves to (a slow row stays slow), resample keeps every
/// read frame's duration (so rate 2 halves the time), multires changes no timing.
#[test]
fn kb_interp_resample_and_multires_keep_the_timing_shape() {
    use adverb_core::chain::Chain;
    let robot = RobotProfile::khr1();
    let effects = crate::support::effects_with_fixtures();
    let text = std::fs::read_to_string(script("walkforwards")).unwrap();
    let (walk, _) = scr::parse(&text, Path::new("walkforwards.scr"), &robot).unwrap();
    let d = walk.durations.clone().unwrap();
    let total = |m: &adverb_motion::Motion| -> f64 {
        m.durations
            .as_ref()
            .unwrap()
            .iter()
            .map(|&x| f64::from(x))
            .sum()
    };
    let run = |stages: &[&[&str]]| {
        let chain = Chain {
            stages: stages
                .iter()
                .map(|words| {
                    let words: Vec<String> = words.iter().map(|w| w.to_string()).collect();
                    Chain::stage_from_args(&words, effects).unwrap()
                })
                .collect(),
        };
        let run = chain.run(effects, walk.clone(), Some(&robot));
        assert!(run.failures.is_empty(), "{:?}", run.failures);
        run.motion
    };

    let interpolated = run(&[&["kb-interp", "steps=3"]]);
    let di = interpolated.durations.clone().unwrap();
    assert_eq!(di.len(), (29 - 1) * 4 + 1);
    for i in 0..28 {
        // Keyframe i stays at frame 4i with its own duration; the three frames after it move
        // towards keyframe i + 1 and last as long as that row does.
        assert_eq!(di[4 * i], d[i]);
        assert_eq!(&di[4 * i + 1..4 * i + 4], &[d[i + 1]; 3]);
    }
    let kept = run(&[&["kb-interp", "steps=3", "keep_duration=true"]]);
    assert!((total(&kept) - total(&walk)).abs() < 1e-4);

    let faster = run(&[&["kb-interp", "steps=3"], &["resample", "rate=2"]]);
    let df = faster.durations.clone().unwrap();
    assert_eq!(df.len(), 57);
    assert!(df.iter().enumerate().all(|(k, &x)| x == di[2 * k]));
    assert!((total(&faster) / total(&interpolated) - 0.5).abs() < 0.02);

    let filtered = run(&[&["kb-interp", "steps=3"], &["multires"]]);
    assert_eq!(filtered.durations, interpolated.durations);
}

/// Every clamp is reported with where and how far: the reader's (a Kondo value past the servo's
/// range, as the board clamps it) and the joint limits' after the chain.
#[test]
fn apply_reports_every_clamp() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(script("walkforwards"))
        .unwrap()
        .replacen("channels 9 11 90", "channels 9 185 90", 1);
    let hot = dir.path().join("hot.scr");
    std::fs::write(&hot, text).unwrap();
    let out = dir.path().join("out.csv");
    let o = adverb(&[
        "apply",
        hot.to_str().unwrap(),
        "--effect",
        "posture",
        "offsets=0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,180",
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("1 angles outside the RCB-1's 0..180 clamped as the board clamps them: line 10 slot 1 (185)"),
        "{err}"
    );
    // The 17th channel (right_ankle_roll, rows 88..102) plus 180 is past 180 in every row.
    assert!(
        err.contains(
            "note: 29 samples clamped to joint limits (right_ankle_roll: 29 by up to 102.0°)"
        ),
        "{err}"
    );
}

/// The player's own row spacing: each row sent a wait after the one before (it sleeps until a
/// deadline, so never sooner), as the script's waits say, read from the script by this test.
/// Measured from the player's send times, not the simulator's travel model.
#[test]
fn the_player_sends_each_row_a_wait_after_the_last() {
    use adverb_robot::driver::{Driver, DriverOptions};
    use adverb_robot::line::Output;
    use adverb_robot::player::{Frames, play};
    use adverb_robot::sim::{SimConfig, Simulator};
    let robot = RobotProfile::khr1();
    for name in WALKS {
        let text = std::fs::read_to_string(script(name)).unwrap();
        let (motion, _) = scr::parse(&text, &script(name), &robot).unwrap();
        let sim = Simulator::start(SimConfig::khr1(&robot)).unwrap();
        let mut output =
            Output::Boards(Driver::open(sim.path(), 2, DriverOptions::default()).unwrap());
        let start = output.pose(&robot).unwrap();
        let frames = Frames::new(&motion, &robot, Some(&start), None, None).unwrap();
        let stop = std::sync::atomic::AtomicBool::new(false);
        let report = play(&mut output, &frames, &stop, false).unwrap();
        let waits: Vec<f64> = rows(name).iter().map(|r| r.2).collect();
        assert_eq!(report.sent.len(), waits.len(), "{name}: one send per row");
        let mut off = Vec::new();
        for (i, pair) in report.sent.windows(2).enumerate() {
            let gap = (pair[1] - pair[0]).as_secs_f64();
            // A late send (a busy machine) shortens the gap after it, by the lateness at most:
            // the deadlines are the sums of the waits, so they do not drift.
            let due = waits[..=i].iter().sum::<f64>();
            let early = due - report.sent[i + 1].as_secs_f64();
            assert!(
                early <= 0.0005,
                "{name} row {}: sent {early} s early",
                i + 1
            );
            off.push((gap - waits[i]).abs());
        }
        off.sort_by(f64::total_cmp);
        let median = off[off.len() / 2];
        assert!(
            median < 0.005,
            "{name}: the median gap is {median} s off its wait"
        );
    }
}
