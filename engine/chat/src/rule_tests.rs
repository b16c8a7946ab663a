//! Conversation tests of a personality: sentences (and silences) said to the rules and the AIML
//! together, and what must hold after each turn. `adverb test-rules FILE…` runs them; the
//! bundled personality ships its own (`effect-specs/rules/default.tests.toml`).
//!
//! ```toml
//! rules = "default"             # a bundled name or a path from this file's folder
//! # aiml = "my-aiml"            # a folder from this file's folder [default: bundled]
//!
//! [[test]]
//! name = "asked to dance while afraid, it refuses and cowers"
//! start = "fear:0.5"            # EMOTION:INTENSITY[:PHYSICAL] [default: the rules' start]
//!
//! [[test.turn]]
//! say = "dance"
//! motion = "cower"
//! emotion = "fear"
//! intensity = 0.75
//! reply = 'too scared'          # a regex, case-insensitive, anywhere in the reply
//! ```
//!
//! A turn may say nothing and only let time pass (`silence = 30`, seconds before the turn), or
//! show faces (`faces = 1`). What it may expect: `emotion`, `intensity` (± `tolerance`, default
//! 1e-6), `region`, `physical`, `motion` (`"none"` for no motion), `reply`, `fired` (a regex
//! that one of the fired rules' sentences, or of the chain's reasons, must match) and `bpm`. A test stops at its first turn that
//! fails, with every expectation of that turn that did not hold.

use std::path::{Path, PathBuf};

use regex::{Regex, RegexBuilder};
use serde::Deserialize;
use toml::Spanned;

use adverb_cognition::{Input, Mind, Response, Rules, State};
use adverb_dialogue::{Bot, Session};
use adverb_motion::config::{self, ConfigError};

/// A conversation tests file, checked.
#[derive(Debug)]
pub struct TestFile {
    /// Where it is.
    pub path: PathBuf,
    /// The rules it tests: a bundled name, or a path (resolved from the file's folder).
    pub rules: String,
    /// A folder of AIML (resolved from the file's folder); `None`: the bundled personality.
    pub aiml: Option<PathBuf>,
    /// The tests, in file order.
    pub tests: Vec<Case>,
}

/// One test: a conversation from a start state.
#[derive(Debug)]
pub struct Case {
    pub name: String,
    /// Its line in the file.
    pub line: usize,
    /// `EMOTION:INTENSITY[:PHYSICAL]`, read against the rules when run.
    pub start: Option<String>,
    /// The first turn starts an interaction (rule 2); otherwise one is under way.
    pub new: bool,
    pub turns: Vec<Step>,
}

/// One turn of a test and what must hold after it.
#[derive(Debug)]
pub struct Step {
    /// Its line in the file.
    pub line: usize,
    pub say: Option<String>,
    /// Seconds of silence before it.
    pub silence: f64,
    pub faces: Option<usize>,
    pub expect: Expect,
}

/// What must hold after a turn (each `None` is not checked).
#[derive(Debug, Default)]
pub struct Expect {
    pub emotion: Option<String>,
    pub intensity: Option<f64>,
    pub tolerance: f64,
    pub region: Option<String>,
    pub physical: Option<String>,
    /// A motion's name, or `none`.
    pub motion: Option<String>,
    pub reply: Option<Regex>,
    pub fired: Option<Regex>,
    pub bpm: Option<f64>,
}

