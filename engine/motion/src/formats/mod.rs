//! Motion file formats: reading them into a [`Motion`] and writing them back.
//!
//! | format | module | angles | notes |
//! |---|---|---|---|
//! | adverb CSV | [`csv`] | as stored | the canonical, lossless format |
//! | Heart-to-Heart CSV | [`h2h`] | relative to the robot's home | 225 = unused channel; keyframes timed by the profile |
//! | Fusion `.scr` | [`scr`] | absolute | 225 = unused channel; streaming (`wait`) and upload forms |
//! | BVH | [`bvh`] | motion capture rotations and positions | keeps its hierarchy for export |
//!
//! Every reader reports malformed input as a [`FormatError`] naming the file, the line, what was
//! expected and what was found; none panics.

pub mod bvh;
pub mod csv;
pub mod h2h;
pub mod scr;
mod slots;

pub use slots::{DEFAULT_SPEED, UNUSED};

use std::fmt;
use std::path::{Path, PathBuf};

use crate::Motion;
use crate::robot::RobotProfile;

/// A motion file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// adverb CSV (`.csv`): the canonical format.
    Csv,
    /// Kondo Heart-to-Heart CSV: angles relative to home.
    H2h,
    /// RoadNarrows Fusion shell script (`.scr`): absolute angles.
    Scr,
    /// BVH motion capture (`.bvh`).
    Bvh,
}

impl Format {
    /// Every format, in the order help text lists them.
    pub const ALL: [Format; 4] = [Format::Csv, Format::H2h, Format::Scr, Format::Bvh];

    /// The name a user types (`--from h2h`).
    pub fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::H2h => "h2h",
            Format::Scr => "scr",
            Format::Bvh => "bvh",
        }
    }

    /// One line saying what the format is.
    pub fn summary(self) -> &'static str {
        match self {
            Format::Csv => "adverb CSV (`.csv`): the canonical format",
            Format::H2h => "Kondo Heart-to-Heart CSV: angles relative to home",
            Format::Scr => "RoadNarrows Fusion shell script (`.scr`): absolute angles",
            Format::Bvh => "BVH motion capture (`.bvh`)",
        }
    }

    /// The format a path's extension names: `.h2h.csv` is Heart-to-Heart (as adverb writes
    /// it), another `.csv` adverb CSV.
    pub fn from_path(path: &Path) -> Option<Format> {
        let name = path.file_name()?.to_str()?.to_ascii_lowercase();
        if name.ends_with(".h2h.csv") {
            return Some(Format::H2h);
        }
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "csv" => Some(Format::Csv),
            "scr" => Some(Format::Scr),
            "bvh" => Some(Format::Bvh),
            _ => None,
        }
    }
}

impl Format {
    /// The format of `text` from `path`: as its name says ([`Format::from_path`]), except that
    /// a `.csv` whose header is Heart-to-Heart's (`No,Flag,Speed,…`, as the editor and adverb
    /// write it) is H2H whatever its name.
    pub fn detect(path: &Path, text: &str) -> Option<Format> {
        let by_name = Format::from_path(path)?;
        let header = text
            .trim_start_matches('\u{feff}')
            .lines()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("");
        let h2h = header
            .split(',')
            .take(2)
            .map(|c| c.trim().to_ascii_lowercase())
            .eq(["no", "flag"]);
        Some(if by_name == Format::Csv && h2h {
            Format::H2h
        } else {
            by_name
        })
    }
}

/// How long `motion` lasts, seconds: its last frame's start plus that frame's length.
pub fn duration_s(motion: &Motion) -> f64 {
    match &motion.durations {
        Some(d) => d.iter().map(|&x| f64::from(x)).sum(),
        None => motion.frames() as f64 / motion.rate_hz,
    }
}

/// What writing `motion` as `text` in `format` lost of its timing, read back as adverb reads
/// it, in words; `None` when it reads back as long as it was. H2H keeps no times, only each
/// row's speed byte, so its rows last what the robot's timing model gives them.
pub fn timing_lost(
    motion: &Motion,
    text: &str,
    format: Format,
    robot: &RobotProfile,
) -> Option<String> {
    if matches!(format, Format::Csv | Format::Bvh) {
        return None;
    }
    let back = parse(text, Path::new("written"), format, robot)
        .ok()?
        .motion;
    let (was, is) = (duration_s(motion), duration_s(&back));
    if (was - is).abs() <= 0.01 * was.max(0.01) && back.frames() == motion.frames() {
        return None;
    }
    let why = match format {
        Format::H2h => {
            "H2H keeps no times, only a speed byte per row, paced by the robot's timing model"
        }
        _ => {
            "the upload form keeps no waits: the boards time each position by the robot's timing model"
        }
    };
    Some(format!(
        "{why}: {} frames of {was:.2} s are read back as {} frames of {is:.2} s",
        motion.frames(),
        back.frames()
    ))
}

/// A motion read from a file, with what its format carries besides the signals.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The signals.
    pub motion: Motion,
    /// The BVH hierarchy, when the file was BVH (needed to write BVH again).
    pub skeleton: Option<bvh::Skeleton>,
    /// What the reader changed and the user should hear of (angles clamped to the servo range).
    pub warnings: Vec<String>,
}

/// The folder motions saved by name are kept in: `motions/` of the data folder
/// ([`adverb_limits::data_dir`]).
pub fn saved_motions_dir() -> std::path::PathBuf {
    adverb_limits::data_dir().join("motions")
}

