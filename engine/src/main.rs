//! The `adverb` command: apply effect chains to motions, list effects, plot, run golden cases,
//! and drive the robot (or its simulator).

mod commands;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand};

use adverb::chain::{Chain, ChainRun};
use adverb::effects::{Effects, LoadOptions};
use adverb::formats::{self, Format, bvh};
use adverb::host::HostOptions;
use adverb::robot::RobotProfile;
use adverb::{Motion, figure, golden, plot};
use commands::robot::{PortArgs, RobotAction, SimArgs};

// mimalloc keeps freed memory for reuse: glibc's malloc returned it to the kernel and took page
// faults again on every plugin call, for motions of a few hundred KiB (measured: 2x on a 17 x
// 8000 passthrough).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Expressive motion for a small humanoid robot: keyframe motions (verbs) through chains of
/// sandboxed WebAssembly effects (adverbs).
#[derive(Parser)]
#[command(name = "adverb", version, about, long_about = None)]
struct Cli {
    #[command(flatten)]
    global: Global,
    #[command(subcommand)]
    command: Command,
}

#[derive(Args)]
struct Global {
    /// Also load the effect specs (*.toml) in DIR, or the one spec file DIR names; a spec here
    /// replaces a bundled one of the same id. Its `wasm` path is relative to the spec file.
    #[arg(long, value_name = "DIR", global = true)]
    specs: Vec<PathBuf>,
    /// Where compiled plugins are cached [default: $ADVERB_CACHE_DIR, else ~/.cache/adverb].
    #[arg(long, value_name = "DIR", global = true)]
    cache_dir: Option<PathBuf>,
    /// Compile plugins every time instead of using the cache.
    #[arg(long, global = true)]
    no_cache: bool,
    /// The memory cap of each plugin call, in MiB.
    #[arg(long, value_name = "MIB", default_value_t = 64, global = true)]
    memory_mib: usize,
}

