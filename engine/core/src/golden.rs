//! Golden-signal cases: a folder `tests/golden/<effect>/<case>/` holding
//!
//! - `input.csv` — the input motion (adverb CSV);
//! - `chain.toml` — the stages to run (`[[stage]]`, as in a chain file), plus optional
//!   `tolerance` (degrees, default 1e-4), `robot` (clamp to that profile's limits after the
//!   chain) and `expect_error` (the case passes when a stage fails with a message containing it);
//! - `expected.csv` — the expected output (not needed with `expect_error`);
//! - `SOURCE.md` — where the expected numbers came from (a hand derivation, the thesis, or a
//!   reference script): required, because a golden value made by the code under test proves
//!   nothing.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::chain::{Chain, RawStage};
use crate::effects::Effects;
use adverb_motion::Motion;
use adverb_motion::config::{self, ConfigError};
use adverb_motion::formats::{FormatError, csv};
use adverb_motion::robot::RobotProfile;

/// The tolerance of a case that does not set one, in degrees.
pub const DEFAULT_TOLERANCE: f64 = 1e-4;

/// How far a frame's duration may be from the expected one, seconds (f32 resolution of the CSV's
/// shortest round-trip numbers).
const DURATION_TOLERANCE_S: f64 = 1e-6;

/// How many differing frames a failure report shows per channel: the worst ones.
const SHOWN_FRAMES: usize = 5;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCase {
    tolerance: Option<f64>,
    robot: Option<String>,
    expect_error: Option<String>,
    #[serde(default)]
    stage: Vec<RawStage>,
}

/// The files a case folder holds; a folder with any of them is a case, and needs them all
/// (`expected.csv` not with `expect_error`).
pub const CASE_FILES: [&str; 4] = ["chain.toml", "input.csv", "expected.csv", "SOURCE.md"];

/// Why a case failed.
#[derive(Debug, thiserror::Error)]
pub enum CaseFailure {
    /// A case folder without some of its files (a half-made case is not skipped).
    #[error(
        "missing {}: a case holds chain.toml, input.csv, expected.csv (not with expect_error) \
         and SOURCE.md",
        .0.join(", ")
    )]
    Incomplete(Vec<&'static str>),
    /// The case does not say where its expected numbers came from.
    #[error("{} is missing: say where the expected numbers came from", .0.display())]
    NoSource(PathBuf),
    /// `chain.toml`, or the robot profile it names, is unreadable or invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// `input.csv` or `expected.csv` is unreadable or malformed.
    #[error(transparent)]
    Motion(#[from] FormatError),
    /// `expect_error` was set, but every stage succeeded.
    #[error("expected an error containing {wanted:?}, but every stage succeeded")]
    NoError {
        /// The text the error should have contained.
        wanted: String,
    },
    /// `expect_error` was set, and the stages failed otherwise.
    #[error("expected an error containing {wanted:?}, got: {got}")]
    OtherError {
        /// The text the error should have contained.
        wanted: String,
        /// The errors there were.
        got: String,
    },
    /// A stage failed (without `expect_error`).
    #[error("a stage failed: {0}")]
    StageFailed(String),
    /// The output differs from `expected.csv`.
    #[error("{}", .0.report)]
    Differs(Box<Mismatch>),
}

/// How a case's output differs from its `expected.csv`, with both motions, so a failure can be
/// written out and drawn ([`Mismatch::write`]).
#[derive(Debug)]
pub struct Mismatch {
    /// A line per difference; per channel, how many frames differ and the worst of them.
    pub report: String,
    /// The channels whose samples differ.
    pub channels: Vec<String>,
    /// What the case expects.
    pub expected: Motion,
    /// What the chain gave.
    pub actual: Motion,
}

impl Mismatch {
    /// Writes `actual.csv` and, when samples differ, `expected-vs-actual.svg` (expected as the
    /// grey "before" line, actual in blue, one panel per differing channel) and, when the frame
    /// counts agree, `difference.svg` (actual − expected: a small difference is lost at the
    /// signal's scale) into `dir`.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, std::io::Error> {
        std::fs::create_dir_all(dir)?;
        let csv_path = dir.join("actual.csv");
        std::fs::write(&csv_path, csv::write(&self.actual))?;
        let mut written = vec![csv_path];
        if !self.channels.is_empty() {
            let svg = dir.join("expected-vs-actual.svg");
            let labels = ["expected", "actual"];
            adverb_motion::plot::plot_labelled(
                &self.expected,
                &self.actual,
                labels,
                Some(&self.channels),
                &svg,
            )
            .map_err(std::io::Error::other)?;
            written.push(svg);
            if self.expected.frames() == self.actual.frames() {
                let zero = |m: &Motion| {
                    let mut z = m.clone();
                    z.channels.iter_mut().for_each(|c| c.samples.fill(0.0));
                    z
                };
                let mut difference = self.actual.clone();
                for (d, e) in difference.channels.iter_mut().zip(&self.expected.channels) {
                    d.samples
                        .iter_mut()
                        .zip(&e.samples)
                        .for_each(|(a, e)| *a -= e);
                }
                let svg = dir.join("difference.svg");
                let labels = ["zero", "actual − expected"];
                adverb_motion::plot::plot_labelled(
                    &zero(&difference),
                    &difference,
                    labels,
                    Some(&self.channels),
                    &svg,
                )
                .map_err(std::io::Error::other)?;
                written.push(svg);
            }
        }
        Ok(written)
    }
}

