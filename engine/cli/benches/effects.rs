//! `cargo bench --bench effects`: every shipped plugin as WebAssembly (fuel on, the instance
//! kept from its last successful call, exactly as a chain runs it) next to a native build of the
//! same crate, at three motion sizes; start-up with a cold and a warm compile cache; and the
//! thesis chain (kb-interp → resample → multires → posture) next to the NumPy reference doing
//! the same chain on the same data. Prints tables; ratios are WebAssembly time / native time.
//!
//! `cargo bench --bench effects -- --quick` runs fewer iterations (a smoke test);
//! `cargo bench --bench effects -- posture` measures only the plugins whose id contains
//! `posture` (and skips start-up and the chain), for profiling one plugin.

use std::hint::black_box;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use adverb_core::Params;
use adverb_core::chain::{Chain, Stage};
use adverb_core::effects::{Effects, LoadOptions};
use adverb_core::host::HostOptions;
use adverb_motion::robot::RobotProfile;
use adverb_motion::{Channel, Motion};

// The same allocator as the `adverb` binary, for the native and the WebAssembly runs alike.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

type Native = fn(&Params, Motion) -> Result<Motion, String>;

/// An effect id, its native `apply`, and the `key=value` parameters it is measured with.
type Case = (&'static str, Native, Vec<(&'static str, &'static str)>);

/// The plugins with the parameters they are measured with (ordinary, non-trivial settings).
fn cases() -> Vec<Case> {
    vec![
        (
            "kb-interp",
            kb_interp::run,
            vec![("steps", "7"), ("tension", "0.3")],
        ),
        ("resample", resample::run, vec![("rate", "0.7")]),
        ("multires", multires::run, vec![("gains", "1,1.4,1.4,1.2")]),
        // Six bands shaped (damp the finest, raise the middle): more filtering per sample.
        (
            "multires",
            multires::run,
            vec![("gains", "0.8,1.2,1.4,1.4,1.3,1.2")],
        ),
        (
            "waveshape",
            waveshape::run,
            vec![("table", "-1:-1,-0.3:-0.6,0.3:0.6,1:1")],
        ),
        ("posture", posture::run, vec![("weight", "0.8")]),
        (
            "displace",
            displace::run,
            vec![("points", "10:5,40:-5,80:8")],
        ),
        (
            "timewarp",
            timewarp::run,
            vec![("table", "0:0,0.6:0.33,1:1")],
        ),
        ("passthrough", passthrough::run, vec![]),
    ]
}

/// A deterministic motion of `channels` x `frames`, joint-like: slow sines plus detail.
fn motion(channels: usize, frames: usize) -> Motion {
    let channels = (0..channels)
        .map(|c| {
            let samples = (0..frames)
                .map(|i| {
                    let t = i as f32 / 20.0;
                    90.0 + 40.0 * (0.7 * t + c as f32).sin()
                        + 6.0 * (5.3 * t + 0.5 * c as f32).sin()
                })
                .collect();
            Channel::new(format!("ch{c}"), samples)
        })
        .collect();
    Motion::new(20.0, channels)
}

/// Median time per call over `rounds` rounds, each long enough to be measured.
fn time(quick: bool, mut f: impl FnMut()) -> Duration {
    f();
    let start = Instant::now();
    let mut per_round = 1u32;
    while start.elapsed() < Duration::from_millis(if quick { 5 } else { 40 }) {
        f();
        per_round += 1;
    }
    let rounds = if quick { 3 } else { 9 };
    let mut samples: Vec<Duration> = (0..rounds)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..per_round {
                f();
            }
            t.elapsed() / per_round
        })
        .collect();
    samples.sort();
    samples[rounds / 2]
}

fn us(d: Duration) -> String {
    format!("{:.1}", d.as_secs_f64() * 1e6)
}

