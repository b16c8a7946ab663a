//! `cargo bench --bench balance`: the balance check natively (centre of mass, zero-moment point
//! and margins, per frame per link) and the `balance` effect as WebAssembly, each beside the
//! `posture` effect on the same motion, in one run: the Poppy Humanoid's tired push-ups made
//! 1001 frames long by kb-interp (keep_duration), so every frame is under the margin and the
//! effect works on all of them. Prints a table; `-- --quick` runs fewer rounds.

use std::hint::black_box;
use std::time::{Duration, Instant};

use adverb_core::chain::{Chain, Stage};
use adverb_core::effects::{Effects, LoadOptions};
use adverb_motion::Motion;
use adverb_motion::robot::RobotProfile;

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn stage(effects: &Effects, words: &[&str]) -> Stage {
    let words: Vec<String> = words.iter().map(|w| w.to_string()).collect();
    Chain::stage_from_args(&words, effects).expect("a bundled stage")
}

/// The median of `rounds` runs of `f`, after one to warm up.
fn median(rounds: usize, mut f: impl FnMut()) -> Duration {
    f();
    let mut times: Vec<Duration> = (0..rounds)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    times.sort();
    times[times.len() / 2]
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let rounds = if quick { 3 } else { 21 };
    let (effects, errors) = Effects::load(&LoadOptions::default());
    assert!(errors.is_empty(), "{errors:?}");
    let robot = RobotProfile::resolve("poppy-humanoid").unwrap();
    let push_ups = robot.basic_motion("push-ups").unwrap();
    let long = Chain {
        stages: vec![
            stage(&effects, &["posture", "posture=tired", "weight=1"]),
            stage(&effects, &["kb-interp", "steps=99", "keep_duration=true"]),
        ],
    };
    let mut motion: Motion = long.run(&effects, push_ups, Some(&robot)).motion;
    robot.widen_balance(&mut motion, "");
    let (channels, frames) = (motion.channels.len(), motion.frames());

    // The check, natively: played frames judged by the mass model.
    let mass = robot.mass_model().unwrap();
    let links = mass.links.len();
    let home = robot.home_pose();
    let played =
        adverb_robot::player::Frames::new(&motion, &robot, Some(&home), None, None).unwrap();
    let check = median(rounds, || {
        black_box(played.balance(&mass, &home));
    });
    let per = check.as_secs_f64() * 1e9 / (frames * links) as f64;

    // The effects as WebAssembly, as a chain runs them.
    let balance = Chain {
        stages: vec![stage(&effects, &["balance"])],
    };
    let posture = Chain {
        stages: vec![stage(&effects, &["posture", "posture=tired", "weight=0.5"])],
    };
    // Natively, the same crate's `run` with the parameters the host fills.
    let params = balance.stages[0]
        .params_for(&motion, Some(&robot))
        .unwrap()
        .into_owned();
    let mut out = None;
    let native_balance = median(rounds, || {
        out = Some(balance::run(&params, motion.clone()).unwrap());
    });
    let wasm_balance = median(rounds, || {
        let mut m = motion.clone();
        if let Err(e) = balance.run_stage(0, &effects, &mut m, Some(&robot)) {
            println!("balance effect (WebAssembly): {e}");
        }
    });
    let wasm_posture = median(rounds, || {
        let mut m = motion.clone();
        posture
            .run_stage(0, &effects, &mut m, Some(&robot))
            .unwrap();
        black_box(m);
    });
    let before = played.balance(&mass, &home);
    let after = adverb_robot::balance::played(&out.unwrap(), &robot).unwrap();
    let worst = |r: &adverb_motion::robot::balance::BalanceReport| {
        use adverb_motion::robot::balance::Measure;
        [Measure::Static, Measure::Dynamic].map(|m| r.margin(r.worst(m).unwrap(), m) * 100.0)
    };

    println!(
        "balance bench: the Poppy's tired push-ups, {channels} channels x {frames} frames, {links} links, median of {rounds}"
    );
    println!("| what | time | per frame per link | target |");
    println!("|---|---|---|---|");
    println!(
        "| balance check (native: COM, ZMP, margins) | {:.3} ms | {per:.0} ns | < 1000 ns |",
        check.as_secs_f64() * 1e3
    );
    println!(
        "| balance effect (native) | {:.2} ms | | |",
        native_balance.as_secs_f64() * 1e3
    );
    println!(
        "| balance effect (WebAssembly) | {:.2} ms | | < 20 ms |",
        wasm_balance.as_secs_f64() * 1e3
    );
    println!(
        "| posture effect (WebAssembly), same motion | {:.3} ms | | |",
        wasm_posture.as_secs_f64() * 1e3
    );
    println!(
        "balance / posture: {:.0}x; worst margins (static, dynamic) before {:.1?} cm, after the effect {:.1?} cm",
        wasm_balance.as_secs_f64() / wasm_posture.as_secs_f64(),
        worst(&before),
        worst(&after)
    );
}