#[derive(Subcommand)]
enum Command {
    /// Run a motion through effects and write the result.
    ///
    /// Exit status: 0 on success, 1 on an error (nothing written), 2 when the result was written
    /// but a stage failed and was skipped.
    Apply {
        #[command(flatten)]
        run: RunArgs,
        /// The output file; its extension picks the format (.csv adverb CSV, .scr, .bvh).
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
        /// The output format, when the extension does not say (h2h must be asked for).
        #[arg(long, value_name = "FORMAT")]
        to: Option<Format>,
        /// The BVH file whose hierarchy a .bvh output gets, when the input is not BVH.
        #[arg(long, value_name = "BVH")]
        skeleton: Option<PathBuf>,
    },
    /// List the loaded effects with their parameters.
    Effects,
    /// Plot a motion before and after effects, one panel per channel, as SVG.
    Plot {
        #[command(flatten)]
        run: RunArgs,
        /// Only these channels (comma-separated).
        #[arg(long, value_delimiter = ',', value_name = "A,B")]
        channels: Option<Vec<String>>,
        /// The SVG file to write.
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
    },
    /// Run golden-signal cases and print a pass/fail line for each.
    Golden {
        /// A folder of cases (searched recursively for folders with a chain.toml).
        #[arg(default_value = "tests/golden")]
        dir: PathBuf,
    },
    /// Draw the robot's pose at some frames as a stick figure (front and side views), SVG.
    Figure {
        #[command(flatten)]
        run: RunArgs,
        /// The frames to draw (comma-separated) [default: six spread over the motion].
        #[arg(long, value_delimiter = ',', value_name = "F,F")]
        frames: Option<Vec<usize>>,
        /// The SVG file to write.
        #[arg(short, long, value_name = "FILE")]
        output: PathBuf,
    },
    /// Run a motion through effects and stream it to the robot (or `--port sim`).
    ///
    /// The result is clamped to the joint limits, each frame's change is held to the robot's
    /// max velocity starting from the pose the robot reports, and frames go out on a
    /// deadline-based clock. Ctrl-C stops and the robot holds its pose. Prints the timing
    /// (frames, mean period, p50/p99 lateness) at the end.
    Play {
        #[command(flatten)]
        run: RunArgs,
        #[command(flatten)]
        port: PortArgs,
        /// The RCB-1 speed byte for every frame, 0 (fastest) ..= 7 [default: the motion's speed
        /// column, else 4].
        #[arg(long, value_name = "0-7")]
        speed: Option<u8>,
        /// Play at this frame rate instead of the motion's own.
        #[arg(long, value_name = "R")]
        rate_hz: Option<f64>,
    },
    /// Talk with the robot: dialogue, emotions and expressive motion, on the simulated KHR-1 by
    /// default.
    ///
    /// Each line you type goes to the chatbot and the interaction rules; the reply is printed
    /// (and spoken with --speak), and the motion the rules choose runs through its adverb chain
    /// and plays on the robot while you type the next line. A state line follows each turn.
    /// Reserved commands: SHOW STATE, HIDE STATE, SET MOOD <physical>, SET EMOTION <e> <i>,
    /// PLAY <motion>, QUIT. Lines can be piped in for a scripted session.
    Chat(Box<commands::chat::ChatArgs>),
    /// Experiment logs: `adverb experiment report FILE`.
    Experiment {
        #[command(subcommand)]
        command: commands::chat::ExperimentCommand,
    },
    /// Talk to the AIML chatbot, or replay a transcript of inputs.
    Aiml {
        #[command(subcommand)]
        command: commands::aiml::AimlCommand,
    },
    /// Run sentences through the interaction rules: which rules fire, the new state, the motion
    /// and its chain.
    Explain(commands::explain::ExplainArgs),
    /// Detect, enrol and recognise faces (OpenCV).
    #[cfg(feature = "vision")]
    Faces {
        #[command(flatten)]
        detect: commands::faces::DetectArgs,
        #[command(subcommand)]
        command: commands::faces::FacesCommand,
    },
    /// Emulate the KHR-1's two RCB-1 boards on a pseudo-terminal until Ctrl-C.
    ///
    /// Prints the device path (first line of stdout) for `--port`.
    Sim {
        /// The robot profile whose home pose the boards start in.
        #[arg(long, default_value = "khr1")]
        robot: String,
        #[command(flatten)]
        sim: SimArgs,
    },
    /// Talk to the robot's boards: read poses, trims, store and play motions.
    Robot {
        /// The robot profile (channel map, boards).
        #[arg(long, default_value = "khr1")]
        robot: String,
        #[command(flatten)]
        port: PortArgs,
        #[command(subcommand)]
        action: RobotAction,
    },
}

#[derive(Args)]
struct RunArgs {
    /// The input motion.
    input: PathBuf,
    /// The input format [default: from the extension; .csv is adverb CSV].
    #[arg(long, value_name = "FORMAT")]
    from: Option<Format>,
    /// The robot profile: a bundled name or a path to a .toml profile. Its joint limits clamp the
    /// result; H2H and .scr files are read through its channel map.
    #[arg(long, default_value = "khr1")]
    robot: String,
    /// A chain file of [[stage]] tables; its stages run before any --effect.
    #[arg(long, value_name = "FILE")]
    chain: Option<PathBuf>,
    /// An effect stage: its id, then key=value params (lists comma-separated: gains=1,1.5).
    /// Repeat for more stages; they run in order.
    #[arg(long, num_args = 1.., value_names = ["ID", "KEY=VALUE"])]
    effect: Vec<String>,
    /// The --effect words grouped per occurrence (clap's derive flattens them; see `main`).
    #[arg(skip)]
    stages: Vec<Vec<String>>,
}

