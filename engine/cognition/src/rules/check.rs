//! From the file as written to the model: each section's own rules (ranges, names that must be
//! declared, regexes that must compile, motions and postures that must exist), each error with
//! its file, line and key.

use std::collections::BTreeMap;
use std::path::Path;

use regex::{Regex, RegexBuilder};

/// The most one pattern of a rules file may compile to (its program, and its lazy DFA's cache):
/// a rules file of ordinary patterns stays far below it, and [`MAX_PATTERNS`] of them bound the
/// whole (500 patterns of `\w{50}x` took `explain` to 2.1 GB without it).
const MAX_REGEX_BYTES: usize = 256 << 10;

/// The most patterns (actions, triggers, captures) a rules file may hold.
const MAX_PATTERNS: usize = 1000;

/// The longest blend between two chains, in seconds (longer than any bundled motion).
const MAX_BLEND_S: f64 = 10.0;

/// The most points an intensity table may have.
const MAX_TABLE_POINTS: usize = 1000;
use toml::Spanned;

use adverb_core::Value;
use adverb_motion::bundled::{MOTIONS, POSTURES};
use adverb_motion::config::{self, ConfigError, DidYouMean};

use super::raw::*;
use super::*;

/// The rules of `raw` (read from `text`, at `path`), each section checked by its function below,
/// in file order.
pub(super) fn rules(raw: &RawRules, text: &str, path: &Path) -> Result<Rules, ConfigError> {
    let file = File { text, path };
    let mut emotions = file.emotions(&raw.emotion)?;
    let physical = file.physical(&raw.physical)?;
    let shows = Known {
        file: &file,
        emotions: &emotions,
        physical: &physical,
        calm_name: &raw.conversation.calm_name,
    }
    .emotion_alternatives(&raw.emotion)?;
    for (e, alternatives) in emotions.iter_mut().zip(shows) {
        e.alternatives = alternatives;
    }
    let known = Known {
        file: &file,
        emotions: &emotions,
        physical: &physical,
        calm_name: &raw.conversation.calm_name,
    };
    let s = &raw.start;
    let start_emotion = known.emotion(&s.emotion, "start.emotion")?;
    let greet_emotion = known.emotion(&s.greet_emotion, "start.greet_emotion")?;
    let start_physical = known.physical(&s.physical, "start.physical")?;
    let start_intensity = file.unit(&s.intensity, "start.intensity", false)?;
    let i = &raw.intensity;
    let step = file.unit(&i.step, "intensity.step", true)?;
    let decay = file.unit(&i.decay, "intensity.decay", false)?;
    let decay_per_second = match &i.decay_per_second {
        Some(v) => file.unit(v, "intensity.decay_per_second", false)?,
        None => 0.0,
    };
    let opposite_steps = file.opposite_steps(&i.opposite_steps)?;
    let flip = file.flip(&i.flip)?;
    let (min_bpm, max_bpm) = file.heartbeat(&raw.heartbeat)?;
    let patterns = raw.action.len() + raw.trigger.len() + raw.capture.len();
    if patterns > MAX_PATTERNS {
        return Err(ConfigError::invalid(
            path,
            None,
            "trigger",
            format!(
                "{patterns} patterns (actions, triggers and captures): a rules file holds at most \
                 {MAX_PATTERNS}"
            ),
        ));
    }
    let actions = known.actions(&raw.action)?;
    let triggers = known.triggers(&raw.trigger)?;
    let mut warnings = file.overlapping(&raw.trigger, &triggers);
    let patterns = raw
        .action
        .iter()
        .map(|a| {
            (
                a.span(),
                format!("action.{}.pattern", a.get_ref().name),
                &a.get_ref().pattern,
            )
        })
        .chain(raw.trigger.iter().map(|t| {
            let key = format!("trigger.{}.pattern", t.get_ref().name);
            (t.span(), key, &t.get_ref().pattern)
        }));
    warnings
        .extend(patterns.filter_map(|(span, key, pattern)| file.unmatchable(span, &key, pattern)));
    let captures = file.captures(&raw.capture)?;
    let trends = known.trends(&raw.trend, &triggers, raw.trends.window)?;
    let gestures = file.gestures(&raw.conversation.gestures)?;
    let commands = file.commands(&raw.commands)?;
    let blend_s = match raw
        .transitions
        .as_ref()
        .and_then(|t| t.get_ref().blend_s.as_ref())
    {
        Some(v) => file.seconds(v, "transitions.blend_s")?,
        None => 0.0,
    };
    let chain = known.stages(&raw.chain.stage, None)?;
    let (emotion_chains, region_chains) = known.own_chains(&raw.chain)?;
    Ok(Rules {
        path: path.to_path_buf(),
        start_emotion,
        start_intensity,
        start_physical,
        greet_emotion,
        greet_motion: file.motion(&s.greet_motion, "start.greet_motion")?,
        step,
        decay,
        decay_per_second,
        opposite_steps,
        flip,
        min_bpm,
        max_bpm,
        calm_name: raw.conversation.calm_name.clone(),
        emotions,
        physical,
        actions,
        triggers,
        captures,
        trend_window: raw.trends.window,
        trends,
        gestures,
        blend_s,
        commands,
        chain,
        emotion_chains,
        region_chains,
        warnings,
    })
}

/// The rules text being checked, for errors with its path and lines.
struct File<'a> {
    text: &'a str,
    path: &'a Path,
}

type Span = std::ops::Range<usize>;