/// The result of one case.
#[derive(Debug)]
pub struct CaseResult {
    /// The case folder, relative to the folder searched.
    pub name: String,
    /// Why it failed; `None` when it passed.
    pub failure: Option<CaseFailure>,
}

/// The results of a folder of cases.
#[derive(Debug, Default)]
pub struct Summary {
    /// One result per case, in path order.
    pub cases: Vec<CaseResult>,
}

impl Summary {
    /// Cases that passed.
    pub fn passed(&self) -> usize {
        self.cases.iter().filter(|c| c.failure.is_none()).count()
    }

    /// Cases that failed.
    pub fn failed(&self) -> usize {
        self.cases.len() - self.passed()
    }
}

/// Every case folder (one holding a `chain.toml`) under `dir`, in path order (a symlink loop
/// is walked once).
pub fn find_cases(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let (dirs, _) = adverb_limits::walk(dir)?;
    Ok(dirs
        .into_iter()
        .filter(|d| CASE_FILES.iter().any(|f| d.join(f).exists()))
        .collect())
}

/// Whether the effect whose cases are `dir` has a neutral case: one named `identity…` whose
/// expected output is its input, or one named `neutral…` (a documented neutral output that
/// differs from the input, its SOURCE.md saying why). `Err` says what is missing.
pub fn neutral_case(dir: &Path) -> Result<PathBuf, String> {
    let cases = find_cases(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let named = |prefix: &str| {
        cases
            .iter()
            .filter(|c| {
                c.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with(prefix))
            })
            .cloned()
            .collect::<Vec<_>>()
    };
    if let Some(neutral) = named("neutral").into_iter().next() {
        return Ok(neutral);
    }
    let identity = named("identity");
    let mut wrong = Vec::new();
    for case in identity {
        let (input, expected) = (
            read_csv(&case.join("input.csv")),
            read_csv(&case.join("expected.csv")),
        );
        match (input, expected) {
            (Ok(input), Ok(expected)) if compare(&expected, &input, DEFAULT_TOLERANCE).is_ok() => {
                return Ok(case);
            }
            _ => wrong.push(
                case.file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .to_string(),
            ),
        }
    }
    Err(if wrong.is_empty() {
        "no identity case: add a case `identity` whose parameters leave the motion unchanged \
         (expected.csv = input.csv), or `neutral-…` for a neutral output that differs from the \
         input (SOURCE.md says why); it shows the effect does nothing at its neutral setting"
            .to_string()
    } else {
        format!(
            "{}: expected.csv is not its input.csv, so it is no identity case (name a neutral \
             output that differs from the input `neutral-…`, and say why in SOURCE.md)",
            wrong.join(", ")
        )
    })
}