fn main() -> ExitCode {
    let matches = Cli::command().get_matches();
    let mut cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    // Each `--effect ID k=v ...` is one stage: regroup the words by occurrence.
    if let Some((_, sub)) = matches.subcommand()
        && let Ok(Some(groups)) = sub.try_get_occurrences::<String>("effect")
    {
        let stages = groups.map(|g| g.cloned().collect()).collect();
        match &mut cli.command {
            Command::Apply { run, .. }
            | Command::Plot { run, .. }
            | Command::Play { run, .. }
            | Command::Figure { run, .. } => run.stages = stages,
            Command::Effects
            | Command::Golden { .. }
            | Command::Sim { .. }
            | Command::Robot { .. }
            | Command::Explain(_)
            | Command::Chat(_)
            | Command::Experiment { .. }
            | Command::Aiml { .. } => {}
            #[cfg(feature = "vision")]
            Command::Faces { .. } => {}
        }
    }
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    // The commands that run no effects do not load them.
    match &cli.command {
        Command::Sim { robot, sim } => {
            commands::robot::sim(robot, sim)?;
            return Ok(ExitCode::SUCCESS);
        }
        Command::Robot {
            robot,
            port,
            action,
        } => {
            commands::robot::robot(robot, port, action)?;
            return Ok(ExitCode::SUCCESS);
        }
        Command::Aiml { command } => {
            commands::aiml::aiml(command)?;
            return Ok(ExitCode::SUCCESS);
        }
        Command::Experiment { command } => {
            commands::chat::experiment(command)?;
            return Ok(ExitCode::SUCCESS);
        }
        #[cfg(feature = "vision")]
        Command::Faces { detect, command } => {
            commands::faces::faces(detect, command)?;
            return Ok(ExitCode::SUCCESS);
        }
        _ => {}
    }
    let effects = load_effects(&cli.global);
    match cli.command {
        Command::Sim { .. }
        | Command::Robot { .. }
        | Command::Aiml { .. }
        | Command::Experiment { .. } => {
            unreachable!("handled above")
        }
        Command::Chat(args) => commands::chat::chat(&args, &effects),
        #[cfg(feature = "vision")]
        Command::Faces { .. } => unreachable!("handled above"),
        Command::Explain(args) => {
            commands::explain::explain(&args, &effects)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Figure {
            run,
            frames,
            output,
        } => {
            let (loaded, robot) = read_input(&run)?;
            let result = run_chain(&effects, &run, loaded.motion, &robot)?;
            let frames = frames.unwrap_or_else(|| figure::spread(result.motion.frames(), 6));
            figure::figure(&result.motion, &robot, &frames, &output)?;
            println!("wrote {} ({} frames)", output.display(), frames.len());
            Ok(status(&result))
        }
        Command::Play {
            run,
            port,
            speed,
            rate_hz,
        } => {
            let (loaded, robot) = read_input(&run)?;
            let result = run_chain(&effects, &run, loaded.motion, &robot)?;
            if !commands::robot::play(&result.motion, &robot, &port, speed, rate_hz)? {
                // Interrupted by Ctrl-C: the shell's convention for SIGINT.
                return Ok(ExitCode::from(130));
            }
            Ok(status(&result))
        }
        Command::Apply {
            run,
            output,
            to,
            skeleton,
        } => {
            let (loaded, robot) = read_input(&run)?;
            let result = run_chain(&effects, &run, loaded.motion, &robot)?;
            let format = match to {
                Some(f) => f,
                None => Format::from_path(&output).with_context(|| {
                    format!(
                        "{}: say the output format with --to (csv, h2h, scr, bvh)",
                        output.display()
                    )
                })?,
            };
            let skeleton = match skeleton {
                Some(path) => Some(
                    formats::read(&path, Format::Bvh, &robot)?
                        .skeleton
                        .expect("a BVH read has a skeleton"),
                ),
                None => loaded.skeleton,
            };
            let text = match format {
                Format::Csv => formats::csv::write(&result.motion),
                Format::H2h => formats::h2h::write(&result.motion, &robot, &output)?,
                Format::Scr => formats::scr::write(&result.motion, &robot, 0, &output)?,
                Format::Bvh => {
                    let Some(skeleton) = skeleton else {
                        bail!(
                            "{}: BVH output needs a hierarchy: read a BVH, or give --skeleton FILE.bvh",
                            output.display()
                        );
                    };
                    bvh::write(&skeleton, &result.motion, &output)?
                }
            };
            std::fs::write(&output, text)
                .with_context(|| format!("writing {}", output.display()))?;
            eprintln!(
                "wrote {} ({} channels, {} frames @ {} Hz)",
                output.display(),
                result.motion.channels.len(),
                result.motion.frames(),
                result.motion.rate_hz
            );
            Ok(status(&result))
        }
        Command::Effects => {
            print_effects(&effects);
            Ok(ExitCode::SUCCESS)
        }
        Command::Plot {
            run,
            channels,
            output,
        } => {
            let (loaded, robot) = read_input(&run)?;
            let result = run_chain(&effects, &run, loaded.motion.clone(), &robot)?;
            plot::plot(&loaded.motion, &result.motion, channels.as_deref(), &output)?;
            eprintln!("wrote {}", output.display());
            Ok(status(&result))
        }
        Command::Golden { dir } => {
            if !dir.is_dir() {
                bail!("{}: no such folder of golden cases", dir.display());
            }
            let summary = golden::run_all(&effects, &dir, |case| match &case.failure {
                None => println!("PASS {}", case.name),
                Some(report) => {
                    println!("FAIL {}", case.name);
                    for line in report.lines() {
                        println!("     {line}");
                    }
                }
            })?;
            if summary.cases.is_empty() {
                bail!(
                    "{}: no golden cases (folders with a chain.toml) found",
                    dir.display()
                );
            }
            println!("{} passed, {} failed", summary.passed(), summary.failed());
            Ok(if summary.failed() == 0 {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            })
        }
    }
}

fn load_effects(global: &Global) -> Effects {
    let cache_dir = if global.no_cache {
        None
    } else {
        global
            .cache_dir
            .clone()
            .or_else(HostOptions::default_cache_dir)
    };
    let mut options = LoadOptions {
        spec_dirs: global.specs.clone(),
        ..LoadOptions::default()
    };
    options.host.cache_dir = cache_dir;
    options.host.sandbox.memory_bytes = global.memory_mib << 20;
    let started = Instant::now();
    let (effects, errors) = Effects::load(&options);
    for e in errors {
        eprintln!("warning: effect not loaded: {e}");
    }
    let compiled = effects.plugins().iter().filter(|p| !p.was_cached()).count();
    if compiled > 0 && options.host.cache_dir.is_some() {
        eprintln!(
            "compiled {compiled} plugin(s) in {:.1} s; later runs load them from the cache",
            started.elapsed().as_secs_f64()
        );
    }
    effects
}

fn read_input(run: &RunArgs) -> Result<(formats::Loaded, RobotProfile)> {
    let robot = RobotProfile::resolve(&run.robot)?;
    let format = match run.from {
        Some(f) => f,
        None => Format::from_path(&run.input).with_context(|| {
            format!(
                "{}: say the input format with --from (csv, h2h, scr, bvh)",
                run.input.display()
            )
        })?,
    };
    Ok((formats::read(&run.input, format, &robot)?, robot))
}

fn run_chain(
    effects: &Effects,
    run: &RunArgs,
    motion: Motion,
    robot: &RobotProfile,
) -> Result<ChainRun> {
    let mut chain = match &run.chain {
        Some(path) => Chain::load(path, effects)?,
        None => Chain::default(),
    };
    for words in &run.stages {
        chain.stages.push(Chain::stage_from_args(words, effects)?);
    }
    let result = effects.run(&chain, motion, Some(robot));
    for failure in &result.failures {
        eprintln!("warning: {failure}; stage skipped");
    }
    if result.clamped.total() > 0 {
        eprintln!("note: {}", result.clamped);
    }
    Ok(result)
}

fn status(result: &ChainRun) -> ExitCode {
    if result.failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    }
}

fn print_effects(effects: &Effects) {
    for plugin in effects.plugins() {
        let spec = plugin.spec();
        println!("{} {} — {}", spec.id, plugin.version(), spec.name);
        println!("    {}", spec.description);
        if !spec.qualities.is_empty() {
            println!("    serves: {}", spec.qualities.join(", "));
        }
        if spec.params.is_empty() {
            println!("    no parameters");
        }
        for p in &spec.params {
            let unit = if p.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", p.unit)
            };
            println!(
                "    {:<14} {:<10} {:<24} default {}{unit}",
                p.id,
                p.kind.name(),
                p.kind.range(),
                p.kind.show(&p.default)
            );
            println!("    {:<14} {}", "", p.doc);
        }
        println!();
    }
}
