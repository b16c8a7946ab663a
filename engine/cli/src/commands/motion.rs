//! The commands that run one chain over one motion file: `apply`, `plot`, `figure` and `play`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::builder::ArgAction;
use clap::{Arg, ArgMatches, Args, FromArgMatches};

use adverb_core::chain::{Chain, ChainRun};
use adverb_core::effects::Effects;
use adverb_motion::formats::{self, Format, bvh};
use adverb_motion::robot::RobotProfile;
use adverb_motion::{figure, plot};

use super::robot::PortArgs;

/// A motion file and the chain to run over it.
#[derive(Args)]
pub struct RunArgs {
    /// The input motion.
    input: PathBuf,
    /// The input format [default: from the extension; .csv is adverb CSV].
    #[arg(long, value_name = "FORMAT", value_parser = super::choice(&Format::ALL, Format::name, Format::summary))]
    from: Option<Format>,
    /// The robot profile: a bundled name or a path to a .toml profile. Its joint limits clamp the
    /// result; H2H and .scr files are read through its channel map.
    #[arg(long, default_value = "khr1")]
    robot: String,
    /// A chain file of [[stage]] tables (`.toml`), or the name of a saved preset (`adverb
    /// preset list`); its stages run before any --effect.
    #[arg(long, value_name = "FILE|PRESET")]
    chain: Option<String>,
    /// Time each frame as a keyframe by the robot profile's model (largest joint change at its
    /// speed byte), as the RCB-1 plays it: for an adverb CSV of keyframes with a `speed` column
    /// and no `duration_s`. H2H and .scr files are always read so.
    #[arg(long)]
    keyframe_timing: bool,
    /// Put a motion capture on the robot first through a retarget map: a bundled name
    /// (mocapbank-khr1) or a .toml path (docs/robots.md). Each mapped joint follows its
    /// capture channel; the other joints hold home.
    #[arg(long, value_name = "MAP")]
    retarget: Option<String>,
    #[command(flatten)]
    effects: EffectStages,
}

/// The `--effect ID KEY=VALUE…` stages, one per occurrence. clap's derive would flatten every
/// occurrence's words into one list and lose where each stage starts, so this type reads the
/// occurrences itself.
#[derive(Debug, Clone, Default)]
pub struct EffectStages(Vec<Vec<String>>);

impl EffectStages {
    /// Each stage's words: the effect id, then `key=value`s.
    pub fn stages(&self) -> &[Vec<String>] {
        &self.0
    }
}

impl FromArgMatches for EffectStages {
    fn from_arg_matches(matches: &ArgMatches) -> Result<Self, clap::Error> {
        let stages = matches
            .get_occurrences::<String>("effect")
            .map(|groups| groups.map(|words| words.cloned().collect()).collect())
            .unwrap_or_default();
        Ok(EffectStages(stages))
    }

    fn update_from_arg_matches(&mut self, matches: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(matches)?;
        Ok(())
    }
}

impl Args for EffectStages {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        cmd.arg(
            Arg::new("effect")
                .long("effect")
                .num_args(1..)
                .value_names(["ID", "KEY=VALUE"])
                .action(ArgAction::Append)
                .help(
                    "An effect stage: its id, then key=value params (lists comma-separated: \
                     gains=1,1.5). Repeat for more stages; they run in order",
                ),
        )
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

impl RunArgs {
    /// Reads the input and its robot profile, runs the chain (file stages, then `--effect`
    /// stages) and reports skipped stages and clamps on stderr.
    fn run(&self, effects: &Effects) -> Result<(formats::Loaded, ChainRun, RobotProfile)> {
        let robot = RobotProfile::resolve(&self.robot)?;
        let text = adverb_limits::read_text(&self.input)
            .map_err(|e| formats::FormatError::io(&self.input, e))?;
        let format = match self.from {
            Some(f) => f,
            None => Format::detect(&self.input, &text).with_context(|| {
                format!(
                    "{}: say the input format with --from (csv, h2h, scr, bvh)",
                    self.input.display()
                )
            })?,
        };
        let mut loaded = formats::parse(&text, &self.input, format, &robot)?;
        for warning in &loaded.warnings {
            eprintln!("warning: {warning}");
        }
        if let Some(map) = &self.retarget {
            let map = adverb_motion::retarget::Retarget::resolve(map)?;
            loaded.motion = map.apply(&loaded.motion, &robot)?;
            loaded.skeleton = None;
        }
        if self.keyframe_timing {
            loaded.motion.durations = Some(robot.keyframe_durations(&loaded.motion));
        }
        let mut chain = match &self.chain {
            Some(chain) => super::preset::resolve_chain(chain, effects)?,
            None => Chain::default(),
        };
        for words in &self.effects.0 {
            chain.stages.push(Chain::stage_from_args(words, effects)?);
        }
        let result = chain.run(effects, loaded.motion.clone(), Some(&robot));
        for failure in &result.failures {
            eprintln!("warning: {failure}; stage skipped");
        }
        if result.clamped.total() > 0 {
            eprintln!("note: {}", result.clamped);
        }
        Ok((loaded, result, robot))
    }
}

/// `adverb motions`: the bundled motions and the saved ones, by name.
pub fn motions(data: Option<&Path>) -> Result<()> {
    if let Some(data) = data {
        adverb_limits::set_data_dir(data.to_path_buf());
    }
    for (file, _) in adverb_motion::bundled::MOTIONS {
        println!("{}\tbundled", file.trim_end_matches(".csv"));
    }
    let dir = formats::saved_motions_dir();
    for name in formats::saved_motions() {
        println!("{name}\tsaved in {}", dir.display());
    }
    Ok(())
}

/// Where `name` is saved in the data folder's `dir` (motions, postures) as `name.csv`
/// ([`adverb_motion::config::saved_path`]).
pub fn saved_file(
    name: &str,
    replace: bool,
    dir: &Path,
    bundled: &[(&str, &str)],
    what: &str,
) -> Result<PathBuf> {
    Ok(adverb_motion::config::saved_path(
        name, "csv", replace, dir, bundled, what,
    )?)
}

/// Writes `text` to `path` in a private folder ([`adverb_motion::config::write_saved`]).
pub fn write_saved(path: &Path, text: &str) -> Result<()> {
    adverb_motion::config::write_saved(path, text).with_context(|| path.display().to_string())
}

/// 0, or 2 when a stage failed and was skipped (the result was still written).
fn status(result: &ChainRun) -> ExitCode {
    if result.failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    }
}