/// Runs every case under `dir`, calling `progress` after each.
pub fn run_all(
    effects: &Effects,
    dir: &Path,
    mut progress: impl FnMut(&CaseResult),
) -> std::io::Result<Summary> {
    let mut summary = Summary::default();
    for case in find_cases(dir)? {
        let name = case
            .strip_prefix(dir)
            .unwrap_or(&case)
            .display()
            .to_string();
        let failure = run_case(effects, &case).err();
        let result = CaseResult {
            name: if name.is_empty() {
                case.display().to_string()
            } else {
                name
            },
            failure,
        };
        progress(&result);
        summary.cases.push(result);
    }
    Ok(summary)
}

/// A case's chain, as [`run_case`] builds it, and whether it expects an error.
pub fn case_chain(effects: &Effects, dir: &Path) -> Result<(Chain, bool), CaseFailure> {
    let chain_path = dir.join("chain.toml");
    let text = config::read(&chain_path)?;
    let raw: RawCase = config::parse(&text, &chain_path)?;
    let expects_error = raw.expect_error.is_some();
    Ok((
        Chain::from_raw(raw.stage, &text, &chain_path, effects)?,
        expects_error,
    ))
}

/// Runs one case folder: `Ok` when it passes, else why not.
pub fn run_case(effects: &Effects, dir: &Path) -> Result<(), CaseFailure> {
    let chain_path = dir.join("chain.toml");
    let text = chain_path
        .is_file()
        .then(|| config::read(&chain_path))
        .transpose()?;
    let raw: Option<RawCase> = text
        .as_deref()
        .map(|t| config::parse(t, &chain_path))
        .transpose()?;
    let needs_expected = raw.as_ref().is_none_or(|r| r.expect_error.is_none());
    let missing: Vec<&'static str> = CASE_FILES
        .into_iter()
        .filter(|f| *f != "SOURCE.md" && (*f != "expected.csv" || needs_expected))
        .filter(|f| !dir.join(f).is_file())
        .collect();
    let (Some(text), Some(raw)) = (text, raw) else {
        return Err(CaseFailure::Incomplete(missing));
    };
    if !missing.is_empty() {
        return Err(CaseFailure::Incomplete(missing));
    }
    let source = dir.join("SOURCE.md");
    if !source.is_file() {
        return Err(CaseFailure::NoSource(source));
    }
    let tolerance = raw.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    let robot = raw
        .robot
        .as_deref()
        .map(RobotProfile::resolve)
        .transpose()?;
    let chain = Chain::from_raw(raw.stage, &text, &chain_path, effects)?;
    let input = read_csv(&dir.join("input.csv"))?;
    let run = chain.run(effects, input, robot.as_ref());

    if let Some(wanted) = raw.expect_error {
        return match run
            .failures
            .iter()
            .find(|f| f.to_string().contains(&wanted))
        {
            Some(_) => Ok(()),
            None if run.failures.is_empty() => Err(CaseFailure::NoError { wanted }),
            None => Err(CaseFailure::OtherError {
                wanted,
                got: join(&run.failures),
            }),
        };
    }
    if !run.failures.is_empty() {
        return Err(CaseFailure::StageFailed(join(&run.failures)));
    }
    let expected = read_csv(&dir.join("expected.csv"))?;
    match compare(&expected, &run.motion, tolerance) {
        Ok(()) => Ok(()),
        Err((report, channels)) => Err(CaseFailure::Differs(Box::new(Mismatch {
            report,
            channels,
            expected,
            actual: run.motion,
        }))),
    }
}

