//! The thesis's recognition experiment: the robot's state is hidden, an observer watches each
//! motion and types `GUESS <emotion>`, and every trial goes to a CSV log. [`report`] gives the
//! success rate overall and per emotion against the thesis's criterion of 75 %.
//!
//! The log is plain CSV with a header (`time_s,person,turn,emotion,intensity,region,physical,
//! motion,chain,guess`), one row per motion shown; `guess` is empty when the observer made none.
//! Sessions append to the same file, so one log can hold a whole experiment.

use std::collections::BTreeMap;
use std::fmt;
use std::fs::OpenOptions;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The success rate the thesis asked of its robot's expressions.
pub const CRITERION: f64 = 0.75;

/// One motion shown to the observer, and their guess.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// Seconds since the epoch when the motion was shown.
    pub time_s: f64,
    /// Who the robot was talking to.
    pub person: String,
    /// The session's turn number.
    pub turn: usize,
    /// The true emotion and its intensity.
    pub emotion: String,
    pub intensity: f64,
    /// The intensity's region name (`annoyance`, `rage`; `calm` at 0).
    pub region: String,
    pub physical: String,
    pub motion: String,
    /// The chain, as `--effect` stages joined by ` | `.
    pub chain: String,
    /// The observer's guess, an emotion name (region names are recorded as their emotion).
    pub guess: Option<String>,
}

impl Trial {
    /// Did the observer guess right? The emotion's name, or at intensity 0 the calm name.
    pub fn correct(&self) -> Option<bool> {
        self.guess
            .as_ref()
            .map(|g| *g == self.emotion || (self.intensity <= 0.0 && *g == self.region))
    }
}

/// Why a log could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}:{line}: {message}")]
    Malformed {
        path: String,
        line: u64,
        message: String,
    },
}

/// The trial log, appended to.
pub struct TrialLog {
    path: PathBuf,
}

impl TrialLog {
    /// A log at `path` (created with its header on the first trial).
    pub fn new(path: &Path) -> TrialLog {
        TrialLog { path: path.into() }
    }

    /// Where it is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends one trial (the file is opened and closed each time, so a killed session loses
    /// nothing it had written).
    pub fn append(&self, trial: &Trial) -> Result<(), ExperimentError> {
        let io = |source| ExperimentError::Io {
            path: self.path.display().to_string(),
            source,
        };
        let fresh = std::fs::metadata(&self.path).map_or(true, |m| m.len() == 0);
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.path)
            .map_err(io)?;
        let mut w = csv::WriterBuilder::new()
            .has_headers(fresh)
            .from_writer(file);
        w.serialize(trial)
            .and_then(|()| w.flush().map_err(csv::Error::from))
            .map_err(|e| io(std::io::Error::other(e)))
    }
}

/// Reads every trial of a log.
pub fn read(path: &Path) -> Result<Vec<Trial>, ExperimentError> {
    let shown = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|source| ExperimentError::Io {
        path: shown.clone(),
        source,
    })?;
    let mut trials = Vec::new();
    for row in csv::Reader::from_reader(file).deserialize() {
        trials.push(row.map_err(|e: csv::Error| {
            let line = e.position().map_or(0, |p| p.line());
            let message = match e.kind() {
                csv::ErrorKind::Deserialize { err, .. } => err.to_string(),
                _ => e.to_string(),
            };
            ExperimentError::Malformed {
                path: shown.clone(),
                line,
                message,
            }
        })?);
    }
    Ok(trials)
}

/// Right guesses out of guesses, for one emotion or all.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    /// Motions shown.
    pub trials: usize,
    /// Motions the observer guessed at.
    pub guessed: usize,
    pub correct: usize,
}

impl Tally {
    fn add(&mut self, t: &Trial) {
        self.trials += 1;
        if let Some(ok) = t.correct() {
            self.guessed += 1;
            self.correct += usize::from(ok);
        }
    }

    /// Right guesses over guesses, if any guess was made.
    pub fn rate(&self) -> Option<f64> {
        (self.guessed > 0).then(|| self.correct as f64 / self.guessed as f64)
    }
}

/// The experiment's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub overall: Tally,
    pub per_emotion: BTreeMap<String, Tally>,
    /// By emotion and region, the regions from calm to intense: is rage read better than
    /// annoyance?
    pub per_region: BTreeMap<RegionKey, Tally>,
}

/// An emotion, its region's place (0 calm, 1 mild, 2 basic, 3 intense, by the intensity's
/// thirds as the rules name regions) and the region's name.
pub type RegionKey = (String, u8, String);

impl Report {
    /// Does the overall rate reach [`CRITERION`]?
    pub fn meets_criterion(&self) -> bool {
        self.overall.rate().is_some_and(|r| r >= CRITERION)
    }
}