impl File<'_> {
    /// A motion or posture as the rules name it: a bundled name as it is, a relative `.csv`
    /// path from the rules file's folder (not from wherever adverb was started).
    fn beside(&self, name: &str) -> String {
        let path = Path::new(name);
        if name.ends_with(".csv") && path.is_relative() {
            let folder = self.path.parent().unwrap_or(Path::new(""));
            return folder.join(path).display().to_string();
        }
        name.to_string()
    }

    /// A warning for a pattern no typed line can match: one holding a control character, as a
    /// double-quoted TOML string makes of `\b` (a backspace) — the file loads, the trigger
    /// never fires.
    fn unmatchable(&self, span: Span, key: &str, pattern: &str) -> Option<String> {
        let line = config::line_of(self.text, span.start);
        let at = format!("{}:{line}: warning: `{key}`", self.path.display());
        // The sentence is trimmed before the rules see it: no space at either end. (`^\s*` and
        // `^\s?` allow none, and are fine.)
        let leading = ["^\\s", "^ "]
            .into_iter()
            .find(|e| pattern.starts_with(e) && !pattern[e.len()..].starts_with(['*', '?', '{']));
        let trailing = ["\\s$", " $", "\\s+$", " +$"]
            .into_iter()
            .find(|e| pattern.ends_with(e));
        if let Some(edge) = leading.or(trailing) {
            return Some(format!(
                "{at} wants a space at the sentence's edge (`{edge}`), but the sentence is trimmed \
                 before the rules see it, so it never matches; drop the `{edge}`"
            ));
        }
        if Regex::new(pattern).is_ok_and(|r| r.is_match("")) {
            return Some(format!(
                "{at} matches an empty sentence, so it fires on every sentence; an empty \
                 alternative (`(good|)`) or a `*` on everything (`(good)*`) is the usual cause"
            ));
        }
        let c = pattern.chars().find(|c| c.is_control() && *c != '\t')?;
        let fix = match c {
            '\u{8}' => "a double-quoted TOML string makes `\\b` a backspace: write the pattern in \
                         single quotes ('\\b(good|great)\\b') or as \"\\\\b\""
                .to_string(),
            _ => "write the pattern in single quotes, where a backslash stays a backslash".into(),
        };
        Some(format!(
            "{at} holds the control character U+{:04X}, which no typed line holds, so it never \
             matches; {fix}",
            c as u32
        ))
    }

    /// An error about `key`, at its own line in the table at `span`.
    fn bad(&self, span: Span, key: &str, message: impl Into<String>) -> ConfigError {
        ConfigError::invalid_at_key(self.path, self.text, span, key, message)
    }

    /// A case-insensitive regex, within [`MAX_REGEX_BYTES`] compiled.
    fn regex(&self, span: Span, key: &str, pattern: &str) -> Result<Regex, ConfigError> {
        RegexBuilder::new(pattern)
            .case_insensitive(true)
            .size_limit(MAX_REGEX_BYTES)
            .dfa_size_limit(MAX_REGEX_BYTES)
            .build()
            .map_err(|e| match e {
                regex::Error::CompiledTooBig(_) => self.bad(
                    span,
                    key,
                    format!(
                        "compiles to more than {} KiB (a pattern such as \\w{{50}} repeats a large \
                         class); write it shorter",
                        MAX_REGEX_BYTES >> 10
                    ),
                ),
                e => self.bad(span, key, format!("not a valid regex: {e}")),
            })
    }

    /// Emotions: unique names, three regions each, opposites that name each other.
    fn emotions(&self, raw: &[Spanned<RawEmotion>]) -> Result<Vec<EmotionRule>, ConfigError> {
        let mut emotions: Vec<EmotionRule> = Vec::new();
        for e in raw {
            let (span, e) = (e.span(), e.get_ref());
            if emotions.iter().any(|x| x.name == e.name) {
                let message = format!("`{}` is declared twice", e.name);
                return Err(self.bad(span, "emotion.name", message));
            }
            if e.regions.len() != 3 {
                let key = format!("emotion.{}.regions", e.name);
                let message = format!(
                    "needs 3 names (mild, basic, intense), got {}",
                    e.regions.len()
                );
                return Err(self.bad(span, &key, message));
            }
            let colour = match &e.colour {
                Some(c) if palette::is_colour(c) => c.clone(),
                Some(c) => {
                    let key = format!("emotion.{}.colour", e.name);
                    return Err(self.bad(span, &key, format!("`{c}` is not a #rrggbb colour")));
                }
                None => palette::default_colour(&e.name, &e.regions, emotions.len()).to_string(),
            };
            emotions.push(EmotionRule {
                name: e.name.clone(),
                opposite: e.opposite.clone(),
                regions: e.regions.clone(),
                motion: e.motion.clone(),
                alternatives: Vec::new(),
                colour,
            });
        }
        let declared: Vec<&str> = emotions.iter().map(|e| e.name.as_str()).collect();
        // An emotion that is its own opposite first, so the mistake is blamed where it is.
        for (e, raw_e) in emotions.iter().zip(raw) {
            let key = format!("emotion.{}.opposite", e.name);
            if e.opposite == e.name {
                let message = format!("`{}` cannot be its own opposite", e.name);
                return Err(self.bad(raw_e.span(), &key, message));
            }
            if !declared.contains(&e.opposite.as_str()) {
                let message = format!(
                    "no emotion `{}` is declared ({}declared: {})",
                    e.opposite,
                    DidYouMean::among(&e.opposite, declared.iter().copied()),
                    declared.join(", ")
                );
                return Err(self.bad(raw_e.span(), &key, message));
            }
            let motion = Spanned::new(raw_e.span(), e.motion.clone());
            self.motion(&motion, &format!("emotion.{}.motion", e.name))?;
        }
        for (e, raw_e) in emotions.iter().zip(raw) {
            let key = format!("emotion.{}.opposite", e.name);
            match emotions.iter().find(|x| x.name == e.opposite) {
                Some(o) if o.opposite == e.name => {}
                Some(o) => {
                    let message = format!(
                        "is `{}`, but `{}`'s opposite is `{}`: opposites name each other",
                        e.opposite, o.name, o.opposite
                    );
                    return Err(self.bad(raw_e.span(), &key, message));
                }
                None => unreachable!("checked above"),
            }
        }
        Ok(emotions)
    }

    /// Physical states: weight and shift in range; a posture becomes a posture stage.
    fn physical(
        &self,
        raw: &BTreeMap<String, Spanned<RawPhysical>>,
    ) -> Result<BTreeMap<String, PhysicalRule>, ConfigError> {
        let mut physical = BTreeMap::new();
        for (name, p) in raw {
            let (span, p) = (p.span(), p.get_ref());
            if !(0.0..=1.0).contains(&p.weight) {
                let key = format!("physical.{name}.weight");
                return Err(self.bad(span, &key, "must be within 0..=1"));
            }
            if !(-1.0..=1.0).contains(&p.shift) {
                let key = format!("physical.{name}.shift");
                return Err(self.bad(span, &key, "must be within -1..=1"));
            }
            let posture_name = self.beside(&p.posture);
            if !p.posture.is_empty()
                && let Err(e) = adverb_motion::posture::Posture::resolve(&posture_name)
            {
                let key = format!("physical.{name}.posture");
                return Err(self.bad(span, &key, problem(&e, &posture_name, POSTURES)));
            }
            let posture = PostureEffect::bundled();
            let stages = match p.posture.is_empty() {
                true => Vec::new(),
                false => vec![StageRule {
                    effect: posture.effect.clone(),
                    params: BTreeMap::from([
                        (
                            posture.posture.clone(),
                            ParamRule::Constant(Value::Text(posture_name.clone())),
                        ),
                        (
                            posture.weight.clone(),
                            ParamRule::Constant(Value::Float(p.weight)),
                        ),
                    ]),
                    line: config::line_of(self.text, span.start),
                    param_at: BTreeMap::new(),
                    when: When::default(),
                }],
            };
            let rule = PhysicalRule {
                posture: p.posture.clone(),
                weight: p.weight,
                shift: p.shift,
                stages,
            };
            physical.insert(name.clone(), rule);
        }
        Ok(physical)
    }

    /// A value within 0..=1 (or 0 < x <= 1 when `lo_open`).
    fn unit(&self, v: &Spanned<f64>, key: &str, lo_open: bool) -> Result<f64, ConfigError> {
        let x = *v.get_ref();
        let (ok, range) = match lo_open {
            true => (x > 0.0 && x <= 1.0, "0 < x <= 1"),
            false => ((0.0..=1.0).contains(&x), "0..=1"),
        };
        match ok {
            true => Ok(x),
            false => Err(self.bad(v.span(), key, format!("{x} must be within {range}"))),
        }
    }

    /// A time in seconds: 0 up to [`MAX_BLEND_S`].
    fn seconds(&self, v: &Spanned<f64>, key: &str) -> Result<f64, ConfigError> {
        let x = *v.get_ref();
        match (0.0..=MAX_BLEND_S).contains(&x) {
            true => Ok(x),
            false => Err(self.bad(
                v.span(),
                key,
                format!("{x} s must be within 0..={MAX_BLEND_S} s"),
            )),
        }
    }

    /// Rule 7's steps for an opposite emotion: positive.
    fn opposite_steps(&self, v: &Spanned<f64>) -> Result<f64, ConfigError> {
        let x = *v.get_ref();
        match x > 0.0 && x.is_finite() {
            true => Ok(x),
            false => Err(self.bad(v.span(), "intensity.opposite_steps", "must be positive")),
        }
    }

    /// How a flip leaves the intensity: a formula's name or a fixed intensity.
    fn flip(&self, v: &Spanned<toml::Value>) -> Result<Flip, ConfigError> {
        Ok(match v.get_ref() {
            toml::Value::String(s) if s == "one-minus-previous" => Flip::OneMinusPrevious,
            toml::Value::String(s) if s == "remainder" => Flip::Remainder,
            toml::Value::Float(x) if (0.0..=1.0).contains(x) => Flip::Fixed(*x),
            toml::Value::Integer(x) if (0..=1).contains(x) => Flip::Fixed(*x as f64),
            other => {
                let message = format!(
                    "{other} is not \"one-minus-previous\", \"remainder\" or an intensity 0..=1"
                );
                return Err(self.bad(v.span(), "intensity.flip", message));
            }
        })
    }

    /// The heartbeat range (rule 8).
    fn heartbeat(&self, h: &RawHeartbeat) -> Result<(f64, f64), ConfigError> {
        let (min, max) = (*h.min_bpm.get_ref(), *h.max_bpm.get_ref());
        match min > 0.0 && max >= min {
            true => Ok((min, max)),
            false => {
                let message = format!("needs 0 < min_bpm <= max_bpm (got {min}, {max})");
                Err(self.bad(h.max_bpm.span(), "heartbeat", message))
            }
        }
    }

    /// Context captures: each pattern has a group to capture.
    fn captures(&self, raw: &[Spanned<RawCapture>]) -> Result<Vec<CaptureRule>, ConfigError> {
        raw.iter()
            .map(|c| {
                let (span, c) = (c.span(), c.get_ref());
                let key = format!("capture.{}.pattern", c.variable);
                let pattern = self.regex(span.clone(), &key, &c.pattern)?;
                if pattern.captures_len() < 2 {
                    return Err(self.bad(span, &key, "needs a group ( … ) to capture the value"));
                }
                Ok(CaptureRule {
                    variable: c.variable.clone(),
                    from: c.from,
                    pattern,
                })
            })
            .collect()
    }

    /// The conversational gestures (rule 4): at least one.
    fn gestures(&self, v: &Spanned<Vec<String>>) -> Result<Vec<String>, ConfigError> {
        match v.get_ref().is_empty() {
            true => Err(self.bad(
                v.span(),
                "conversation.gestures",
                "needs at least one motion",
            )),
            false => {
                for g in v.get_ref() {
                    let g = Spanned::new(v.span(), g.clone());
                    self.motion(&g, "conversation.gestures")?;
                }
                Ok(v.get_ref().clone())
            }
        }
    }

    /// Triggers that fire on the same phrase and both stir an emotion (two steps when it is the
    /// same one) or both set the physical state, as warnings naming both lines and the phrase.
    /// (One emotion and one physical state compose: "good night" pleases and tires.) The
    /// phrases tried are the words each pattern spells out (its literal alternatives).
    fn overlapping(&self, raw: &[Spanned<RawTrigger>], triggers: &[TriggerRule]) -> Vec<String> {
        let mut warnings = Vec::new();
        let phrases: Vec<Vec<String>> = raw
            .iter()
            .map(|t| literal_phrases(&t.get_ref().pattern))
            .collect();
        for (i, (a, raw_a)) in triggers.iter().zip(raw).enumerate() {
            for phrase in &phrases[i] {
                let Some((j, (b, raw_b))) = triggers
                    .iter()
                    .zip(raw)
                    .enumerate()
                    .find(|(j, (b, _))| *j != i && b.pattern.is_match(phrase))
                else {
                    continue;
                };
                // Each pair once: from the one declared later, which is usually the new one.
                let (la, lb) = (
                    config::line_of(self.text, raw_a.span().start),
                    config::line_of(self.text, raw_b.span().start),
                );
                if la < lb && phrases[j].iter().any(|p| a.pattern.is_match(p)) {
                    continue;
                }
                let effect = match (&a.emotion, &b.emotion, &a.physical, &b.physical) {
                    (Some(x), Some(y), ..) if x == y => format!("{x} moves two steps"),
                    (Some(x), Some(y), ..) => format!("{x} and {y} are both stirred"),
                    (.., Some(x), Some(y)) => format!("physical states {x} and {y} both set"),
                    // One stirs an emotion, the other sets the physical state: they compose.
                    _ => continue,
                };
                warnings.push(format!(
                    "{}:{la}: warning: trigger `{}` and trigger `{}` (line {lb}) both fire on \"{phrase}\": {effect}",
                    self.path.display(),
                    a.name,
                    b.name
                ));
                break;
            }
        }
        warnings
    }

    /// A motion the robot can play: a bundled name or a readable adverb CSV.
    fn motion(&self, v: &Spanned<String>, key: &str) -> Result<String, ConfigError> {
        let name = self.beside(v.get_ref());
        match adverb_motion::formats::basic_motion(&name) {
            Ok(_) => Ok(name),
            Err(e) => Err(self.bad(v.span(), key, problem(&e, &name, MOTIONS))),
        }
    }

    /// Names that must be unique within a section (`what`): the second of two is an error.
    fn unique(&self, what: &str, names: &[(&str, Span)]) -> Result<(), ConfigError> {
        for (i, (name, span)) in names.iter().enumerate() {
            if let Some((_, first)) = names[..i].iter().find(|(n, _)| n == name) {
                let message = format!(
                    "`{name}` is declared twice (first at line {}); each {what} needs its own name",
                    config::line_of(self.text, first.start)
                );
                return Err(self.bad(span.clone(), &format!("{what}.{name}.name"), message));
            }
        }
        Ok(())
    }

    /// The reserved commands: every one given, no other.
    fn commands(&self, raw: &BTreeMap<String, Spanned<String>>) -> Result<Commands, ConfigError> {
        if let Some((k, v)) = raw
            .iter()
            .find(|(k, _)| !Commands::KEYS.contains(&k.as_str()))
        {
            let message = format!("unknown command (known: {})", Commands::KEYS.join(", "));
            return Err(self.bad(v.span(), &format!("commands.{k}"), message));
        }
        let pattern = |name: &str| -> Result<Regex, ConfigError> {
            let key = format!("commands.{name}");
            let p = raw
                .get(name)
                .ok_or_else(|| ConfigError::invalid(self.path, None, &key, "missing"))?;
            let regex = self.regex(p.span(), &key, p.get_ref())?;
            let (groups, what) = match name {
                "set_mood" => (1, "the physical state"),
                "set_emotion" => (2, "the emotion and the intensity"),
                "play" => (1, "the motion"),
                _ => (0, ""),
            };
            if regex.captures_len() - 1 < groups {
                let message = format!(
                    "needs {groups} group{} ( … ) to capture {what}, has {}",
                    if groups == 1 { "" } else { "s" },
                    regex.captures_len() - 1
                );
                return Err(self.bad(p.span(), &key, message));
            }
            Ok(regex)
        };
        let [set_mood, set_emotion, show_state, hide_state, play, quit] = Commands::KEYS;
        Ok(Commands {
            set_mood: pattern(set_mood)?,
            set_emotion: pattern(set_emotion)?,
            show_state: pattern(show_state)?,
            hide_state: pattern(hide_state)?,
            play: pattern(play)?,
            quit: pattern(quit)?,
        })
    }
}