fn join(errors: &[impl std::fmt::Display]) -> String {
    errors
        .iter()
        .map(|e| e.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Reads a case's `input.csv` or `expected.csv` (adverb CSV).
pub fn read_csv(path: &Path) -> Result<Motion, FormatError> {
    let text = adverb_limits::read_text(path).map_err(|e| FormatError::io(path, e))?;
    csv::parse(&text, path)
}

/// Compares two motions: rate, channel names, lengths, speed bytes, durations (within 1e-6 s),
/// and every sample within `tolerance`. A mismatch is the report (per channel: how many frames
/// differ, and the worst of them) and the channels whose samples differ.
pub fn compare(
    expected: &Motion,
    actual: &Motion,
    tolerance: f64,
) -> Result<(), (String, Vec<String>)> {
    let mut channels = Vec::new();
    let mut report = String::new();
    let rel = (expected.rate_hz - actual.rate_hz).abs() / expected.rate_hz.abs().max(1e-12);
    if rel > 1e-9 {
        writeln!(
            report,
            "rate: expected {} Hz, actual {} Hz",
            expected.rate_hz, actual.rate_hz
        )
        .unwrap();
    }
    let names = |m: &Motion| {
        m.channels
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if names(expected) != names(actual) {
        writeln!(
            report,
            "channels: expected [{}], actual [{}]",
            names(expected),
            names(actual)
        )
        .unwrap();
        return Err((report, channels));
    }
    if expected.frames() != actual.frames() {
        writeln!(
            report,
            "frames: expected {}, actual {}",
            expected.frames(),
            actual.frames()
        )
        .unwrap();
    }
    if expected.speed != actual.speed {
        writeln!(
            report,
            "speed bytes: expected {:?}, actual {:?}",
            expected.speed, actual.speed
        )
        .unwrap();
    }
    let durations_agree = match (&expected.durations, &actual.durations) {
        (None, None) => true,
        (Some(e), Some(a)) => {
            e.len() == a.len()
                && e.iter()
                    .zip(a)
                    .all(|(x, y)| (f64::from(*x) - f64::from(*y)).abs() <= DURATION_TOLERANCE_S)
        }
        _ => false,
    };
    if !durations_agree {
        writeln!(
            report,
            "durations (s): expected {:?}, actual {:?}",
            expected.durations, actual.durations
        )
        .unwrap();
    }
    for (e, a) in expected.channels.iter().zip(&actual.channels) {
        let diff = |i: usize| f64::from(a.samples[i]) - f64::from(e.samples[i]);
        let mut differing: Vec<usize> = (0..e.samples.len().min(a.samples.len()))
            .filter(|&i| diff(i).abs() > tolerance)
            .collect();
        if differing.is_empty() {
            continue;
        }
        channels.push(e.name.clone());
        writeln!(
            report,
            "channel `{}`: {} frames differ by more than {tolerance}; the worst:",
            e.name,
            differing.len()
        )
        .unwrap();
        let count = differing.len();
        differing.sort_by(|&i, &j| diff(j).abs().total_cmp(&diff(i).abs()).then(i.cmp(&j)));
        for &i in differing.iter().take(SHOWN_FRAMES) {
            let (x, y) = (e.samples[i], a.samples[i]);
            writeln!(
                report,
                "  frame {i:>5}: expected {x:>12.6}  actual {y:>12.6}  diff {:>+12.6}",
                diff(i)
            )
            .unwrap();
        }
        if count > SHOWN_FRAMES {
            writeln!(report, "  … and {} more", count - SHOWN_FRAMES).unwrap();
        }
    }
    if report.is_empty() {
        Ok(())
    } else {
        Err((report, channels))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use adverb_motion::Channel;

    #[test]
    fn compare_reports_first_differing_frames_per_channel() {
        let e = Motion::new(
            20.0,
            vec![
                Channel::new("a", vec![0.0; 10]),
                Channel::new("b", vec![1.0; 10]),
            ],
        );
        let mut a = e.clone();
        assert!(compare(&e, &a, 1e-4).is_ok());
        for i in 2..9 {
            a.channels[0].samples[i] = 0.1 * i as f32;
        }
        let (report, channels) = compare(&e, &a, 1e-4).unwrap_err();
        assert_eq!(channels, ["a"]);
        assert!(report.contains("channel `a`: 7 frames differ"), "{report}");
        let worst = report.find("frame     8: expected     0.000000  actual     0.800000");
        let next = report.find("frame     7:");
        assert!(worst.is_some() && worst < next, "the worst first: {report}");
        assert!(
            !report.contains("frame     3") && report.contains("… and 2 more"),
            "the worst five are shown: {report}"
        );
        assert!(!report.contains("channel `b`"));
        a.rate_hz = 40.0;
        a.channels.iter_mut().for_each(|c| {
            c.samples.pop();
        });
        let (report, _) = compare(&e, &a, 1e-4).unwrap_err();
        assert!(
            report.contains("rate: expected 20 Hz, actual 40 Hz")
                && report.contains("frames: expected 10, actual 9"),
            "{report}"
        );
    }
}
