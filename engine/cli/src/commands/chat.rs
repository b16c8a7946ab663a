//! `adverb chat`: the interactive robot at a prompt (or fed by a pipe), and `adverb experiment
//! report`.

use std::io::{BufRead, IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use std::sync::mpsc::{self, Receiver, Sender};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use adverb_chat::conversation::{Input, LoopOptions, Transcript, converse, speaker};
use adverb_chat::{Chat, ChatOptions, Parts, experiment};
use adverb_cognition::{Memory, Rules, default_data_dir};
use adverb_core::effects::Effects;
use adverb_dialogue::Backend;
use adverb_motion::robot::RobotProfile;
use adverb_robot::driver::DriverOptions;
use adverb_robot::line::RobotPort;
use adverb_robot::performer::Performer;

use super::aiml::BotArgs;
use super::robot::{SimArgs, robot_port};
use super::shutdown::{self, STOP, catch_signals};

/// Where a conversation's robot is (`chat` and `studio`).
#[derive(Args)]
pub struct LineArgs {
    /// The robot's serial device (reopened when it comes back after a loss), or `sim` for the
    /// KHR-1 simulator in this process, as `play --port` takes it [default: sim]. A serial port
    /// is opened only when given here.
    #[arg(long, value_name = "DEV", conflicts_with = "sim")]
    pub port: Option<String>,
    /// Use the in-process KHR-1 simulator (the default; the same as `--port sim`).
    #[arg(long)]
    pub sim: bool,
    /// How long to wait for a board's reply, milliseconds.
    #[arg(long, value_name = "MS", default_value_t = 30)]
    pub timeout_ms: u64,
    #[command(flatten)]
    pub simulator: SimArgs,
}

/// Who the robot talks with, where it is and how it answers (`chat` and `studio`).
#[derive(Args)]
pub struct ConversationArgs {
    #[command(flatten)]
    pub line: LineArgs,
    #[command(flatten)]
    pub bot: BotArgs,
    /// The robot profile.
    #[arg(long, default_value = "khr1")]
    pub robot: String,
    /// The person memory folder (its memory.sqlite; enrolled faces in DIR/faces)
    /// [default: $ADVERB_DATA_DIR, else ~/.local/share/adverb].
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Who is talking, when no camera says.
    #[arg(long, value_name = "NAME", default_value = "guest")]
    pub user: String,
    /// Speak the robot's replies.
    #[arg(long, default_value = "none", value_parser = super::choice(&Backend::ALL, Backend::name, Backend::summary))]
    pub speak: Backend,
}

/// The `chat` command's arguments.
#[derive(Args)]
pub struct ChatArgs {
    #[command(flatten)]
    pub conversation: ConversationArgs,
    /// The interaction rules: a bundled name (`default`) or a rules .toml file.
    #[arg(long, default_value = "default")]
    pub rules: String,
    /// Start with the state line hidden (SHOW STATE shows it).
    #[arg(long)]
    pub hide_state: bool,
    /// Read the next piped line while the motion still plays, each new motion cutting the one
    /// playing short whatever its flow (by default a piped session lets each motion finish
    /// first, as a person waiting for the robot would; a terminal never waits).
    #[arg(long)]
    pub no_wait: bool,
    /// Write the simulator's frame log, each turn's motion (CSV) and a figure of the last
    /// motion (SVG) into DIR.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Experiment mode: the state is hidden, the observer types GUESS <emotion> after a motion,
    /// and every trial is appended to --log.
    #[arg(long, requires = "trial_log")]
    pub experiment: bool,
    /// The experiment's trial log (CSV), appended to.
    #[arg(
        long = "log",
        id = "trial_log",
        value_name = "FILE",
        requires = "experiment"
    )]
    pub trial_log: Option<PathBuf>,
    #[cfg(feature = "vision")]
    #[command(flatten)]
    pub camera: CameraArgs,
}

