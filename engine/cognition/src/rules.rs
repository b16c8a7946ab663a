//! The interaction rules file (`effect-specs/rules/*.toml`): everything the cognition layer
//! decides by, declared as data. See the bundled `default.toml` for a commented example.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use regex::{Regex, RegexBuilder};
use serde::Deserialize;
use toml::Spanned;

use adverb_core::Value;
use adverb_core::config::{self, ConfigError};

/// A piecewise-linear function of intensity, or a constant: one chain parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamRule {
    /// The same value at every intensity (typed by how it is written: `3` an int, `3.0` a float,
    /// `[[x, y], …]` points; the effect's spec converts ints and floats where it must).
    Constant(Value),
    /// `(intensity, value)` breakpoints, intensity ascending; values are numbers or lists of
    /// numbers of one length, interpolated element-wise and held flat outside the table.
    Table(Vec<(f64, Vec<f64>, bool)>),
}

impl ParamRule {
    /// The value at intensity `x`.
    pub fn at(&self, x: f64) -> Value {
        match self {
            ParamRule::Constant(v) => v.clone(),
            ParamRule::Table(points) => {
                let (first, last) = (&points[0], &points[points.len() - 1]);
                let values: Vec<f64> = if x <= first.0 {
                    first.1.clone()
                } else if x >= last.0 {
                    last.1.clone()
                } else {
                    let i = points
                        .windows(2)
                        .position(|w| x <= w[1].0)
                        .expect("x inside");
                    let (a, b) = (&points[i], &points[i + 1]);
                    let t = (x - a.0) / (b.0 - a.0);
                    a.1.iter().zip(&b.1).map(|(p, q)| p + t * (q - p)).collect()
                };
                let is_list = first.2;
                if is_list {
                    Value::FloatList(values)
                } else {
                    Value::Float(values[0])
                }
            }
        }
    }

    /// The intensities where the function has a corner (for checking every value it can take).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            ParamRule::Constant(_) => vec![0.0],
            ParamRule::Table(points) => points.iter().map(|p| p.0).collect(),
        }
    }
}

/// One stage of the intensity-to-chain mapping.
#[derive(Debug, Clone, PartialEq)]
pub struct StageRule {
    /// The effect id.
    pub effect: String,
    /// Its parameters.
    pub params: BTreeMap<String, ParamRule>,
    /// The line of the stage in the rules file.
    pub line: usize,
}

impl StageRule {
    /// The stage with every parameter's value at intensity `x`.
    pub fn plan(&self, x: f64) -> StagePlan {
        StagePlan {
            effect: self.effect.clone(),
            params: self
                .params
                .iter()
                .map(|(k, v)| (k.clone(), v.at(x)))
                .collect(),
            line: Some(self.line),
        }
    }
}

/// One stage of the chain a response asks for: an effect and typed parameter values, checked
/// against the effect's spec when the chain is built ([`build_chain`]).
#[derive(Debug, Clone, PartialEq)]
pub struct StagePlan {
    /// The effect id.
    pub effect: String,
    /// Its parameter values (the rest take their defaults).
    pub params: BTreeMap<String, Value>,
    /// The line of the rules file the stage comes from.
    pub line: Option<usize>,
}

impl std::fmt::Display for StagePlan {
    /// As `adverb apply` takes it after `--effect`: `resample rate=1.2`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.effect)?;
        for (k, v) in &self.params {
            match v {
                Value::Float(x) => write!(f, " {k}={}", round_3(*x))?,
                Value::FloatList(xs) => {
                    let items: Vec<String> = xs.iter().map(|x| round_3(*x).to_string()).collect();
                    write!(f, " {k}={}", items.join(","))?
                }
                other => write!(f, " {k}={other}")?,
            }
        }
        Ok(())
    }
}

/// A value as the state line shows it: to 3 decimals.
fn round_3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// The chain a plan asks for, built against the loaded effects (each value checked against its
/// spec); errors name `origin` (the rules file) and the stage's line.
pub fn build_chain(
    plan: &[StagePlan],
    origin: &Path,
    effects: &adverb_core::effects::Effects,
) -> Result<adverb_core::chain::Chain, ConfigError> {
    adverb_core::chain::Chain::from_plan(
        plan.iter().map(|s| (s.effect.as_str(), &s.params, s.line)),
        origin,
        effects,
    )
}