/// Tallies `trials`.
pub fn report(trials: &[Trial]) -> Report {
    let mut r = Report {
        overall: Tally::default(),
        per_emotion: BTreeMap::new(),
        per_region: BTreeMap::new(),
    };
    for t in trials {
        r.overall.add(t);
        r.per_emotion.entry(t.emotion.clone()).or_default().add(t);
        let key = (
            t.emotion.clone(),
            adverb_cognition::region_band(t.intensity),
            t.region.clone(),
        );
        r.per_region.entry(key).or_default().add(t);
    }
    r
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let rate = |t: &Tally| {
            t.rate()
                .map_or("-".into(), |r| format!("{:.1} %", r * 100.0))
        };
        writeln!(f, "| emotion | motions | guessed | right | success |")?;
        writeln!(f, "|---|---:|---:|---:|---:|")?;
        for (e, t) in &self.per_emotion {
            writeln!(
                f,
                "| {e} | {} | {} | {} | {} |",
                t.trials,
                t.guessed,
                t.correct,
                rate(t)
            )?;
        }
        let o = &self.overall;
        writeln!(
            f,
            "| **all** | {} | {} | {} | {} |",
            o.trials,
            o.guessed,
            o.correct,
            rate(o)
        )?;
        writeln!(f)?;
        writeln!(
            f,
            "| emotion | region | motions | guessed | right | success |"
        )?;
        writeln!(f, "|---|---|---:|---:|---:|---:|")?;
        for ((e, _, region), t) in &self.per_region {
            writeln!(
                f,
                "| {e} | {region} | {} | {} | {} | {} |",
                t.trials,
                t.guessed,
                t.correct,
                rate(t)
            )?;
        }
        writeln!(f)?;
        match o.rate() {
            None => write!(
                f,
                "no guesses yet: nothing to compare with the 75 % criterion"
            ),
            Some(r) => write!(
                f,
                "success rate {:.1} % {} the thesis's criterion of {:.0} %",
                r * 100.0,
                if self.meets_criterion() {
                    "meets"
                } else {
                    "falls short of"
                },
                CRITERION * 100.0
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(emotion: &str, intensity: f64, region: &str, guess: Option<&str>) -> Trial {
        Trial {
            time_s: 1.5,
            person: "ada".into(),
            turn: 1,
            emotion: emotion.into(),
            intensity,
            region: region.into(),
            physical: "neutral".into(),
            motion: "greet".into(),
            chain: "kb-interp steps=3 | resample rate=1.2,1.3".into(),
            guess: guess.map(Into::into),
        }
    }

    #[test]
    fn a_log_round_trips_and_appends() {
        let dir = tempfile::tempdir().unwrap();
        let log = TrialLog::new(&dir.path().join("trials.csv"));
        let a = trial("anger", 0.5, "anger", Some("anger"));
        let b = trial("joy", 0.25, "serenity", None);
        log.append(&a).unwrap();
        log.append(&b).unwrap();
        let text = std::fs::read_to_string(log.path()).unwrap();
        assert_eq!(text.lines().count(), 3, "one header, two rows:\n{text}");
        assert!(text.contains("\"kb-interp steps=3 | resample rate=1.2,1.3\""));
        assert_eq!(read(log.path()).unwrap(), vec![a, b]);
    }

    #[test]
    fn the_report_counts_by_hand() {
        // anger: 2 guessed, 1 right; joy: 1 guessed (right), 1 not guessed; calm counts "calm".
        let trials = [
            trial("anger", 0.5, "anger", Some("anger")),
            trial("anger", 0.75, "rage", Some("fear")),
            trial("joy", 0.25, "serenity", Some("joy")),
            trial("joy", 0.25, "serenity", None),
            trial("sadness", 0.0, "calm", Some("calm")),
        ];
        let r = report(&trials);
        assert_eq!(
            r.overall,
            Tally {
                trials: 5,
                guessed: 4,
                correct: 3
            }
        );
        assert_eq!(r.per_emotion["anger"].rate(), Some(0.5));
        assert_eq!(r.per_emotion["joy"].trials, 2);
        assert!(r.meets_criterion(), "3 of 4 is exactly 75 %");
        let shown = r.to_string();
        assert!(shown.contains("| anger | 2 | 2 | 1 | 50.0 % |"), "{shown}");
        // By region, mild to intense within each emotion: annoyance before anger before rage.
        assert_eq!(
            r.per_region[&("anger".into(), 3, "rage".into())].rate(),
            Some(0.0)
        );
        let regions = "| anger | anger | 1 | 1 | 1 | 100.0 % |\n| anger | rage | 1 | 1 | 0 | 0.0 % |\n| joy | serenity | 2 | 1 | 1 | 100.0 % |\n| sadness | calm | 1 | 1 | 1 | 100.0 % |";
        assert!(shown.contains(regions), "{shown}");
        assert!(shown.contains("success rate 75.0 % meets"), "{shown}");
        assert!(!report(&trials[..2]).meets_criterion());
    }

    #[test]
    fn a_malformed_log_names_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.csv");
        std::fs::write(
            &p,
            "time_s,person,turn,emotion,intensity,region,physical,motion,chain,guess\n\
             1,ada,1,joy,0.25,serenity,neutral,greet,x,\n\
             1,ada,two,joy,0.25,serenity,neutral,greet,x,\n",
        )
        .unwrap();
        let e = read(&p).unwrap_err().to_string();
        assert!(e.contains("bad.csv:3:"), "{e}");
    }
}