/// `adverb apply`: the chain's result written in the output's format, and/or saved by name in
/// the data folder (`save`: the name, and whether it may replace one).
pub fn apply(
    run: &RunArgs,
    output: Option<&Path>,
    save: Option<(&str, bool)>,
    to: Option<Format>,
    skeleton: Option<&Path>,
    scr_upload: Option<u8>,
    effects: &Effects,
) -> Result<ExitCode> {
    // A bad name is refused before the chain runs.
    let saved = save
        .map(|(name, replace)| {
            let dir = formats::saved_motions_dir();
            saved_file(
                name,
                replace,
                &dir,
                adverb_motion::bundled::MOTIONS,
                "motion",
            )
            .with_context(|| format!("--save {name}"))
        })
        .transpose()?;
    let (loaded, result, robot) = run.run(effects)?;
    // A motion that comes close to falling is worth a line, whatever is written.
    if let Ok(report) = adverb_robot::balance::played(&result.motion, &robot)
        && let Some(warning) = report.warning()
    {
        eprintln!("warning: balance: {warning}");
    }
    if let Some(path) = &saved {
        let text = format!(
            "# Saved by `adverb apply --save` from {}: every command knows it by its name.\n{}",
            run.input.display(),
            formats::csv::write(&result.motion)
        );
        write_saved(path, &text)?;
        eprintln!(
            "saved {} ({} channels, {} frames) as `{}`",
            path.display(),
            result.motion.channels.len(),
            result.motion.frames(),
            save.map_or("", |(n, _)| n)
        );
    }
    let Some(output) = output else {
        return Ok(status(&result));
    };
    let format = match to {
        Some(f) => f,
        None => Format::from_path(output).with_context(|| {
            format!(
                "{}: say the output format with --to (csv, h2h, scr, bvh)",
                output.display()
            )
        })?,
    };
    if scr_upload.is_some() && format != Format::Scr {
        bail!(
            "--scr-upload writes a .scr in the upload form; {} is {} (give a .scr output, or \
             leave --scr-upload out)",
            output.display(),
            format.name()
        );
    }
    let skeleton = match skeleton {
        Some(path) => Some(
            formats::read(path, Format::Bvh, &robot)?
                .skeleton
                .expect("a BVH read has a skeleton"),
        ),
        None => loaded.skeleton,
    };
    let text = match format {
        Format::Csv => formats::csv::write(&result.motion),
        Format::H2h => formats::h2h::write(&result.motion, &robot, output)?,
        Format::Scr => {
            let form = scr_upload.map_or(formats::scr::ScrForm::Stream, |motion_no| {
                formats::scr::ScrForm::Upload { motion_no }
            });
            formats::scr::write(&result.motion, &robot, form, output)?
        }
        Format::Bvh => {
            let Some(skeleton) = skeleton else {
                bail!(
                    "{}: BVH output needs a hierarchy: read a BVH, or give --skeleton FILE.bvh",
                    output.display()
                );
            };
            bvh::write(&skeleton, &result.motion, output)?
        }
    };
    std::fs::write(output, &text).with_context(|| format!("writing {}", output.display()))?;
    if let Some(lost) = formats::timing_lost(&result.motion, &text, format, &robot) {
        eprintln!("note: {}: {lost}", output.display());
    }
    // What the file holds, as adverb reads it back: H2H and the upload form keep no waits.
    let written = matches!(format, Format::H2h | Format::Scr)
        .then(|| formats::parse(&text, output, format, &robot).ok())
        .flatten()
        .map(|loaded| loaded.motion);
    let m = written.as_ref().unwrap_or(&result.motion);
    let timing = match &m.durations {
        Some(d) => format!(
            "keyframes, {:.2} s",
            d.iter().map(|&x| f64::from(x)).sum::<f64>()
        ),
        None => format!("@ {} Hz", m.rate_hz),
    };
    eprintln!(
        "wrote {} ({} channels, {} frames, {timing})",
        output.display(),
        m.channels.len(),
        m.frames(),
    );
    Ok(status(&result))
}