/// The names of the motions saved in [`saved_motions_dir`], sorted.
pub fn saved_motions() -> Vec<String> {
    crate::config::saved_names(&saved_motions_dir())
}

/// A basic motion by name: a bundled one (`greet`, `dance`: `motions/<name>.csv`, compiled
/// in), else one saved by name in the data folder ([`saved_motions_dir`]); or an adverb CSV
/// file by path. The cognition rules, `adverb chat`'s `PLAY` and the studio name motions this
/// way.
pub fn basic_motion(name_or_path: &str) -> Result<Motion, crate::config::ConfigError> {
    let (text, path) = crate::config::bundled_saved_or_file(
        name_or_path,
        "csv",
        crate::bundled::MOTIONS,
        "motions",
        "motion",
        &saved_motions_dir(),
    )?;
    csv::parse(&text, &path).map_err(|e| {
        crate::config::ConfigError::invalid(&path, e.line, "motion", e.kind.to_string())
    })
}

/// Reads a motion file in the given format. H2H and `.scr` files need the robot profile to name
/// their channel slots.
pub fn read(path: &Path, format: Format, robot: &RobotProfile) -> Result<Loaded, FormatError> {
    let text = adverb_limits::read_text(path).map_err(|e| FormatError::io(path, e))?;
    parse(&text, path, format, robot)
}

/// Parses motion text in the given format (a file's or an upload's); `path` names it in errors.
pub fn parse(
    text: &str,
    path: &Path,
    format: Format,
    robot: &RobotProfile,
) -> Result<Loaded, FormatError> {
    let keyframes = |m: Result<(Motion, Option<String>), FormatError>| {
        m.map(|(motion, warning)| Loaded {
            motion,
            skeleton: None,
            warnings: warning.into_iter().collect(),
        })
    };
    match format {
        Format::Csv => csv::parse(text, path).map(|motion| Loaded {
            motion,
            skeleton: None,
            warnings: Vec::new(),
        }),
        Format::H2h => keyframes(h2h::parse(text, path, robot)),
        Format::Scr => keyframes(scr::parse(text, path, robot)),
        Format::Bvh => bvh::parse(text, path).map(|(skeleton, motion)| Loaded {
            motion,
            skeleton: Some(skeleton),
            warnings: Vec::new(),
        }),
    }
}

/// A malformed or unreadable motion file.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {kind}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct FormatError {
    /// The file.
    pub path: PathBuf,
    /// The 1-based line, when the problem is on one.
    pub line: Option<usize>,
    /// What is wrong.
    pub kind: FormatErrorKind,
}

/// What is wrong with a motion file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FormatErrorKind {
    /// The file could not be read or written.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The file is not one adverb reads: not a regular file, too large, or not UTF-8.
    #[error("{0}")]
    Read(#[from] adverb_limits::ReadError),
    /// Something other than what the format allows at this place.
    #[error("expected {expected}, found {found}")]
    Expected {
        /// What the format allows here.
        expected: String,
        /// What the file has.
        found: String,
    },
    /// A motion that this format cannot hold.
    #[error("{0}")]
    Unrepresentable(String),
}

impl FormatError {
    /// A file that could not be read at all.
    pub fn io(path: &Path, error: impl Into<FormatErrorKind>) -> Self {
        FormatError {
            path: path.to_path_buf(),
            line: None,
            kind: error.into(),
        }
    }

    pub(crate) fn expected(
        path: &Path,
        line: usize,
        expected: impl fmt::Display,
        found: impl fmt::Display,
    ) -> Self {
        FormatError {
            path: path.to_path_buf(),
            line: Some(line),
            kind: FormatErrorKind::Expected {
                expected: expected.to_string(),
                found: found.to_string(),
            },
        }
    }

    pub(crate) fn unrepresentable(path: &Path, why: impl fmt::Display) -> Self {
        FormatError {
            path: path.to_path_buf(),
            line: None,
            kind: FormatErrorKind::Unrepresentable(why.to_string()),
        }
    }
}

/// Quotes a piece of input for an error message, shortened if long.
pub(crate) fn quote(text: &str) -> String {
    let text = text.trim();
    if text.is_empty() {
        return "nothing".to_string();
    }
    let short: String = text.chars().take(40).collect();
    if short.len() < text.len() {
        format!("`{short}…`")
    } else {
        format!("`{short}`")
    }
}

/// Parses a finite number, or says what was expected.
pub(crate) fn parse_finite(
    cell: &str,
    path: &Path,
    line: usize,
    what: impl fmt::Display,
) -> Result<f32, FormatError> {
    match cell.trim().parse::<f32>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(FormatError::expected(
            path,
            line,
            format!("a finite number for {what}"),
            quote(cell),
        )),
    }
}

/// `rate` if it lies in [`adverb_limits::RATE_HZ`], else an error at `line` saying so.
pub(crate) fn check_rate(
    rate: f64,
    path: &Path,
    line: usize,
    written: impl fmt::Display,
) -> Result<f64, FormatError> {
    let range = adverb_limits::RATE_HZ;
    if range.contains(&rate) {
        return Ok(rate);
    }
    Err(FormatError::expected(
        path,
        line,
        format!("a frame rate within {}..={} Hz", range.start(), range.end()),
        written,
    ))
}