/// How a test ended.
#[derive(Debug)]
pub struct Outcome {
    pub name: String,
    pub line: usize,
    /// The turns it ran.
    pub turns: usize,
    /// Why it failed, as lines (`None`: it passed).
    pub failure: Option<Vec<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    rules: Option<String>,
    #[serde(default)]
    aiml: Option<PathBuf>,
    test: Vec<Spanned<RawCase>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCase {
    name: String,
    #[serde(default)]
    start: Option<String>,
    #[serde(default)]
    new: bool,
    turn: Vec<Spanned<RawStep>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStep {
    #[serde(default)]
    say: Option<String>,
    #[serde(default)]
    silence: Option<f64>,
    #[serde(default)]
    faces: Option<usize>,
    #[serde(default)]
    emotion: Option<String>,
    #[serde(default)]
    intensity: Option<f64>,
    #[serde(default)]
    tolerance: Option<f64>,
    #[serde(default)]
    region: Option<String>,
    #[serde(default)]
    physical: Option<String>,
    #[serde(default)]
    motion: Option<String>,
    #[serde(default)]
    reply: Option<String>,
    #[serde(default)]
    fired: Option<String>,
    #[serde(default)]
    bpm: Option<f64>,
}

impl TestFile {
    /// Reads and checks the tests file at `path`.
    pub fn read(path: &Path) -> Result<TestFile, ConfigError> {
        let text = adverb_limits::read_text(path).map_err(|e| ConfigError::new(path, None, e))?;
        Self::parse(&text, path)
    }

    /// Checks tests `text` read from `path` (paths in it are from `path`'s folder).
    pub fn parse(text: &str, path: &Path) -> Result<TestFile, ConfigError> {
        let raw: RawFile = config::parse(text, path)?;
        let folder = path.parent().unwrap_or(Path::new(""));
        let bad = |span: std::ops::Range<usize>, key: &str, message: String| {
            ConfigError::invalid_at_key(path, text, span, key, message)
        };
        let rules = match raw.rules {
            // A path is from this file's folder; a bundled name stays a name.
            Some(r) if r.ends_with(".toml") => folder.join(r).display().to_string(),
            Some(r) => r,
            None => "default".into(),
        };
        let mut tests = Vec::new();
        for case in &raw.test {
            let (span, case) = (case.span(), case.get_ref());
            let line = config::line_of(text, span.start);
            let mut turns = Vec::new();
            for (i, step) in case.turn.iter().enumerate() {
                let (span, s) = (step.span(), step.get_ref());
                let key = |k: &str| format!("test.{}.turn.{}.{k}", case.name, i + 1);
                let regex = |k: &str, pattern: &Option<String>| {
                    pattern
                        .as_deref()
                        .map(|p| {
                            RegexBuilder::new(p)
                                .case_insensitive(true)
                                .size_limit(256 << 10)
                                .build()
                                .map_err(|e| {
                                    bad(span.clone(), &key(k), format!("not a valid regex: {e}"))
                                })
                        })
                        .transpose()
                };
                let silence = s.silence.unwrap_or(0.0);
                if !(silence.is_finite() && silence >= 0.0) {
                    let message = format!("{silence} is not a time in seconds");
                    return Err(bad(span.clone(), &key("silence"), message));
                }
                let tolerance = s.tolerance.unwrap_or(1e-6);
                if !(tolerance.is_finite() && tolerance >= 0.0) {
                    let message = format!("{tolerance} is not a tolerance");
                    return Err(bad(span.clone(), &key("tolerance"), message));
                }
                if s.say.is_none() && s.silence.is_none() && s.faces.is_none() {
                    let message = "a turn says something (`say`), lets time pass (`silence`) \
                                   or shows faces (`faces`)"
                        .to_string();
                    return Err(bad(span.clone(), &key("say"), message));
                }
                turns.push(Step {
                    line: config::line_of(text, span.start),
                    say: s.say.clone(),
                    silence,
                    faces: s.faces,
                    expect: Expect {
                        emotion: s.emotion.clone(),
                        intensity: s.intensity,
                        tolerance,
                        region: s.region.clone(),
                        physical: s.physical.clone(),
                        motion: s.motion.clone(),
                        reply: regex("reply", &s.reply)?,
                        fired: regex("fired", &s.fired)?,
                        bpm: s.bpm,
                    },
                });
            }
            if turns.is_empty() {
                let message = "a test needs at least one [[test.turn]]".to_string();
                return Err(bad(span, &format!("test.{}.turn", case.name), message));
            }
            tests.push(Case {
                name: case.name.clone(),
                line,
                start: case.start.clone(),
                new: case.new,
                turns,
            });
        }
        Ok(TestFile {
            path: path.to_path_buf(),
            rules,
            aiml: raw.aiml.map(|a| folder.join(a)),
            tests,
        })
    }

    /// Runs every test against `rules` and `bot` (each test in a fresh dialogue session).
    pub fn run(&self, rules: &Rules, bot: &mut Bot) -> Vec<Outcome> {
        self.tests
            .iter()
            .map(|case| self.run_one(case, rules, bot))
            .collect()
    }

    fn run_one(&self, case: &Case, rules: &Rules, bot: &mut Bot) -> Outcome {
        let mut outcome = Outcome {
            name: case.name.clone(),
            line: case.line,
            turns: 0,
            failure: None,
        };
        let mut mind = Mind::new(rules.clone());
        if let Some(start) = &case.start {
            match State::parse(start, rules) {
                Ok(state) => mind.set_state(state),
                Err(e) => {
                    let at = format!("{}:{}: `start`: {e}", self.path.display(), case.line);
                    outcome.failure = Some(vec![at]);
                    return outcome;
                }
            }
        }
        mind.set_interacting(!case.new);
        let mut session = Session::new("tester");
        for (i, step) in case.turns.iter().enumerate() {
            outcome.turns = i + 1;
            mind.pass_time(step.silence);
            let input = Input {
                sentence: step.say.clone(),
                faces: step.faces,
                ..Input::default()
            };
            let said = (step.say.is_some() || step.faces.is_some()).then(|| {
                let words = step.say.is_some().then_some((&mut *bot, &mut session));
                crate::take_turn(&mut mind, words, input).response
            });
            let problems = check(&step.expect, &mind, said.as_ref());
            if !problems.is_empty() {
                let what = match &step.say {
                    Some(s) => format!("turn {} {s:?}", i + 1),
                    None => format!("turn {} (after {} s of silence)", i + 1, step.silence),
                };
                let mut lines = vec![format!("{}:{}: {what}:", self.path.display(), step.line)];
                lines.extend(problems.into_iter().map(|p| format!("  {p}")));
                lines.push(format!(
                    "  state after: {}",
                    mind.state_text(mind.state(), ", ")
                ));
                if let Some(r) = &said {
                    lines.push(format!(
                        "  motion: {}",
                        r.motion.as_deref().unwrap_or("none")
                    ));
                    if let Some(reply) = &r.reply {
                        lines.push(format!("  reply: {reply}"));
                    }
                    lines.extend(r.fired.iter().map(|f| format!("  fired: {f}")));
                    lines.extend(r.chain_why.iter().map(|w| format!("  chain: {w}")));
                }
                outcome.failure = Some(lines);
                break;
            }
        }
        outcome
    }
}

/// What of `expect` does not hold after the turn (`said`: its response, when it had one).
fn check(expect: &Expect, mind: &Mind, said: Option<&Response>) -> Vec<String> {
    let state = mind.state();
    let mut problems = Vec::new();
    let mut differ = |what: &str, want: &str, got: &str| {
        if want != got {
            problems.push(format!("{what}: expected {want}, got {got}"));
        }
    };
    if let Some(e) = &expect.emotion {
        differ("emotion", e, &state.mood.emotion);
    }
    if let Some(r) = &expect.region {
        differ("region", r, &mind.region(&state.mood));
    }
    if let Some(p) = &expect.physical {
        differ("physical state", p, &state.physical);
    }
    if let Some(m) = &expect.motion {
        let got = said.and_then(|r| r.motion.as_deref()).unwrap_or("none");
        differ("motion", m, got);
    }
    let near = |what: &str, want: f64, got: f64, tolerance: f64| {
        ((got - want).abs() > tolerance)
            .then(|| format!("{what}: expected {want} ± {tolerance}, got {got}"))
    };
    if let Some(i) = expect.intensity {
        problems.extend(near("intensity", i, state.mood.intensity, expect.tolerance));
    }
    if let Some(b) = expect.bpm {
        let got = mind.bpm(state.mood.intensity);
        problems.extend(near("heartbeat", b, got, expect.tolerance.max(1e-6)));
    }
    if let Some(pattern) = &expect.reply {
        match said.and_then(|r| r.reply.as_deref()) {
            Some(reply) if pattern.is_match(reply) => {}
            Some(reply) => problems.push(format!(
                "reply: expected to match /{}/, got {reply:?}",
                pattern.as_str()
            )),
            None => problems.push(format!(
                "reply: expected to match /{}/, got no reply",
                pattern.as_str()
            )),
        }
    }
    if let Some(pattern) = &expect.fired {
        let mut fired = said
            .into_iter()
            .flat_map(|r| r.fired.iter().chain(&r.chain_why));
        if !fired.any(|f| pattern.is_match(f)) {
            problems.push(format!(
                "fired: expected a rule or a reason for the chain matching /{}/",
                pattern.as_str()
            ));
        }
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turn_needs_something_to_happen_and_errors_name_the_key() {
        let err = |turn: &str| {
            let text = format!("[[test]]\nname = \"t\"\n\n[[test.turn]]\n{turn}");
            TestFile::parse(&text, Path::new("t.toml"))
                .unwrap_err()
                .to_string()
        };
        let e = err("emotion = \"joy\"\n");
        assert!(
            e.starts_with("t.toml:4:1: `test.t.turn.1.say`: a turn says"),
            "{e}"
        );
        let e = err("say = \"hi\"\nreply = '(x'\n");
        assert!(
            e.starts_with("t.toml:6:1: `test.t.turn.1.reply`: not a valid regex"),
            "{e}"
        );
        let e = err("say = \"hi\"\nmood = \"joy\"\n");
        assert!(e.contains("unknown field `mood`"), "{e}");
        // Paths are from the file's folder.
        let text = "rules = \"shy.toml\"\naiml = \"aiml\"\n[[test]]\nname = \"t\"\n[[test.turn]]\nsay = \"hi\"\n";
        let f = TestFile::parse(text, Path::new("dir/t.toml")).unwrap();
        assert_eq!(f.rules, Path::new("dir/shy.toml").display().to_string());
        assert_eq!(f.aiml.as_deref(), Some(Path::new("dir/aiml")));
    }
}