/// Where the robot's eyes look (the `vision` feature).
#[cfg(feature = "vision")]
#[derive(Args, Clone)]
pub struct CameraArgs {
    /// A camera index.
    #[arg(long, conflicts_with_all = ["video", "faces"])]
    pub camera: Option<i32>,
    /// A video file or image sequence, played at --fps.
    #[arg(long, conflicts_with = "faces")]
    pub video: Option<PathBuf>,
    /// A folder of images in name order, played at --fps.
    #[arg(long, value_name = "DIR")]
    pub faces: Option<PathBuf>,
    /// Frames a second to take from a video or folder (a camera paces itself).
    #[arg(long, default_value_t = 10.0)]
    pub fps: f64,
    /// The Haar cascade [default: $ADVERB_CASCADE, else Debian's opencv-data frontal face].
    #[arg(long, value_name = "XML")]
    pub cascade: Option<PathBuf>,
}

/// `adverb experiment …`
#[derive(Subcommand)]
pub enum ExperimentCommand {
    /// The success rate of a trial log, overall and per emotion, against the thesis's 75 %.
    Report {
        /// A log written by `adverb chat --experiment --log FILE`.
        log: PathBuf,
    },
}

/// Runs `adverb experiment …`.
pub fn experiment(command: &ExperimentCommand) -> Result<()> {
    let ExperimentCommand::Report { log } = command;
    let trials = experiment::read(log)?;
    if trials.is_empty() {
        bail!("{}: no trials", log.display());
    }
    println!("{}", experiment::report(&trials));
    Ok(())
}

/// The line editor's printer: lines that arrive while it shows a prompt go through it.
type Printer = Box<dyn rustyline::ExternalPrinter + Send>;

/// Reads lines on a thread: with history and editing on a terminal (prompting only after the
/// previous turn's output, which `ack` signals), plain lines from a pipe.
fn read_lines(tx: Sender<Input>, ack: Receiver<()>, printer: Sender<Printer>, terminal: bool) {
    if terminal {
        let Ok(mut editor) = rustyline::DefaultEditor::new() else {
            let _ = tx.send(Input::End);
            return;
        };
        if let Ok(p) = editor.create_external_printer() {
            let _ = printer.send(Box::new(p));
        }
        loop {
            match editor.readline("you> ") {
                Ok(line) => {
                    let _ = editor.add_history_entry(line.as_str());
                    if tx.send(Input::Line(line)).is_err() || ack.recv().is_err() {
                        return;
                    }
                }
                // Ctrl-C, Ctrl-D, or a read error: the session ends.
                Err(_) => {
                    let _ = tx.send(Input::End);
                    return;
                }
            }
        }
    }
    for line in std::io::stdin().lock().lines() {
        let Ok(line) = line else { break };
        if tx.send(Input::Line(line)).is_err() || ack.recv().is_err() {
            return;
        }
    }
    let _ = tx.send(Input::End);
}

/// Where the session's lines go: stdout, or through the line editor while it shows a prompt, so
/// a camera event or a lost serial line does not overwrite what is being typed.
struct Screen {
    printer: Option<Printer>,
    /// The reader thread hands the printer over once its editor exists.
    printers: Receiver<Printer>,
    /// The terminal's width, when stdout is one.
    width: Option<usize>,
}

impl Transcript for Screen {
    fn show(&mut self, lines: Vec<String>) {
        if let Ok(p) = self.printers.try_recv() {
            self.printer = Some(p);
        }
        let text = lines.join("\n") + "\n";
        if let Some(p) = &mut self.printer
            && p.print(text.clone()).is_ok()
        {
            return;
        }
        print!("{text}");
        let _ = std::io::stdout().flush();
    }

    fn width(&self) -> Option<usize> {
        self.width
    }
}