/// An emotion: its opposite, the names of its regions, the motion that shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct EmotionRule {
    pub name: String,
    pub opposite: String,
    /// Plutchik's names from mild to intense, e.g. serenity, joy, ecstasy.
    pub regions: Vec<String>,
    /// The basic motion played when this emotion is stirred.
    pub motion: String,
}

/// A physical state: how it shifts the chain, and the stages it adds after it.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalRule {
    /// A posture name or file, empty for none.
    pub posture: String,
    /// How much of the posture.
    pub weight: f64,
    /// Added to the intensity the chain is computed at: negative = smaller and slower.
    pub shift: f64,
    /// The stages this state appends to every chain: the posture's, when it has one.
    pub stages: Vec<StageRule>,
}

/// The bundled effect that a physical state's `posture` and `weight` are written for (the
/// file's shorthand for a stage `{ effect = "posture", params = { posture, weight } }`): its id
/// and its two parameters.
pub const POSTURE_EFFECT: (&str, &str, &str) = ("posture", "posture", "weight");

/// Whether a new action may cut into a running one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Flow {
    /// The motion may be interrupted by the next one.
    Free,
    /// The motion plays to its end before the next starts.
    Bound,
}

impl std::fmt::Display for Flow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Flow::Free => "free",
            Flow::Bound => "bound",
        })
    }
}

/// A keyword that triggers a motion.
#[derive(Debug, Clone)]
pub struct ActionRule {
    pub name: String,
    pub pattern: Regex,
    pub motion: String,
    pub flow: Flow,
    /// A sound file to play with it, if configured.
    pub music: Option<PathBuf>,
}

/// A keyword that stirs an emotion and/or sets a physical state.
#[derive(Debug, Clone)]
pub struct TriggerRule {
    pub name: String,
    pub pattern: Regex,
    pub emotion: Option<String>,
    pub physical: Option<String>,
}

/// Where a context variable is captured from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// The user's sentence.
    Input,
    /// The chatbot's reply.
    Reply,
}

/// A context variable captured by a regex's first group.
#[derive(Debug, Clone)]
pub struct CaptureRule {
    pub variable: String,
    pub from: Source,
    pub pattern: Regex,
}

/// A pattern over the last turns: a trigger seen `at_least` times in the last `window` turns.
#[derive(Debug, Clone)]
pub struct TrendRule {
    pub name: String,
    pub trigger: String,
    pub at_least: usize,
    /// Raise this emotion one more step when the trend holds.
    pub emotion: Option<String>,
}

/// How the intensity of an emotion is left after a flip to its opposite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Flip {
    /// `1 − intensity before the input`: the thesis's formula.
    OneMinusPrevious,
    /// How far below 0 the intensity went.
    Remainder,
    /// A fixed intensity.
    Fixed(f64),
}

/// The reserved direct commands, as patterns.
#[derive(Debug, Clone)]
pub struct Commands {
    pub set_mood: Regex,
    pub set_emotion: Regex,
    pub show_state: Regex,
    pub hide_state: Regex,
    pub play: Regex,
    pub quit: Regex,
}

impl Commands {
    /// Is `sentence` a reserved command (which the chatbot never sees)?
    pub fn matches(&self, sentence: &str) -> bool {
        [
            &self.set_mood,
            &self.set_emotion,
            &self.show_state,
            &self.hide_state,
            &self.play,
            &self.quit,
        ]
        .iter()
        .any(|r| r.is_match(sentence))
    }
}