/// Chains of their own, by the emotion's or region's name.
type Chains = BTreeMap<String, Vec<StageRule>>;

/// The declared emotions and physical states, for the sections that name them.
struct Known<'a> {
    file: &'a File<'a>,
    emotions: &'a [EmotionRule],
    physical: &'a BTreeMap<String, PhysicalRule>,
    /// The name of intensity 0 (a region a stage may be limited to).
    calm_name: &'a str,
}

impl Known<'_> {
    fn emotion_at(&self, span: Span, key: &str, name: &str) -> Result<String, ConfigError> {
        if self.emotions.iter().any(|e| e.name == name) {
            return Ok(name.to_string());
        }
        let declared: Vec<&str> = self.emotions.iter().map(|e| e.name.as_str()).collect();
        let message = format!(
            "unknown emotion `{name}` ({}declared: {})",
            DidYouMean::among(name, declared.iter().copied()),
            declared.join(", ")
        );
        Err(self.file.bad(span, key, message))
    }

    fn physical_at(&self, span: Span, key: &str, name: &str) -> Result<String, ConfigError> {
        if self.physical.contains_key(name) {
            return Ok(name.to_string());
        }
        let declared: Vec<&str> = self.physical.keys().map(String::as_str).collect();
        let message = format!(
            "unknown physical state `{name}` ({}declared: {})",
            DidYouMean::among(name, declared.iter().copied()),
            declared.join(", ")
        );
        Err(self.file.bad(span, key, message))
    }

    fn emotion(&self, v: &Spanned<String>, key: &str) -> Result<String, ConfigError> {
        self.emotion_at(v.span(), key, v.get_ref())
    }

    fn physical(&self, v: &Spanned<String>, key: &str) -> Result<String, ConfigError> {
        self.physical_at(v.span(), key, v.get_ref())
    }

    /// Keyword actions (rule 3): each a pattern and its alternatives, the action's own motion
    /// (with its own `when`, if any) the last of them.
    fn actions(&self, raw: &[Spanned<RawAction>]) -> Result<Vec<ActionRule>, ConfigError> {
        let names: Vec<(&str, Span)> = raw
            .iter()
            .map(|a| (a.get_ref().name.as_str(), a.span()))
            .collect();
        self.file.unique("action", &names)?;
        raw.iter()
            .map(|a| {
                let (span, a) = (a.span(), a.get_ref());
                let prefix = format!("action.{}", a.name);
                let own = match &a.motion {
                    Some(motion) => Some(RawAlternative {
                        when: None,
                        motion: motion.clone(),
                        flow: a.flow,
                        music: a.music.clone(),
                        stir: a.stir.clone(),
                    }),
                    None => {
                        let stray = [
                            ("flow", a.flow.is_some()),
                            ("music", a.music.is_some()),
                            ("stir", a.stir.is_some()),
                            ("when", a.when.is_some()),
                        ];
                        if let Some((key, _)) = stray.iter().find(|(_, given)| *given) {
                            let message = "belongs with a motion: give the action a `motion`, \
                                           or move it into an [[action.alternative]]";
                            return Err(self.file.bad(span, &format!("{prefix}.{key}"), message));
                        }
                        if a.alternative.is_empty() {
                            let message = "an action needs a motion, or [[action.alternative]] \
                                           tables that each have one";
                            return Err(self.file.bad(span, &format!("{prefix}.motion"), message));
                        }
                        None
                    }
                };
                let mut alternatives = Vec::new();
                for (i, alt) in a.alternative.iter().enumerate() {
                    let key = format!("{prefix}.alternative.{}", i + 1);
                    alternatives.push(self.alternative(alt.span(), alt.get_ref(), &key, true)?);
                }
                if let Some(own) = &own {
                    let mut own = self.alternative(span.clone(), own, &prefix, true)?;
                    if let Some(when) = &a.when {
                        own.when = self.when(span.clone(), when, &format!("{prefix}.when"))?;
                    }
                    alternatives.push(own);
                }
                self.unreachable_alternatives(span.clone(), &prefix, &alternatives)?;
                Ok(ActionRule {
                    name: a.name.clone(),
                    pattern: self
                        .file
                        .regex(span, &format!("{prefix}.pattern"), &a.pattern)?,
                    alternatives,
                })
            })
            .collect()
    }

    /// Each emotion's `[[emotion.alternative]]` tables (how it shows in some states), then its
    /// own motion as the fallback.
    fn emotion_alternatives(
        &self,
        raw: &[Spanned<RawEmotion>],
    ) -> Result<Vec<Vec<Alternative>>, ConfigError> {
        raw.iter()
            .map(|e| {
                let (span, e) = (e.span(), e.get_ref());
                let prefix = format!("emotion.{}", e.name);
                let mut alternatives = Vec::new();
                for (i, alt) in e.alternative.iter().enumerate() {
                    let key = format!("{prefix}.alternative.{}", i + 1);
                    let a = self.alternative(alt.span(), alt.get_ref(), &key, false)?;
                    if let Some(other) = a.when.emotions.iter().find(|x| **x != e.name) {
                        let message = format!(
                            "an alternative of {}'s limited to {other} never applies",
                            e.name
                        );
                        return Err(self.file.bad(alt.span(), &format!("{key}.when"), message));
                    }
                    alternatives.push(a);
                }
                alternatives.push(Alternative {
                    when: When::default(),
                    motion: self.file.beside(&e.motion),
                    flow: Flow::Free,
                    music: None,
                    stir: None,
                    line: config::line_of(self.file.text, span.start),
                });
                self.unreachable_alternatives(span, &prefix, &alternatives)?;
                Ok(alternatives)
            })
            .collect()
    }

    /// One alternative: a motion that exists, a `when` of declared names, a declared emotion
    /// to stir (`stir` only where it may be: actions).
    fn alternative(
        &self,
        span: Span,
        raw: &RawAlternative,
        prefix: &str,
        may_stir: bool,
    ) -> Result<Alternative, ConfigError> {
        let motion = Spanned::new(span.clone(), raw.motion.clone());
        let motion = self.file.motion(&motion, &format!("{prefix}.motion"))?;
        let when = match &raw.when {
            Some(w) => self.when(span.clone(), w, &format!("{prefix}.when"))?,
            None => When::default(),
        };
        let stir = match &raw.stir {
            Some(_) if !may_stir => {
                let message = "an emotion's motion stirs nothing (the emotion is already felt); \
                               `stir` belongs to actions";
                return Err(self.file.bad(span, &format!("{prefix}.stir"), message));
            }
            Some(e) => Some(self.emotion_at(span.clone(), &format!("{prefix}.stir"), e)?),
            None => None,
        };
        Ok(Alternative {
            when,
            motion,
            flow: raw.flow.unwrap_or(Flow::Free),
            music: raw.music.clone(),
            stir,
            line: config::key_line(self.file.text, span, "motion"),
        })
    }

    /// A `when` table of declared emotions, regions and physical states.
    fn when(&self, span: Span, raw: &RawWhen, key: &str) -> Result<When, ConfigError> {
        for e in &raw.emotion.0 {
            self.emotion_at(span.clone(), &format!("{key}.emotion"), e)?;
        }
        for r in &raw.region.0 {
            self.region_at(span.clone(), &format!("{key}.region"), r)?;
        }
        for p in &raw.physical.0 {
            self.physical_at(span.clone(), &format!("{key}.physical"), p)?;
        }
        Ok(When {
            emotions: raw.emotion.0.clone(),
            regions: raw.region.0.clone(),
            physical: raw.physical.0.clone(),
        })
    }

    /// An alternative after one without `when` can never be chosen: an error at it.
    fn unreachable_alternatives(
        &self,
        span: Span,
        prefix: &str,
        alternatives: &[Alternative],
    ) -> Result<(), ConfigError> {
        let fallback = alternatives.iter().position(|a| a.when == When::default());
        match fallback {
            Some(i) if i + 1 < alternatives.len() => {
                let (first, next) = (&alternatives[i], &alternatives[i + 1]);
                let message = format!(
                    "the alternative at line {} has no `when`, so it always applies and the one at \
                     line {} is never chosen: give it a `when`, or move it last",
                    first.line, next.line
                );
                Err(self
                    .file
                    .bad(span, &format!("{prefix}.alternative"), message))
            }
            _ => Ok(()),
        }
    }

    /// Triggers (rule 5): each stirs a declared emotion and/or sets a declared physical state.
    fn triggers(&self, raw: &[Spanned<RawTrigger>]) -> Result<Vec<TriggerRule>, ConfigError> {
        let names: Vec<(&str, Span)> = raw
            .iter()
            .map(|t| (t.get_ref().name.as_str(), t.span()))
            .collect();
        self.file.unique("trigger", &names)?;
        raw.iter()
            .map(|t| {
                let (span, t) = (t.span(), t.get_ref());
                let key = |k: &str| format!("trigger.{}.{k}", t.name);
                if t.emotion.is_none() && t.physical.is_none() {
                    let message = "a trigger needs an emotion or a physical state";
                    return Err(self.file.bad(span, &key("emotion"), message));
                }
                Ok(TriggerRule {
                    name: t.name.clone(),
                    pattern: self.file.regex(span.clone(), &key("pattern"), &t.pattern)?,
                    emotion: t
                        .emotion
                        .as_deref()
                        .map(|e| self.emotion_at(span.clone(), &key("emotion"), e))
                        .transpose()?,
                    physical: t
                        .physical
                        .as_deref()
                        .map(|p| self.physical_at(span.clone(), &key("physical"), p))
                        .transpose()?,
                })
            })
            .collect()
    }

    /// A chain's stages (the shared chain, or `of` an emotion's own): each parameter a constant
    /// or a table of intensity, each limit a declared emotion, region or physical state.
    fn stages(
        &self,
        raw: &[Spanned<RawStage>],
        of: Option<&str>,
    ) -> Result<Vec<StageRule>, ConfigError> {
        raw.iter()
            .map(|stage| {
                let (span, stage) = (stage.span(), stage.get_ref());
                let effect = stage.effect.get_ref();
                let line = config::line_of(self.file.text, stage.effect.span().start);
                let prefix = match of {
                    Some(own) => format!("chain.{own}.stage.{effect}"),
                    None => format!("chain.stage.{effect}"),
                };
                let mut params = BTreeMap::new();
                let mut param_at = BTreeMap::new();
                for (key, value) in &stage.params {
                    param_at.insert(
                        key.clone(),
                        config::position(self.file.text, value.span().start),
                    );
                    let key_path = format!("{prefix}.params.{key}");
                    let mut rule = param_rule(value.get_ref())
                        .map_err(|m| self.file.bad(value.span(), &key_path, m))?;
                    // A posture by name is checked here, where its line is known (a path is
                    // from the rules file's folder).
                    let posture = PostureEffect::bundled();
                    if *effect == posture.effect && *key == posture.posture {
                        match &mut rule {
                            ParamRule::Constant(Value::Text(name)) => {
                                *name = self.file.beside(name)
                            }
                            ParamRule::Steps(steps) => {
                                for (_, v) in steps {
                                    if let Value::Text(name) = v {
                                        *name = self.file.beside(name);
                                    }
                                }
                            }
                            _ => {}
                        }
                        for x in rule.breakpoints() {
                            if let Value::Text(name) = rule.at(x)
                                && !name.is_empty()
                                && let Err(e) = adverb_motion::posture::Posture::resolve(&name)
                            {
                                let message = problem(&e, &name, POSTURES);
                                return Err(self.file.bad(value.span(), &key_path, message));
                            }
                        }
                    }
                    params.insert(key.clone(), rule);
                }
                let when = When {
                    emotions: stage.emotion.0.clone(),
                    regions: stage.region.0.clone(),
                    physical: stage.physical.0.clone(),
                };
                for e in &when.emotions {
                    self.emotion_at(span.clone(), &format!("{prefix}.emotion"), e)?;
                    if let Some(own) = of.and_then(|o| o.strip_prefix("emotion."))
                        && own != e
                    {
                        let message =
                            format!("a stage of {own}'s own chain limited to {e} never applies");
                        return Err(self.file.bad(span, &format!("{prefix}.emotion"), message));
                    }
                }
                for r in &when.regions {
                    self.region_at(span.clone(), &format!("{prefix}.region"), r)?;
                }
                for p in &when.physical {
                    self.physical_at(span.clone(), &format!("{prefix}.physical"), p)?;
                }
                Ok(StageRule {
                    effect: effect.clone(),
                    params,
                    line,
                    param_at,
                    when,
                })
            })
            .collect()
    }

    /// The chains of their own: by emotion (each a declared one) and by region (each a
    /// declared region or the calm name).
    fn own_chains(&self, raw: &RawChain) -> Result<(Chains, Chains), ConfigError> {
        let mut by_emotion = BTreeMap::new();
        for (name, stages) in &raw.emotion {
            self.emotion_at(stages.span(), &format!("chain.emotion.{name}"), name)?;
            let chain = self.stages(&stages.stage, Some(&format!("emotion.{name}")))?;
            by_emotion.insert(name.clone(), chain);
        }
        let mut by_region = BTreeMap::new();
        for (name, stages) in &raw.region {
            self.region_at(stages.span(), &format!("chain.region.{name}"), name)?;
            let chain = self.stages(&stages.stage, Some(&format!("region.{name}")))?;
            by_region.insert(name.clone(), chain);
        }
        if raw.stage.is_empty() {
            let missing: Vec<&str> = self
                .emotions
                .iter()
                .map(|e| e.name.as_str())
                .filter(|e| !by_emotion.contains_key(*e))
                .collect();
            if !missing.is_empty() {
                let message = format!(
                    "no shared chain ([[chain.stage]]), and no chain of their own for: {}",
                    missing.join(", ")
                );
                return Err(ConfigError::invalid(self.file.path, None, "chain", message));
            }
        }
        Ok((by_emotion, by_region))
    }

    /// Every region name a chain may be limited to: the emotions' and the calm name.
    fn regions(&self) -> Vec<&str> {
        self.emotions
            .iter()
            .flat_map(|e| e.regions.iter().map(String::as_str))
            .chain([self.calm_name])
            .collect()
    }

    fn region_at(&self, span: Span, key: &str, name: &str) -> Result<(), ConfigError> {
        let regions = self.regions();
        if regions.contains(&name) {
            return Ok(());
        }
        let message = format!(
            "unknown region `{name}` ({}declared: {})",
            DidYouMean::among(name, regions.iter().copied()),
            regions.join(", ")
        );
        Err(self.file.bad(span, key, message))
    }

    /// Trends (rule 7): a declared trigger, seen at most `window` times.
    fn trends(
        &self,
        raw: &[Spanned<RawTrend>],
        triggers: &[TriggerRule],
        window: usize,
    ) -> Result<Vec<TrendRule>, ConfigError> {
        if window == 0 {
            let path = self.file.path;
            return Err(ConfigError::invalid(
                path,
                None,
                "trends.window",
                "must be at least 1",
            ));
        }
        let names: Vec<(&str, Span)> = raw
            .iter()
            .map(|t| (t.get_ref().name.as_str(), t.span()))
            .collect();
        self.file.unique("trend", &names)?;
        raw.iter()
            .map(|t| {
                let (span, t) = (t.span(), t.get_ref());
                if !triggers.iter().any(|x| x.name == t.trigger) {
                    let key = format!("trend.{}.trigger", t.name);
                    let message = format!("no trigger named `{}`", t.trigger);
                    return Err(self.file.bad(span, &key, message));
                }
                if t.at_least == 0 || t.at_least > window {
                    let key = format!("trend.{}.at_least", t.name);
                    let message = format!("must be within 1..={window} (the trend window)");
                    return Err(self.file.bad(span, &key, message));
                }
                let emotion_key = format!("trend.{}.emotion", t.name);
                Ok(TrendRule {
                    name: t.name.clone(),
                    trigger: t.trigger.clone(),
                    at_least: t.at_least,
                    emotion: t
                        .emotion
                        .as_deref()
                        .map(|e| self.emotion_at(span.clone(), &emotion_key, e))
                        .transpose()?,
                })
            })
            .collect()
    }
}