/// Loads what a conversation needs, the same way for `chat` and `studio`: the robot profile,
/// the rules (checked against the effects, their warnings printed), the bot and the person
/// memory; connects to the robot and prints what was loaded. The simulator logs its frames
/// into `record` (chat's `--record`) unless `--sim-log` says. Returns the parts and the data
/// folder (the memory, enrolled faces, face models).
pub fn load_parts(
    args: &ConversationArgs,
    rules: &str,
    record: Option<&std::path::Path>,
    effects: &Effects,
    command: &str,
) -> Result<(Parts, PathBuf)> {
    // Saved motions are found by name in this data folder, by the rules and by PLAY.
    if let Some(data) = &args.data {
        adverb_limits::set_data_dir(data.clone());
    }
    let profile = RobotProfile::resolve(&args.robot)?;
    let rules = Rules::resolve(rules)?;
    rules.check_effects(effects)?;
    rules.check_robot(effects, &profile)?;
    for w in &rules.warnings {
        eprintln!("{w}");
    }
    let bot = args.bot.load()?;
    let data = args.data.clone().unwrap_or_else(default_data_dir);
    adverb_limits::private_dir(&data).with_context(|| data.display().to_string())?;
    let memory_file = memory_file(&data);
    let memory = Memory::open(&memory_file)?;
    let line = &args.line;
    let mut port = robot_port(
        line.port.as_deref().unwrap_or("sim"),
        &line.simulator,
        &profile,
    )?;
    if let RobotPort::Sim(config) = &mut port
        && config.log.is_none()
        && let Some(dir) = record
    {
        std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
        config.log = Some(dir.join("sim-log.csv"));
    }
    let simulated = port.is_sim();
    let options = DriverOptions {
        timeout: Duration::from_millis(line.timeout_ms),
        ..DriverOptions::default()
    };
    let performer = Performer::start(port, &profile, options).context("connecting to the robot")?;
    let name = adverb_chat::bot_name(&bot);
    eprintln!(
        "adverb {command}: {name} ({} categories), rules {}, {} on {}, memory {}",
        bot.size(),
        rules.path.display(),
        if simulated {
            format!("{} simulator", profile.name)
        } else {
            profile.name.clone()
        },
        performer.port(),
        memory_file.display()
    );
    let parts = Parts {
        robot: profile,
        bot,
        rules,
        performer,
        memory: Some(memory),
    };
    Ok((parts, data))
}

/// The person memory's file in the data folder `data`.
pub fn memory_file(data: &std::path::Path) -> PathBuf {
    data.join("memory.sqlite")
}

/// Runs `adverb chat`.
pub fn chat(args: &ChatArgs, effects: &Effects) -> Result<ExitCode> {
    let (parts, data) = load_parts(
        &args.conversation,
        &args.rules,
        args.record.as_deref(),
        effects,
        "chat",
    )?;
    eprintln!(
        "type QUIT (or end the input) to finish; SHOW STATE, HIDE STATE, SET MOOD TIRED, PLAY <motion> work at any time{}",
        if args.experiment {
            "; GUESS <emotion> after each motion records what you saw"
        } else {
            ""
        }
    );
    let options = ChatOptions {
        user: args.conversation.user.clone(),
        experiment: args.trial_log.clone().filter(|_| args.experiment),
        record: args.record.clone(),
        hide_state: args.hide_state,
        newest_wins: args.no_wait,
    };
    let (chat, notes) = Chat::new(effects, parts, options);
    let (printer_tx, printers) = mpsc::channel();
    let mut screen = Screen {
        printer: None,
        printers,
        width: terminal_size::terminal_size()
            .map(|(w, _)| usize::from(w.0))
            .filter(|&w| w > 20),
    };
    screen.notes(notes);

    catch_signals();
    let terminal = std::io::stdin().is_terminal();
    let (tx, rx) = mpsc::channel();
    let (ack_tx, ack_rx) = mpsc::channel();
    #[cfg(feature = "vision")]
    let camera = watch(&args.camera, &data, tx.clone());
    std::thread::spawn(move || read_lines(tx, ack_rx, printer_tx, terminal));
    let voice = speaker(args.conversation.speak);
    let options = LoopOptions {
        echo: !terminal,
        wait: !terminal && !args.no_wait,
    };
    let ended = converse(
        chat,
        &rx,
        &ack_tx,
        &mut screen,
        voice.as_ref(),
        &STOP,
        options,
    );
    #[cfg(feature = "vision")]
    if let Some(camera) = camera {
        camera.end();
    }
    eprintln!(
        "session with {} saved in {}",
        ended.person,
        memory_file(&data).display()
    );
    if let Some(s) = ended.summary {
        eprintln!("simulator: {s}");
    }
    Ok(shutdown::status())
}