/// `adverb plot`: before and after, one panel per channel.
pub fn plot(
    run: &RunArgs,
    channels: Option<&[String]>,
    output: &Path,
    effects: &Effects,
) -> Result<ExitCode> {
    let (loaded, result, _) = run.run(effects)?;
    plot::plot(&loaded.motion, &result.motion, channels, output)?;
    eprintln!("wrote {}", output.display());
    Ok(status(&result))
}

/// `adverb figure`: stick figures of the result at some frames.
pub fn figure(
    run: &RunArgs,
    frames: Option<&[usize]>,
    output: &Path,
    effects: &Effects,
) -> Result<ExitCode> {
    let (_, result, robot) = run.run(effects)?;
    let frames = match frames {
        Some(frames) => frames.to_vec(),
        None => figure::spread(result.motion.frames(), 6),
    };
    let title = std::iter::once(run.input.display().to_string())
        .chain(run.chain.iter().cloned())
        .chain(run.effects.0.iter().map(|words| words.join(" ")))
        .collect::<Vec<_>>()
        .join(" · ");
    figure::figure(&result.motion, &robot, &frames, &title, output)?;
    println!("wrote {} ({} frames)", output.display(), frames.len());
    Ok(status(&result))
}

/// `adverb play`: the result streamed to the robot; 128 + the signal when one stopped it (130
/// for Ctrl-C).
pub fn play(
    run: &RunArgs,
    port: &PortArgs,
    speed: Option<u8>,
    rate_hz: Option<f64>,
    allow_unbalanced: bool,
    effects: &Effects,
) -> Result<ExitCode> {
    let (_, result, robot) = run.run(effects)?;
    let balance = super::robot::Balance { allow_unbalanced };
    if !super::robot::play(&result.motion, &robot, port, speed, rate_hz, balance)? {
        // Interrupted by a signal: the shell's convention, 128 + its number.
        return Ok(super::shutdown::status());
    }
    Ok(status(&result))
}

/// `adverb balance`: the result's balance as the robot plays it, its worst margins, and
/// optionally every frame's row and the picture.
pub fn balance(
    run: &RunArgs,
    csv: Option<&Path>,
    output: Option<&Path>,
    effects: &Effects,
) -> Result<ExitCode> {
    let (_, result, robot) = run.run(effects)?;
    let report = adverb_robot::balance::played(&result.motion, &robot)
        .with_context(|| format!("{} on the {}", run.input.display(), robot.name))?;
    let support = |i: usize| {
        let feet = &report.rows[i].support.feet;
        let names: Vec<&str> = feet
            .iter()
            .map(|&f| robot.stand.feet[f].link.as_str())
            .collect();
        names.join(" + ")
    };
    println!(
        "{}: {} frames, {:.2} s on the {}",
        run.input.display(),
        report.rows.len(),
        report.rows.last().map_or(0.0, |r| r.time_s),
        robot.name
    );
    println!("{}", report.summary());
    let singles = report
        .rows
        .iter()
        .filter(|r| r.support.feet.len() == 1)
        .count();
    if singles > 0 && robot.stand.feet.len() > 1 {
        let first = report
            .rows
            .iter()
            .position(|r| r.support.feet.len() == 1)
            .unwrap_or(0);
        println!(
            "support: one sole alone in {singles} of {} frames (a foot off the ground; from {:.2} s on {})",
            report.rows.len(),
            report.rows[first].time_s,
            support(first)
        );
    } else {
        println!("support: {} throughout", support(0));
    }
    if let Some(warning) = report.warning() {
        println!("warning: balance: {warning}");
    }
    if let Some(path) = csv {
        let feet: Vec<String> = robot.stand.feet.iter().map(|f| f.link.clone()).collect();
        std::fs::write(path, report.csv(&feet))
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {} ({} rows)", path.display(), report.rows.len());
    }
    if let Some(path) = output {
        let title = format!(
            "{} on the {}: support polygon, COM and ZMP",
            run.input.display(),
            robot.name
        );
        adverb_motion::robot::balance::draw(&report, &title, path)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(status(&result))
}
