//! Plays every Kondo script in `tests/fixtures/kondo/` on the simulator, as `adverb play` does,
//! and prints one table row per script: how long it played against the RCB-1 timing model and
//! against its own `wait`s, the worst distance between a keyframe and the pose the simulator
//! logged for it, how many rows the servos reached (by the model) before the next was sent,
//! and what the limits changed.
//!
//! `cargo run --release --example kondo_report` (about 25 s: the walks play in real time).

use std::path::Path;
use std::sync::atomic::AtomicBool;

use adverb_motion::formats::{self, Format};
use adverb_motion::robot::RobotProfile;
use adverb_robot::driver::{Driver, DriverOptions};
use adverb_robot::line::Output;
use adverb_robot::player::{Frames, play};
use adverb_robot::sim::{SimConfig, Simulator};

/// A row's reach counts with this much slack: the scripts round their waits to 10 ms.
const ROUNDING_S: f64 = 0.005;

fn main() -> anyhow::Result<()> {
    let robot = RobotProfile::khr1();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/kondo");
    let mut scripts: Vec<_> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "scr"))
        .collect();
    scripts.sort();
    let tmp = tempfile::tempdir()?;
    println!(
        "| script | rows | model s | waits s | played s | played/model | played/waits | worst keyframe error ° | rows reached | clamps |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for script in scripts {
        let name = script.file_stem().unwrap().to_string_lossy().into_owned();
        eprintln!("playing {name} …");
        let loaded = formats::read(&script, Format::Scr, &robot)?;
        let mut motion = loaded.motion;
        let clamps = robot.clamp(&mut motion);
        let model: f64 = robot
            .keyframe_durations(&motion)
            .iter()
            .map(|&d| f64::from(d))
            .sum();
        let waits: f64 = motion
            .durations
            .as_ref()
            .unwrap()
            .iter()
            .map(|&d| f64::from(d))
            .sum();

        let log = tmp.path().join(format!("{name}.csv"));
        let mut config = SimConfig::khr1(&robot);
        config.log = Some(log.clone());
        let sim = Simulator::start(config)?;
        let mut output = Output::Boards(Driver::open(sim.path(), 2, DriverOptions::default())?);
        let start = output.pose(&robot)?;
        let frames = Frames::new(&motion, &robot, Some(&start), None, None)?;
        let report = play(&mut output, &frames, &AtomicBool::new(false), false)?;
        drop(output);
        sim.stop()?;

        let logged: Vec<Vec<f64>> = std::fs::read_to_string(&log)?
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        // Log rows: time_s, speed, reached_s, p0..p23.
        let mut worst = 0.0f64;
        for (row, got) in logged.iter().enumerate() {
            let mut error = 0.0f64;
            for channel in &motion.channels {
                let slot = robot.joint(&channel.name).unwrap().slot;
                let want = f64::from(channel.samples[row]);
                error = error.max((got[3 + slot] - want).abs());
            }
            if let Some(next) = logged.get(row + 1) {
                let short_s = (got[2] - next[0]).max(0.0);
                error += short_s / robot.timing.seconds_per_degree[got[1] as usize];
            }
            worst = worst.max(error);
        }
        let reached = logged
            .windows(2)
            .filter(|w| w[1][0] >= w[0][2] - ROUNDING_S)
            .count()
            + 1; // the last row has its own time to the end
        let played = report.played.as_secs_f64();
        let limits = match (clamps.total(), frames.adjustments(&robot)) {
            (0, None) => "none".to_string(),
            (_, what) => what.unwrap_or_else(|| clamps.to_string()),
        };
        let read = if loaded.warnings.is_empty() {
            String::new()
        } else {
            format!(" (reader: {})", loaded.warnings.join("; "))
        };
        println!(
            "| {name} | {} | {model:.3} | {waits:.3} | {played:.3} | {:.3} | {:.3} | {worst:.2} | {reached}/{} | {limits}{read} |",
            motion.frames(),
            played / model,
            played / waits,
            logged.len(),
        );
    }
    Ok(())
}