/// The phrases a pattern spells out, as examples of what it fires on: `\b(kill|scary)\b` gives
/// `kill` and `scary`; a pattern with classes or repetition (`\w+`) gives those it can.
pub(super) fn literal_phrases(pattern: &str) -> Vec<String> {
    use regex_syntax::hir::literal::Extractor;
    let Ok(hir) = regex_syntax::Parser::new().parse(pattern) else {
        return Vec::new();
    };
    let seq = Extractor::new().extract(&hir);
    seq.literals()
        .unwrap_or_default()
        .iter()
        .filter_map(|l| String::from_utf8(l.as_bytes().to_vec()).ok())
        .filter(|p| !p.trim().is_empty())
        .collect()
}

/// What is wrong with a motion or posture the rules name, in the rules' words: for a name that
/// is not bundled, the bundled ones and the nearest; for a file, its own error.
fn problem(e: &ConfigError, name: &str, bundled: &[(&str, &str)]) -> String {
    if name.ends_with(".csv") {
        return e.to_string();
    }
    let known: Vec<&str> = bundled
        .iter()
        .map(|(f, _)| f.trim_end_matches(".csv"))
        .collect();
    format!(
        "no bundled `{name}` ({}bundled: {}; or give a path to a .csv file)",
        DidYouMean::among(name, known.iter().copied()),
        known.join(", ")
    )
}