fn params(effects: &Effects, id: &str, given: &[(&str, &str)], channels: usize) -> Params {
    let spec = effects.spec(id).unwrap();
    let mut values: Vec<(&str, adverb_core::Value)> = given
        .iter()
        .map(|(k, v)| (*k, spec.parse_value(k, v).unwrap()))
        .collect();
    if id == "posture" {
        let offsets = (0..channels).map(|c| (c % 7) as f64 - 3.0).collect();
        values.push(("offsets", adverb_core::Value::FloatList(offsets)));
    }
    spec.resolve(values).unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    // `cargo bench` passes `--bench`; any other word that is not a flag selects plugins.
    let only: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    let cache = tempfile::tempdir().unwrap();
    let options = LoadOptions {
        host: HostOptions {
            cache_dir: Some(cache.path().to_path_buf()),
            ..HostOptions::default()
        },
        ..LoadOptions::default()
    };

    // Start-up: load every shipped spec and plugin, first with an empty cache, then warm.
    let started = Instant::now();
    let (effects, errors) = Effects::load(&options);
    let cold = started.elapsed();
    assert!(errors.is_empty(), "{errors:?}");
    let warm = time(quick, || {
        black_box(Effects::load(&options));
    });
    let plugins = effects.plugins().len();

    println!("## Plugins: WebAssembly (fuel on) vs native, same crate\n");
    println!("| plugin | size (channels x frames) | native µs | wasm µs | ratio |");
    println!("|---|---|---:|---:|---:|");
    let mut worst_large: f64 = 0.0;
    let selected = cases()
        .into_iter()
        .filter(|(id, ..)| only.is_empty() || only.iter().any(|w| id.contains(w.as_str())));
    for (id, native, given) in selected {
        for (channels, frames) in [(17, 100), (17, 1000), (24, 10_000)] {
            let m = motion(channels, frames);
            let p = params(&effects, id, &given, channels);
            let plugin = effects.get(id).unwrap();
            let t_native = time(quick, || {
                black_box(native(&p, m.clone()).unwrap());
            });
            let t_wasm = time(quick, || {
                let mut m = m.clone();
                effects.host().apply(plugin, &p, &mut m).unwrap();
                black_box(m);
            });
            let ratio = t_wasm.as_secs_f64() / t_native.as_secs_f64();
            if frames == 10_000 && id != "passthrough" {
                worst_large = worst_large.max(ratio);
            }
            let label = match given.first() {
                Some(("gains", g)) => format!("{id} (gains {g})"),
                _ => id.to_string(),
            };
            println!(
                "| {label} | {channels} x {frames} | {} | {} | {ratio:.2} |",
                us(t_native),
                us(t_wasm)
            );
        }
    }
    println!(
        "\nworst ratio at 24 x 10000 over the effects (passthrough aside): {worst_large:.2}\n"
    );
    if !only.is_empty() {
        return;
    }

    println!("## Start-up: load all {plugins} shipped plugins\n");
    println!("| cache | ms |\n|---|---:|");
    println!(
        "| cold (compile, write cache) | {:.1} |",
        cold.as_secs_f64() * 1e3
    );
    println!("| warm (read cache) | {:.1} |", warm.as_secs_f64() * 1e3);
    println!(
        "\nratio cold / warm: {:.1}\n",
        cold.as_secs_f64() / warm.as_secs_f64()
    );

    thesis_chain(&effects, quick);
}

/// kb-interp → resample → multires → posture, in adverb and in NumPy, on the same CSV.
fn thesis_chain(effects: &Effects, quick: bool) {
    let robot = RobotProfile::khr1();
    let keys = 1000;
    let channels: Vec<Channel> = robot
        .joints
        .iter()
        .enumerate()
        .map(|(c, j)| {
            let home = robot.home[j.slot];
            let samples = (0..keys)
                .map(|i| home + 20.0 * ((i as f32) * 0.37 + c as f32).sin())
                .collect();
            Channel::new(j.name.clone(), samples)
        })
        .collect();
    let input = Motion::new(20.0, channels);
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("input.csv");
    std::fs::write(&csv, adverb_motion::formats::csv::write(&input)).unwrap();

    let stage = |id: &str, words: &[&str]| -> Stage {
        let mut all = vec![id.to_string()];
        all.extend(words.iter().map(|w| w.to_string()));
        Chain::stage_from_args(&all, effects).unwrap()
    };
    let chain = Chain {
        stages: vec![
            stage("kb-interp", &["steps=7", "tension=0.3"]),
            stage("resample", &["rate=2"]),
            stage("multires", &["gains=1,1.4,1.4,1.2"]),
            stage("posture", &["posture=tired", "weight=0.8"]),
        ],
    };
    let t_adverb = time(quick, || {
        let run = chain.run(effects, input.clone(), Some(&robot));
        assert!(run.failures.is_empty(), "{:?}", run.failures);
        black_box(run);
    });
    let out = chain.run(effects, input.clone(), Some(&robot)).motion;
    // Where the time goes: each stage alone, on the motion it sees in the chain.
    let mut stage_input = input.clone();
    let mut stage_times = Vec::new();
    for stage in &chain.stages {
        let plugin = effects.get(&stage.effect).unwrap();
        let params = stage
            .params_for(&stage_input, Some(&robot))
            .unwrap()
            .into_owned();
        let t = time(quick, || {
            let mut m = stage_input.clone();
            effects.host().apply(plugin, &params, &mut m).unwrap();
            black_box(m);
        });
        effects
            .host()
            .apply(plugin, &params, &mut stage_input)
            .unwrap();
        stage_times.push((stage.effect.clone(), t, stage_input.frames()));
    }

    println!(
        "## The thesis chain (kb-interp steps 7 → resample 2 → multires → posture tired), 17 x {keys} keyframes → {} frames\n",
        out.frames()
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/reference/bench_chain.py");
    let rounds = if quick { "3" } else { "15" };
    let numpy = Command::new("python3")
        .arg(&script)
        .arg(&csv)
        .arg(rounds)
        .output();
    match numpy {
        Ok(o) if o.status.success() => {
            let text = String::from_utf8_lossy(&o.stdout);
            let secs: f64 = text.trim().parse().expect("bench_chain.py prints seconds");
            println!("| implementation | ms per run |\n|---|---:|");
            println!(
                "| adverb (WebAssembly plugins, fuel on, limits) | {:.2} |",
                t_adverb.as_secs_f64() * 1e3
            );
            println!(
                "| NumPy reference (tests/reference/effects.py) | {:.2} |",
                secs * 1e3
            );
            println!(
                "\nadverb is {:.1}x faster than NumPy\n",
                secs / t_adverb.as_secs_f64()
            );
            println!("| stage (adverb, alone) | frames out | ms |\n|---|---:|---:|");
            for (id, t, frames) in &stage_times {
                println!("| {id} | {frames} | {:.3} |", t.as_secs_f64() * 1e3);
            }
        }
        Ok(o) => println!(
            "NumPy reference failed (pip install -r tests/reference/requirements.txt?): {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => println!("NumPy reference not run: {e}"),
    }
}