/// A whole rules file, checked.
#[derive(Debug, Clone)]
pub struct Rules {
    /// Where it came from (for errors and `explain`).
    pub path: PathBuf,
    pub start_emotion: String,
    pub start_intensity: f64,
    pub start_physical: String,
    /// The emotion that rises when an interaction starts (rule 2).
    pub greet_emotion: String,
    /// The motion played when a face appears with no input.
    pub greet_motion: String,
    pub step: f64,
    pub decay: f64,
    /// An opposite emotion lowers the intensity by this many steps (rule 7).
    pub opposite_steps: f64,
    pub flip: Flip,
    pub min_bpm: f64,
    pub max_bpm: f64,
    /// The name of intensity 0, whatever the emotion.
    pub calm_name: String,
    pub emotions: Vec<EmotionRule>,
    pub physical: BTreeMap<String, PhysicalRule>,
    pub actions: Vec<ActionRule>,
    pub triggers: Vec<TriggerRule>,
    pub captures: Vec<CaptureRule>,
    pub trend_window: usize,
    pub trends: Vec<TrendRule>,
    pub gestures: Vec<String>,
    pub commands: Commands,
    pub chain: Vec<StageRule>,
}

// ---- the file as written ----

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRules {
    start: RawStart,
    intensity: RawIntensity,
    heartbeat: RawHeartbeat,
    emotion: Vec<Spanned<RawEmotion>>,
    physical: BTreeMap<String, Spanned<RawPhysical>>,
    #[serde(default)]
    action: Vec<Spanned<RawAction>>,
    #[serde(default)]
    trigger: Vec<Spanned<RawTrigger>>,
    #[serde(default)]
    capture: Vec<Spanned<RawCapture>>,
    #[serde(default)]
    trends: RawTrends,
    #[serde(default)]
    trend: Vec<Spanned<RawTrend>>,
    conversation: RawConversation,
    commands: BTreeMap<String, Spanned<String>>,
    chain: RawChain,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStart {
    emotion: Spanned<String>,
    intensity: Spanned<f64>,
    physical: Spanned<String>,
    greet_emotion: Spanned<String>,
    greet_motion: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIntensity {
    step: Spanned<f64>,
    decay: Spanned<f64>,
    opposite_steps: Spanned<f64>,
    flip: Spanned<toml::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHeartbeat {
    min_bpm: Spanned<f64>,
    max_bpm: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEmotion {
    name: String,
    opposite: String,
    regions: Vec<String>,
    motion: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPhysical {
    #[serde(default)]
    posture: String,
    #[serde(default = "one")]
    weight: f64,
    #[serde(default)]
    shift: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAction {
    name: String,
    pattern: String,
    motion: String,
    #[serde(default = "free")]
    flow: Flow,
    #[serde(default)]
    music: Option<PathBuf>,
}

fn free() -> Flow {
    Flow::Free
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrigger {
    name: String,
    pattern: String,
    #[serde(default)]
    emotion: Option<String>,
    #[serde(default)]
    physical: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCapture {
    variable: String,
    from: Source,
    pattern: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrends {
    window: usize,
}

impl Default for RawTrends {
    fn default() -> Self {
        RawTrends { window: 5 }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTrend {
    name: String,
    trigger: String,
    at_least: usize,
    #[serde(default)]
    emotion: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConversation {
    gestures: Spanned<Vec<String>>,
    #[serde(default = "calm")]
    calm_name: String,
}

fn calm() -> String {
    "calm".into()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChain {
    stage: Vec<Spanned<RawStage>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStage {
    effect: String,
    #[serde(default)]
    params: BTreeMap<String, Spanned<toml::Value>>,
}

impl Rules {
    /// The bundled rules by name (`default`), or a rules file by path.
    pub fn resolve(name_or_path: &str) -> Result<Rules, ConfigError> {
        let (text, path) = config::bundled_or_file(
            name_or_path,
            "toml",
            crate::bundled::RULES,
            "effect-specs/rules",
            "rules",
        )?;
        Self::parse(&text, &path)
    }

    /// The bundled default rules (the thesis's behaviour).
    pub fn default_rules() -> Rules {
        Self::resolve("default").expect("the bundled default rules are valid")
    }

    /// Parses and checks rules text; `path` is used in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Rules, ConfigError> {
        let raw: RawRules = config::parse(text, path)?;
        let line = |span: std::ops::Range<usize>| Some(config::line_of(text, span.start));
        let bad = |span: std::ops::Range<usize>, key: &str, msg: String| {
            ConfigError::invalid(path, line(span), key, msg)
        };
        let regex = |span: std::ops::Range<usize>, key: &str, pattern: &str| {
            RegexBuilder::new(pattern)
                .case_insensitive(true)
                .build()
                .map_err(|e| bad(span, key, format!("not a valid regex: {e}")))
        };

        // Emotions and opposites.
        let mut emotions = Vec::new();
        for e in &raw.emotion {
            let (span, e) = (e.span(), e.get_ref());
            if emotions.iter().any(|x: &EmotionRule| x.name == e.name) {
                return Err(bad(
                    span,
                    "emotion.name",
                    format!("`{}` is declared twice", e.name),
                ));
            }
            if e.regions.len() != 3 {
                return Err(bad(
                    span,
                    &format!("emotion.{}.regions", e.name),
                    format!(
                        "needs 3 names (mild, basic, intense), got {}",
                        e.regions.len()
                    ),
                ));
            }
            emotions.push(EmotionRule {
                name: e.name.clone(),
                opposite: e.opposite.clone(),
                regions: e.regions.clone(),
                motion: e.motion.clone(),
            });
        }
        for (e, raw_e) in emotions.iter().zip(&raw.emotion) {
            let other = emotions.iter().find(|x| x.name == e.opposite);
            match other {
                Some(o) if o.opposite == e.name => {}
                Some(o) => {
                    return Err(bad(
                        raw_e.span(),
                        &format!("emotion.{}.opposite", e.name),
                        format!(
                            "`{}`'s opposite is `{}`, not `{}`",
                            o.name, o.opposite, e.name
                        ),
                    ));
                }
                None => {
                    return Err(bad(
                        raw_e.span(),
                        &format!("emotion.{}.opposite", e.name),
                        format!("no emotion `{}` is declared", e.opposite),
                    ));
                }
            }
        }
        let names = || {
            emotions
                .iter()
                .map(|e| e.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let known_emotion = |span: std::ops::Range<usize>, key: &str, name: &str| {
            if emotions.iter().any(|e| e.name == name) {
                Ok(name.to_string())
            } else {
                Err(bad(
                    span,
                    key,
                    format!("unknown emotion `{name}` (declared: {})", names()),
                ))
            }
        };

        // Physical states.
        let mut physical = BTreeMap::new();
        for (name, p) in &raw.physical {
            let (span, p) = (p.span(), p.get_ref());
            if !(0.0..=1.0).contains(&p.weight) {
                return Err(bad(
                    span,
                    &format!("physical.{name}.weight"),
                    "must be within 0..=1".into(),
                ));
            }
            if !(-1.0..=1.0).contains(&p.shift) {
                return Err(bad(
                    span,
                    &format!("physical.{name}.shift"),
                    "must be within -1..=1".into(),
                ));
            }
            let (effect, posture, weight) = POSTURE_EFFECT;
            let stages = match p.posture.is_empty() {
                true => Vec::new(),
                false => vec![StageRule {
                    effect: effect.into(),
                    params: BTreeMap::from([
                        (
                            posture.into(),
                            ParamRule::Constant(Value::Text(p.posture.clone())),
                        ),
                        (weight.into(), ParamRule::Constant(Value::Float(p.weight))),
                    ]),
                    line: config::line_of(text, span.start),
                }],
            };
            physical.insert(
                name.clone(),
                PhysicalRule {
                    posture: p.posture.clone(),
                    weight: p.weight,
                    shift: p.shift,
                    stages,
                },
            );
        }
        let states = || physical.keys().cloned().collect::<Vec<_>>().join(", ");
        let known_physical = |span: std::ops::Range<usize>, key: &str, name: &str| {
            if physical.contains_key(name) {
                Ok(name.to_string())
            } else {
                Err(bad(
                    span,
                    key,
                    format!("unknown physical state `{name}` (declared: {})", states()),
                ))
            }
        };

        // Start, intensity, heartbeat.
        let s = &raw.start;
        let start_emotion = known_emotion(s.emotion.span(), "start.emotion", s.emotion.get_ref())?;
        let greet_emotion = known_emotion(
            s.greet_emotion.span(),
            "start.greet_emotion",
            s.greet_emotion.get_ref(),
        )?;
        let start_physical =
            known_physical(s.physical.span(), "start.physical", s.physical.get_ref())?;
        let unit = |v: &Spanned<f64>, key: &str, lo_open: bool| {
            let x = *v.get_ref();
            let ok = if lo_open {
                x > 0.0 && x <= 1.0
            } else {
                (0.0..=1.0).contains(&x)
            };
            if ok {
                Ok(x)
            } else {
                let range = if lo_open { "0 < x <= 1" } else { "0..=1" };
                Err(bad(v.span(), key, format!("{x} must be within {range}")))
            }
        };
        let start_intensity = unit(&s.intensity, "start.intensity", false)?;
        let i = &raw.intensity;
        let step = unit(&i.step, "intensity.step", true)?;
        let decay = unit(&i.decay, "intensity.decay", false)?;
        let opposite_steps = *i.opposite_steps.get_ref();
        if !(opposite_steps > 0.0 && opposite_steps.is_finite()) {
            return Err(bad(
                i.opposite_steps.span(),
                "intensity.opposite_steps",
                "must be positive".into(),
            ));
        }
        let flip = match i.flip.get_ref() {
            toml::Value::String(s) if s == "one-minus-previous" => Flip::OneMinusPrevious,
            toml::Value::String(s) if s == "remainder" => Flip::Remainder,
            toml::Value::Float(x) if (0.0..=1.0).contains(x) => Flip::Fixed(*x),
            toml::Value::Integer(x) if (0..=1).contains(x) => Flip::Fixed(*x as f64),
            other => {
                return Err(bad(
                    i.flip.span(),
                    "intensity.flip",
                    format!(
                        "{other} is not \"one-minus-previous\", \"remainder\" or an intensity 0..=1"
                    ),
                ));
            }
        };
        let (min_bpm, max_bpm) = (
            *raw.heartbeat.min_bpm.get_ref(),
            *raw.heartbeat.max_bpm.get_ref(),
        );
        if !(min_bpm > 0.0 && max_bpm >= min_bpm) {
            return Err(bad(
                raw.heartbeat.max_bpm.span(),
                "heartbeat",
                format!("needs 0 < min_bpm <= max_bpm (got {min_bpm}, {max_bpm})"),
            ));
        }

        // Actions, triggers, captures, trends.
        let mut actions = Vec::new();
        for a in &raw.action {
            let (span, a) = (a.span(), a.get_ref());
            actions.push(ActionRule {
                name: a.name.clone(),
                pattern: regex(span, &format!("action.{}.pattern", a.name), &a.pattern)?,
                motion: a.motion.clone(),
                flow: a.flow,
                music: a.music.clone(),
            });
        }
        let mut triggers = Vec::new();
        for t in &raw.trigger {
            let (span, t) = (t.span(), t.get_ref());
            let key = |k: &str| format!("trigger.{}.{k}", t.name);
            if t.emotion.is_none() && t.physical.is_none() {
                return Err(bad(
                    span,
                    &key("emotion"),
                    "a trigger needs an emotion or a physical state".into(),
                ));
            }
            triggers.push(TriggerRule {
                name: t.name.clone(),
                pattern: regex(span.clone(), &key("pattern"), &t.pattern)?,
                emotion: t
                    .emotion
                    .as_deref()
                    .map(|e| known_emotion(span.clone(), &key("emotion"), e))
                    .transpose()?,
                physical: t
                    .physical
                    .as_deref()
                    .map(|p| known_physical(span.clone(), &key("physical"), p))
                    .transpose()?,
            });
        }
        let mut captures = Vec::new();
        for c in &raw.capture {
            let (span, c) = (c.span(), c.get_ref());
            let key = format!("capture.{}.pattern", c.variable);
            let pattern = regex(span.clone(), &key, &c.pattern)?;
            if pattern.captures_len() < 2 {
                return Err(bad(
                    span,
                    &key,
                    "needs a group ( … ) to capture the value".into(),
                ));
            }
            captures.push(CaptureRule {
                variable: c.variable.clone(),
                from: c.from,
                pattern,
            });
        }
        if raw.trends.window == 0 {
            return Err(ConfigError::invalid(
                path,
                None,
                "trends.window",
                "must be at least 1",
            ));
        }
        let mut trends = Vec::new();
        for t in &raw.trend {
            let (span, t) = (t.span(), t.get_ref());
            if !triggers.iter().any(|x| x.name == t.trigger) {
                return Err(bad(
                    span,
                    &format!("trend.{}.trigger", t.name),
                    format!("no trigger named `{}`", t.trigger),
                ));
            }
            if t.at_least == 0 || t.at_least > raw.trends.window {
                return Err(bad(
                    span,
                    &format!("trend.{}.at_least", t.name),
                    format!(
                        "must be within 1..={} (the trend window)",
                        raw.trends.window
                    ),
                ));
            }
            trends.push(TrendRule {
                name: t.name.clone(),
                trigger: t.trigger.clone(),
                at_least: t.at_least,
                emotion: t
                    .emotion
                    .as_deref()
                    .map(|e| known_emotion(span.clone(), &format!("trend.{}.emotion", t.name), e))
                    .transpose()?,
            });
        }
        let gestures = raw.conversation.gestures.get_ref().clone();
        if gestures.is_empty() {
            return Err(bad(
                raw.conversation.gestures.span(),
                "conversation.gestures",
                "needs at least one motion".into(),
            ));
        }

        // Reserved commands.
        let cmd = |name: &str| -> Result<Regex, ConfigError> {
            let p = raw.commands.get(name).ok_or_else(|| {
                ConfigError::invalid(path, None, format!("commands.{name}"), "missing")
            })?;
            regex(p.span(), &format!("commands.{name}"), p.get_ref())
        };
        let commands = Commands {
            set_mood: cmd("set_mood")?,
            set_emotion: cmd("set_emotion")?,
            show_state: cmd("show_state")?,
            hide_state: cmd("hide_state")?,
            play: cmd("play")?,
            quit: cmd("quit")?,
        };
        let known_commands = [
            "set_mood",
            "set_emotion",
            "show_state",
            "hide_state",
            "play",
            "quit",
        ];
        if let Some((k, v)) = raw
            .commands
            .iter()
            .find(|(k, _)| !known_commands.contains(&k.as_str()))
        {
            return Err(bad(
                v.span(),
                &format!("commands.{k}"),
                format!("unknown command (known: {})", known_commands.join(", ")),
            ));
        }

        // The chain mapping.
        let mut chain = Vec::new();
        for stage in &raw.chain.stage {
            let stage_line = config::line_of(text, stage.span().start);
            let stage = stage.get_ref();
            let mut params = BTreeMap::new();
            for (key, value) in &stage.params {
                let key_path = format!("chain.stage.{}.params.{key}", stage.effect);
                params.insert(
                    key.clone(),
                    param_rule(value.get_ref()).map_err(|m| bad(value.span(), &key_path, m))?,
                );
            }
            chain.push(StageRule {
                effect: stage.effect.clone(),
                params,
                line: stage_line,
            });
        }

        Ok(Rules {
            path: path.to_path_buf(),
            start_emotion,
            start_intensity,
            start_physical,
            greet_emotion,
            greet_motion: s.greet_motion.clone(),
            step,
            decay,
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
            commands,
            chain,
        })
    }

    /// Checks the chain mapping against the loaded effects at every intensity where a
    /// parameter has a corner (and 0 and 1), and every physical state's stages: an unknown
    /// effect, posture or a value outside its spec is an error with the stage's line.
    pub fn check_effects(
        &self,
        effects: &adverb_core::effects::Effects,
    ) -> Result<(), ConfigError> {
        let mut xs: Vec<f64> = vec![0.0, 1.0];
        for stage in &self.chain {
            for p in stage.params.values() {
                xs.extend(p.breakpoints());
            }
        }
        for &x in &xs {
            let plan: Vec<StagePlan> = self.chain.iter().map(|s| s.plan(x)).collect();
            build_chain(&plan, &self.path, effects)?;
        }
        for p in self.physical.values() {
            let plan: Vec<StagePlan> = p.stages.iter().map(|s| s.plan(0.0)).collect();
            build_chain(&plan, &self.path, effects)?;
        }
        Ok(())
    }

    /// The declared emotion called `name`.
    pub fn emotion(&self, name: &str) -> Option<&EmotionRule> {
        self.emotions.iter().find(|e| e.name == name)
    }
}

/// A chain parameter as written: a constant, or `{ intensity = [[x, value], …] }`.
fn param_rule(value: &toml::Value) -> Result<ParamRule, String> {
    let table = match value {
        toml::Value::Table(t) if t.len() == 1 && t.contains_key("intensity") => &t["intensity"],
        toml::Value::Table(t) => {
            let keys: Vec<&String> = t.keys().collect();
            return Err(format!(
                "a function of intensity is written {{ intensity = [[0.0, a], [1.0, b]] }} (got keys {keys:?})"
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
    let mut points: Vec<(f64, Vec<f64>, bool)> = Vec::new();
    for row in rows {
        let pair = row.as_array().filter(|p| p.len() == 2);
        let Some(pair) = pair else {
            return Err(format!("{row} is not an [intensity, value] pair"));
        };
        let Some(x) = number(&pair[0]).filter(|x| (0.0..=1.0).contains(x)) else {
            return Err(format!("{} is not an intensity within 0..=1", pair[0]));
        };
        let (values, is_list) = match &pair[1] {
            toml::Value::Array(items) => {
                let v: Option<Vec<f64>> = items.iter().map(number).collect();
                (
                    v.ok_or_else(|| format!("{} is not a list of numbers", pair[1]))?,
                    true,
                )
            }
            v => (
                vec![number(v).ok_or_else(|| format!("{v} is not a number"))?],
                false,
            ),
        };
        if let Some(prev) = points.last() {
            if x <= prev.0 {
                return Err(format!("intensities must ascend: {x} after {}", prev.0));
            }
            if values.len() != prev.1.len() || is_list != prev.2 {
                return Err(format!(
                    "every value must have the same shape as the first ({})",
                    pair[1]
                ));
            }
        }
        points.push((x, values, is_list));
    }
    Ok(ParamRule::Table(points))
}

/// A constant parameter value, typed by how it is written.
fn constant(value: &toml::Value) -> Result<Value, String> {
    let number = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    Ok(match value {
        toml::Value::Integer(i) => Value::Int(*i),
        toml::Value::Float(x) => Value::Float(*x),
        toml::Value::Boolean(b) => Value::Bool(*b),
        toml::Value::String(s) => Value::Text(s.clone()),
        toml::Value::Array(items) => {
            let mut flat = Vec::new();
            for item in items {
                match item {
                    toml::Value::Array(pair) if pair.len() == 2 => {
                        for v in pair {
                            flat.push(number(v).ok_or_else(|| format!("{v} is not a number"))?);
                        }
                    }
                    v => flat.push(number(v).ok_or_else(|| format!("{v} is not a number"))?),
                }
            }
            Value::FloatList(flat)
        }
        other => return Err(format!("{other} is not a parameter value")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_rules_load() {
        let r = Rules::default_rules();
        assert_eq!(r.emotions.len(), 8);
        assert_eq!(r.step, 0.25);
        assert_eq!(r.flip, Flip::OneMinusPrevious);
        assert_eq!(r.emotion("joy").unwrap().opposite, "sadness");
    }

    #[test]
    fn tables_interpolate_and_hold() {
        let v: toml::Value =
            toml::from_str::<toml::Table>("x = { intensity = [[0.0, 0.7], [1.0, 2.5]] }").unwrap()
                ["x"]
                .clone();
        let rule = param_rule(&v).unwrap();
        assert_eq!(rule.at(0.5), Value::Float(1.6));
        assert_eq!(rule.at(-1.0), Value::Float(0.7));
        let v: toml::Value =
            toml::from_str::<toml::Table>("x = { intensity = [[0.0, [1, 0.8]], [1.0, [1, 1.6]]] }")
                .unwrap()["x"]
                .clone();
        let rule = param_rule(&v).unwrap();
        assert_eq!(rule.at(0.25), Value::FloatList(vec![1.0, 1.0]));
        for bad in [
            "x = { intensity = [] }",
            "x = { intensity = [[0.5, 1], [0.2, 2]] }",
            "x = { intensity = [[0.0, 1], [1.0, [2]]] }",
            "x = { intensity = [[2.0, 1]] }",
            "x = { slope = 2 }",
        ] {
            let v = toml::from_str::<toml::Table>(bad).unwrap()["x"].clone();
            assert!(param_rule(&v).is_err(), "{bad}");
        }
    }
}