/// A chain parameter as written: a constant, or `{ intensity = [[x, value], …] }`.
pub(super) fn param_rule(value: &toml::Value) -> Result<ParamRule, String> {
    let table = match value {
        toml::Value::Table(t) if t.len() == 1 && t.contains_key("intensity") => &t["intensity"],
        toml::Value::Table(t) => {
            let keys: Vec<&str> = t.keys().map(String::as_str).collect();
            return Err(format!(
                "a function of intensity is written {{ intensity = [[0.0, a], [1.0, b]] }} (got the keys {})",
                keys.join(", ")
            ));
        }
        other => return constant(other).map(ParamRule::Constant),
    };
    let number = |v: &toml::Value| match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let Some(rows) = table.as_array().filter(|r| !r.is_empty()) else {
        return Err("`intensity` needs a non-empty list of [intensity, value] pairs".into());
    };
    if rows.len() > MAX_TABLE_POINTS {
        return Err(format!(
            "{} points: an intensity table has at most {MAX_TABLE_POINTS} (intensity only runs \
             over 0..=1)",
            rows.len()
        ));
    }
    // (intensity, the value as written); the shape of the first decides the kind of table.
    let mut pairs: Vec<(f64, &toml::Value)> = Vec::new();
    for row in rows {
        let pair = row.as_array().filter(|p| p.len() == 2);
        let Some(pair) = pair else {
            return Err(format!("{row} is not an [intensity, value] pair"));
        };
        let Some(x) = number(&pair[0]).filter(|x| (0.0..=1.0).contains(x)) else {
            return Err(format!("{} is not an intensity within 0..=1", pair[0]));
        };
        if let Some(prev) = pairs.last()
            && x <= prev.0
        {
            return Err(format!("intensities must ascend: {x} after {}", prev.0));
        }
        pairs.push((x, &pair[1]));
    }
    if matches!(pairs[0].1, toml::Value::String(_) | toml::Value::Boolean(_)) {
        let mut steps = Vec::new();
        for (x, v) in &pairs {
            let value = match v {
                toml::Value::String(s) => Value::Text(s.clone()),
                toml::Value::Boolean(b) => Value::Bool(*b),
                other => {
                    return Err(format!(
                        "{other}: a table of words or booleans holds only those"
                    ));
                }
            };
            if std::mem::discriminant(&value) != std::mem::discriminant(&steps_kind(pairs[0].1)) {
                return Err(format!(
                    "every value must have the same type as the first ({})",
                    pairs[0].1
                ));
            }
            steps.push((*x, value));
        }
        return Ok(ParamRule::Steps(steps));
    }
    let list = matches!(pairs[0].1, toml::Value::Array(_));
    let whole = pairs.iter().all(|(_, v)| v.is_integer());
    let mut points: Vec<(f64, Vec<f64>)> = Vec::new();
    for (x, v) in &pairs {
        let values = match v {
            // A list of numbers, or a points table [[x, y], …] flattened as the host sends it.
            toml::Value::Array(_) if list => match constant(v) {
                Ok(Value::FloatList(flat)) => flat,
                _ => return Err(format!("{v} is not a list of numbers or [x, y] points")),
            },
            v if !list => vec![number(v).ok_or_else(|| format!("{v} is not a number"))?],
            v => return Err(format!("{v}: every value must be a list, as the first is")),
        };
        if let Some(prev) = points.last()
            && values.len() != prev.1.len()
        {
            return Err(format!(
                "every value must have the same shape as the first ({}), a points table the \
                 same number of points",
                pairs[0].1
            ));
        }
        points.push((*x, values));
    }
    Ok(ParamRule::Table {
        points,
        list,
        whole,
    })
}

/// The kind of value a words-or-booleans table holds, from its first value.
fn steps_kind(v: &toml::Value) -> Value {
    match v {
        toml::Value::Boolean(b) => Value::Bool(*b),
        _ => Value::Text(String::new()),
    }
}

/// A constant parameter value, typed by how it is written (the spec fits it when the chain is
/// built).
fn constant(value: &toml::Value) -> Result<Value, String> {
    adverb_core::spec::value_from_toml(value, None)
}