/// The camera thread, asked to stop by [`Camera::end`].
#[cfg(feature = "vision")]
struct Camera {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<()>,
}

#[cfg(feature = "vision")]
impl Camera {
    /// Stops the thread and waits for it (at most two seconds, for a camera stuck in a read),
    /// so the process never exits while OpenCV is mid-frame.
    fn end(self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        let started = std::time::Instant::now();
        while !self.thread.is_finished() && started.elapsed() < Duration::from_secs(2) {
            std::thread::sleep(Duration::from_millis(10));
        }
        if self.thread.is_finished() {
            let _ = self.thread.join();
        }
    }
}

/// Starts the camera thread: the library's watch loop, its face events (a recognised person
/// before the greeting it causes) into the session's inputs.
#[cfg(feature = "vision")]
fn watch(camera: &CameraArgs, data: &std::path::Path, tx: Sender<Input>) -> Option<Camera> {
    use super::faces::DetectArgs;
    use adverb_vision::{FaceEvent, Preparer, Recogniser, RecogniserConfig, Source, Watch};

    let (source, paced) = match (&camera.camera, &camera.video, &camera.faces) {
        (Some(i), _, _) => (Source::Camera(*i), false),
        (_, Some(v), _) => (Source::Path(v.clone()), true),
        (_, _, Some(d)) => (Source::Path(d.clone()), true),
        _ => return None,
    };
    let detect = DetectArgs {
        cascade: camera.cascade.clone(),
        scale_factor: 1.1,
        min_neighbors: 5,
        min_size: 30,
        downscale: None,
    };
    let data = data.to_path_buf();
    let pace = paced.then(|| Duration::from_secs_f64(1.0 / camera.fps.max(0.1)));
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stopped = stop.clone();
    let thread = std::thread::spawn(move || {
        let fail = |e: String| {
            let _ = tx.send(Input::Note(format!("camera: {e}; going on without it")));
        };
        let mut detector = match detect.detector(true) {
            Ok(d) => d,
            Err(e) => return fail(format!("{e:#}")),
        };
        // Nobody enrolled is fine: faces are still seen, just not named. Any other reason
        // (no models) is said once.
        let recogniser = match Recogniser::train(&data, &RecogniserConfig::default()) {
            Ok(r) => Some(r),
            Err(adverb_vision::VisionError::Empty(_)) => None,
            Err(e) => {
                let _ = tx.send(Input::Note(format!(
                    "camera: {e}; faces are seen but not named"
                )));
                None
            }
        };
        let mut preparer = Preparer::new(detect.cascade.as_deref());
        let watching = Watch {
            source: &source,
            detector: &mut detector,
            recogniser: recogniser.as_ref(),
            preparer: &mut preparer,
            pace,
        };
        let sent = adverb_vision::watch(watching, &stopped, |_, event| {
            let seen = event.to_string();
            let input = match event {
                FaceEvent::Recognised(who) => Input::Recognised(who),
                FaceEvent::Appeared(n) | FaceEvent::CountChanged { to: n, .. } => Input::Faces {
                    count: n,
                    event: seen,
                },
                FaceEvent::Gone => Input::Faces {
                    count: 0,
                    event: seen,
                },
            };
            tx.send(input).is_ok()
        });
        if let Err(e) = sent {
            fail(e.to_string());
        }
    });
    Some(Camera { stop, thread })
}
