//! `cargo bench --bench robot`: the robot layer against the KHR-1 simulator on a real
//! pseudo-terminal, with the line's byte rate emulated.
//!
//! - Throughput: frames streamed as fast as the protocol allows (each command waits for its
//!   reply) for 10 s, next to the wire ceiling: two `FD` commands of 16 bytes and two 2-byte
//!   replies a frame, 36 bytes at 11,520 bytes/s = 320 frames/s (plus 2 reply latencies when
//!   the simulator adds them).
//! - Timing: 50 Hz for 30 s with adverb's clock (sleep, then spin the last 1.5 ms) next to a
//!   plain `thread::sleep` deadline clock: lateness of each frame's start against its deadline.
//!
//! `cargo bench --bench robot -- --quick` runs 2 s and 5 s instead (a smoke test).

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use adverb_motion::robot::RobotProfile;
use adverb_motion::{Channel, Motion};
use adverb_robot::driver::{Driver, DriverOptions};
use adverb_robot::line::Output;
use adverb_robot::player::{Frames, play};
use adverb_robot::sim::{LINE_BYTES_PER_S, SimConfig, Simulator};

/// Bytes on the line per KHR-1 frame: two FD commands and two ACKs.
const FRAME_BYTES: f64 = 2.0 * 16.0 + 2.0 * 2.0;

fn start(bytes_per_s: Option<f64>, latency: Duration) -> (Simulator, Output) {
    let mut config = SimConfig::khr1(&RobotProfile::khr1());
    config.bytes_per_s = bytes_per_s;
    config.reply_latency = latency;
    let sim = Simulator::start(config).expect("simulator");
    let driver = Driver::open(sim.path(), 2, DriverOptions::default()).expect("driver");
    (sim, Output::Boards(driver))
}

/// `n` frames of a neck sweep (every frame differs) at `rate_hz`.
fn frames(n: usize, rate_hz: f64) -> Frames {
    let neck: Vec<f32> = (0..n).map(|i| 80.0 + (i % 20) as f32).collect();
    let motion = Motion::new(rate_hz, vec![Channel::new("neck", neck)]);
    let robot = RobotProfile::khr1();
    let home = robot.home_pose();
    Frames::new(&motion, &robot, Some(&home), Some(0), None).expect("frames")
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (seconds, timing_seconds) = if quick { (2.0, 5.0) } else { (10.0, 30.0) };

    println!("## Streaming throughput ({seconds} s each, unpaced)\n");
    println!("| line | latency | frames/s | ceiling | ratio |");
    println!("|---|---|---:|---:|---:|");
    let wire = LINE_BYTES_PER_S / FRAME_BYTES;
    for (name, rate, latency_ms) in [
        ("11,520 B/s", Some(LINE_BYTES_PER_S), 0.0),
        ("11,520 B/s", Some(LINE_BYTES_PER_S), 0.5),
        ("no emulation", None, 0.0),
    ] {
        let latency = Duration::from_secs_f64(latency_ms / 1e3);
        let (sim, mut driver) = start(rate, latency);
        let ceiling = rate.map(|r| 1.0 / (FRAME_BYTES / r + 2.0 * latency.as_secs_f64()));
        let n = (ceiling.unwrap_or(2000.0) * seconds) as usize;
        let f = frames(n, 1000.0);
        let t = Instant::now();
        let report = play(&mut driver, &f, &AtomicBool::new(false), true).expect("play");
        let fps = report.frames as f64 / t.elapsed().as_secs_f64();
        match ceiling {
            Some(c) => println!(
                "| {name} | {latency_ms} ms | {fps:.1} | {c:.1} | {:.1}% |",
                100.0 * fps / c
            ),
            None => println!(
                "| {name} | {latency_ms} ms | {fps:.1} | — | {:.1}x the wire's {wire:.0} |",
                fps / wire
            ),
        }
        drop(driver);
        sim.stop().expect("stop");
    }

    println!("\n## Timing at 50 Hz ({timing_seconds} s each, line rate on, 0.5 ms latency)\n");
    println!("| clock | frames | mean period ms | p50 late ms | p99 late ms | max late ms |");
    println!("|---|---:|---:|---:|---:|---:|");
    let n = (50.0 * timing_seconds) as usize;
    let f = frames(n, 50.0);
    {
        let (sim, mut driver) = start(Some(LINE_BYTES_PER_S), Duration::from_micros(500));
        let r = play(&mut driver, &f, &AtomicBool::new(false), false).expect("play");
        println!(
            "| adverb (sleep + spin) | {} | {:.3} | {:.3} | {:.3} | {:.3} |",
            r.frames,
            ms(r.mean_period),
            ms(r.p50_late),
            ms(r.p99_late),
            ms(r.max_late)
        );
        drop(driver);
        sim.stop().expect("stop");
    }
    {
        // The baseline: the same deadlines, waited for with thread::sleep alone.
        let (sim, mut driver) = start(Some(LINE_BYTES_PER_S), Duration::from_micros(500));
        let period = Duration::from_secs_f64(1.0 / 50.0);
        let t0 = Instant::now();
        let mut late = Vec::with_capacity(n);
        let mut last_start = t0;
        for (i, slots) in f.poses().enumerate() {
            let deadline = t0 + period * i as u32;
            if let Some(left) = deadline.checked_duration_since(Instant::now()) {
                std::thread::sleep(left);
            }
            last_start = Instant::now();
            late.push(last_start.saturating_duration_since(deadline));
            driver.send(slots, 0, period.as_secs_f64()).expect("send");
        }
        let mean = (last_start - t0 - late[0]) / (n as u32 - 1);
        late.sort();
        let q = |p: f64| late[((late.len() - 1) as f64 * p).round() as usize];
        println!(
            "| thread::sleep only | {n} | {:.3} | {:.3} | {:.3} | {:.3} |",
            ms(mean),
            ms(q(0.5)),
            ms(q(0.99)),
            ms(*late.last().unwrap())
        );
        drop(driver);
        sim.stop().expect("stop");
    }
}
