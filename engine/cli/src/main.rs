//! The `adverb` command: apply effect chains to motions, list effects, plot, run golden cases,
//! and drive the robot (or its simulator).

mod commands;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Args, Parser, Subcommand};

use adverb_motion::formats::Format;
use commands::author::Template;
use commands::effects::EffectOptions;
use commands::motion::RunArgs;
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

/// Options every command takes.
#[derive(Args)]
struct Global {
    #[command(flatten)]
    effects: EffectOptions,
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
        #[arg(short, long, value_name = "FILE", required_unless_present = "save")]
        output: Option<PathBuf>,
        /// Save the result by name in the data folder (`motions/NAME.csv`, adverb CSV): `adverb
        /// chat`'s PLAY, the rules, the studio and `--chain`-free commands then know it by name.
        #[arg(long, value_name = "NAME")]
        save: Option<String>,
        /// With --save, replace a saved motion of that name.
        #[arg(long, requires = "save")]
        force: bool,
        /// With --save, the data folder [default: $ADVERB_DATA_DIR, else ~/.local/share/adverb].
        #[arg(long, value_name = "DIR", requires = "save")]
        data: Option<PathBuf>,
        /// The output format, when the extension does not say (h2h must be asked for).
        #[arg(long, value_name = "FORMAT", value_parser = commands::choice(&Format::ALL, Format::name, Format::summary))]
        to: Option<Format>,
        /// The BVH file whose hierarchy a .bvh output gets, when the input is not BVH.
        #[arg(long, value_name = "BVH")]
        skeleton: Option<PathBuf>,
        /// Write a .scr output in the upload form for board motion N (0..39) instead of the
        /// streaming form (`pos set …` + `wait`).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(0..40))]
        scr_upload: Option<u8>,
    },
    /// List the loaded effects with their parameters.
    Effects,
    /// Check effect plugins as the bundled ones are checked: defaults in range, every
    /// parameter's range corners accepted, deterministic, channels and rate kept and no NaN on
    /// the bundled motions and the edge cases, the sandbox headroom, and their golden cases.
    Check {
        /// Spec files or folders of them (a plugin's own folder); their specs replace loaded
        /// effects of the same id [default: every loaded effect].
        paths: Vec<PathBuf>,
        /// Where the golden cases are (a folder of cases, or of `<id>/` folders) [default:
        /// `golden/` beside each spec, else tests/golden/<id>/].
        #[arg(long, value_name = "DIR")]
        golden: Option<PathBuf>,
        /// Build and check again after every save in the plugin folder, printing what changed.
        #[arg(long)]
        watch: bool,
        /// The robot the effects run on: its own motions (a robot file's) are the ones checked,
        /// and its profile fills the postures and mirror maps.
        #[arg(long, default_value = "khr1")]
        robot: String,
    },
    /// Make a new effect plugin: a crate with its spec, a commented `apply`, an identity and a
    /// hand-worked golden case, ready for `adverb check`.
    ///
    /// Inside the adverb repository it becomes `plugins/ID` (built into adverb), its spec
    /// `effect-specs/ID.toml` and its cases `tests/golden/ID/`; elsewhere (or with --dir) one
    /// folder holds it all, with its own toolchain file and build profile.
    New {
        /// The effect id: lowercase letters, digits and `-`.
        id: String,
        /// The folder to make [default: ./ID, or plugins/ID inside the adverb repository].
        #[arg(long, value_name = "DIR")]
        dir: Option<PathBuf>,
        /// What the new effect starts from.
        #[arg(long, value_name = "KIND", default_value = "gain",
              value_parser = commands::choice(&Template::ALL, Template::name, Template::summary))]
        template: Template,
    },
    /// Install an effect plugin for every command: builds the plugin crate in DIR (or takes the
    /// spec file DIR names, with its built wasm), checks that it loads, and copies its spec and
    /// wasm into $ADVERB_EFFECTS_DIR (else the data folder's `effects/`). Every command then
    /// loads it after the bundled effects, with no --specs.
    Install {
        /// The plugin's folder (the one `adverb new` made), or its spec file. A bundled id is
        /// refused unless --allow-override (then it replaces the bundled effect everywhere).
        #[arg(default_value = ".")]
        dir: PathBuf,
    },
    /// Remove an installed effect (`adverb effects` says which are installed, and where).
    Uninstall {
        /// The effect id.
        id: String,
    },
    /// Build a plugin crate (one `adverb new` made) to WebAssembly, as adverb's own plugins are
    /// built, so `check`, `golden` and `--specs` load the new build.
    Build {
        /// The plugin's folder.
        #[arg(default_value = ".")]
        dir: PathBuf,
    },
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
        /// For each failing case, write what the chain gave (`actual.csv`) and expected against
        /// actual per differing channel (`expected-vs-actual.svg`) into DIR/<case>/.
        #[arg(long, value_name = "DIR")]
        write_actual: Option<PathBuf>,
        /// First write each case's expected.csv with SCRIPT, the effect worked in NumPy
        /// (`effect(samples, times, params, names)`), independently of the plugin; `adverb new`
        /// makes one (`reference.py`). Python 3 with NumPy, or $ADVERB_PYTHON.
        #[arg(long, value_name = "SCRIPT")]
        from_python: Option<PathBuf>,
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
    /// Judge whether the robot stays standing: the centre of mass and the zero-moment point of
    /// the result, as the robot plays it, against the support polygon of its soles.
    ///
    /// Prints the worst static margin (the centre of mass's projection) and the worst dynamic
    /// margin (the zero-moment point, from the whole body's accelerations), each with its frame,
    /// second and nearest edge (toe, heel, inner, outer); positive is inside. Needs a robot
    /// whose URDF has link masses and whose robot file has [[foot]] soles (docs/balance.md).
    Balance {
        #[command(flatten)]
        run: RunArgs,
        /// Write one row a frame: time_s, com_x/y/z (root frame, metres), com_ground_x/y,
        /// zmp_x/y (ground frame: x forward, y left), com_margin_m, zmp_margin_m, their edges and
        /// the feet on the ground.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
        /// Draw the support polygon from above with the COM and ZMP paths, coloured by margin
        /// (SVG).
        #[arg(short, long, value_name = "FILE")]
        output: Option<PathBuf>,
    },
    /// Print every link's position at one frame of a motion, as CSV (link,x,y,z, metres): the
    /// robot's forward kinematics, to check against another URDF library.
    ///
    /// A URDF robot's links are given in its root link's frame, each joint at its channel's
    /// value (degrees; metres for a prismatic joint) and at 0 where the motion has none. A
    /// robot profile gives its limbs' points (base, each joint's frame, tip) in its body frame.
    Kinematics {
        /// The motion (.csv, .h2h.csv, .scr or .bvh).
        input: PathBuf,
        /// The robot: a bundled URDF robot (poppy-humanoid), a .urdf file, or a robot profile
        /// (khr1, a .toml file).
        #[arg(long, default_value = "khr1")]
        robot: String,
        /// The frame, counted from 0.
        #[arg(long, default_value_t = 0, value_name = "N")]
        frame: usize,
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
        /// Send a motion whose zero-moment point leaves the support polygon to a real port all
        /// the same (by default it is refused there; `--port sim` only warns, since a simulator
        /// cannot fall).
        #[arg(long)]
        allow_unbalanced: bool,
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
    /// The motions known by name: the bundled ones, and those saved in the data folder
    /// (`adverb apply … --save NAME`).
    Motions {
        /// The data folder [default: $ADVERB_DATA_DIR, else ~/.local/share/adverb].
        #[arg(long, value_name = "DIR")]
        data: Option<PathBuf>,
    },
    /// Chains kept by name in the data folder: save, list, show, rename, delete; `--chain NAME`
    /// runs one.
    Preset {
        #[command(subcommand)]
        command: commands::preset::PresetCommand,
    },
    /// Talk to the AIML chatbot, or replay a transcript of inputs.
    Aiml {
        #[command(subcommand)]
        command: commands::aiml::AimlCommand,
    },
    /// Run sentences through the interaction rules: which rules fire, the new state, the motion
    /// and its chain.
    Explain(commands::explain::ExplainArgs),
    /// Run conversation tests of a personality: sentences and silences said to the rules and
    /// the AIML together, and what must hold after each turn.
    ///
    /// Exit status: 0 when every test passes, 1 when one fails or a file cannot be read.
    TestRules(commands::test_rules::TestRulesArgs),
    /// The remembered conversations: each turn's words, the robot's state, motion and chain;
    /// with -o, a chart of intensity per emotion and the heartbeat over the turns.
    History(commands::history::HistoryArgs),
    /// Detect, enrol and recognise faces (OpenCV).
    #[cfg(feature = "vision")]
    Faces {
        #[command(flatten)]
        detect: commands::faces::DetectArgs,
        #[command(subcommand)]
        command: commands::faces::FacesCommand,
    },
    /// Serve the studio: a local web page to pick a motion, build its chain from its effects'
    /// controls, watch the signals and the robot change, talk to the robot and play the result.
    ///
    /// Prints the page's address (first line of stdout) and serves until Ctrl-C. It listens on
    /// loopback by default; any other --listen needs the token printed in the address.
    Studio(Box<commands::studio::StudioArgs>),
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

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Runs one command. Effects are loaded only by the commands that run them.
fn run(cli: Cli) -> Result<ExitCode> {
    let effects = || cli.global.effects.load();
    let done = |r: Result<()>| r.map(|()| ExitCode::SUCCESS);
    match &cli.command {
        Command::Apply {
            run,
            output,
            save,
            force,
            data,
            to,
            skeleton,
            scr_upload,
        } => {
            if let Some(data) = data {
                adverb_limits::set_data_dir(data.clone());
            }
            commands::motion::apply(
                run,
                output.as_deref(),
                save.as_deref().map(|name| (name, *force)),
                *to,
                skeleton.as_deref(),
                *scr_upload,
                &effects()?,
            )
        }
        Command::Plot {
            run,
            channels,
            output,
        } => commands::motion::plot(run, channels.as_deref(), output, &effects()?),
        Command::Figure {
            run,
            frames,
            output,
        } => commands::motion::figure(run, frames.as_deref(), output, &effects()?),
        Command::Kinematics {
            input,
            robot,
            frame,
        } => commands::kinematics::kinematics(input, robot, *frame),
        Command::Balance { run, csv, output } => {
            commands::motion::balance(run, csv.as_deref(), output.as_deref(), &effects()?)
        }
        Command::Play {
            run,
            port,
            speed,
            rate_hz,
            allow_unbalanced,
        } => commands::motion::play(run, port, *speed, *rate_hz, *allow_unbalanced, &effects()?),
        Command::Effects => {
            commands::effects::list(&effects()?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Check {
            paths,
            golden,
            watch,
            robot,
        } => commands::effects::check(paths, golden.as_deref(), *watch, robot, &cli.global.effects),
        Command::New { id, dir, template } => {
            commands::author::new(id, dir.as_deref(), *template, &effects()?)
        }
        Command::Install { dir } => commands::install::install(dir, &cli.global.effects),
        Command::Uninstall { id } => commands::install::uninstall(id),
        Command::Build { dir } => commands::author::build(dir),
        Command::Golden {
            dir,
            write_actual,
            from_python,
        } => {
            let effects = match from_python {
                // The plugin beside the script is loaded, so its cases' chains can name it.
                Some(script) => {
                    let folder = script.parent().filter(|p| !p.as_os_str().is_empty());
                    let folder = folder.unwrap_or(std::path::Path::new(".")).to_path_buf();
                    if commands::author::is_plugin_crate(&folder) {
                        commands::author::build_quietly(&folder, true)?;
                    }
                    let effects = cli.global.effects.load_with(&[folder], true)?;
                    commands::effects::expect_from_python(dir, script, &effects)?;
                    effects
                }
                None => effects()?,
            };
            commands::effects::golden(dir, write_actual.as_deref(), &effects)
        }
        Command::Chat(args) => commands::chat::chat(args, &effects()?),
        Command::Studio(args) => commands::studio::studio(args, &effects()?),
        Command::Explain(args) => done(commands::explain::explain(args, &effects()?)),
        Command::TestRules(args) => done(commands::test_rules::test_rules(args, &effects()?)),
        Command::History(args) => done(commands::history::history(args)),
        Command::Experiment { command } => done(commands::chat::experiment(command)),
        Command::Aiml { command } => done(commands::aiml::aiml(command)),
        Command::Motions { data } => done(commands::motion::motions(data.as_deref())),
        Command::Preset { command } => done(commands::preset::preset(command, &effects()?)),
        #[cfg(feature = "vision")]
        Command::Faces { detect, command } => done(commands::faces::faces(detect, command)),
        Command::Sim { robot, sim } => commands::robot::sim(robot, sim),
        Command::Robot {
            robot,
            port,
            action,
        } => done(commands::robot::robot(robot, port, action)),
    }
}
