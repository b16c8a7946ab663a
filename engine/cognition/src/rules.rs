//! The interaction rules file (`effect-specs/rules/*.toml`): everything the cognition layer
//! decides by, declared as data. See the bundled `default.toml` for a commented example.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use regex::{Regex, RegexBuilder};
use serde::Deserialize;
use toml::Spanned;

use adverb_core::Value;
use adverb_motion::bundled::{MOTIONS, POSTURES};
use adverb_motion::config::{self, ConfigError, DidYouMean};

/// A piecewise-linear function of intensity, or a constant: one chain parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamRule {
    /// The same value at every intensity (typed by how it is written: `3` an int, `3.0` a float,
    /// `[[x, y], …]` points; the effect's spec converts ints and floats where it must).
    Constant(Value),
    /// `(intensity, values)` breakpoints, intensity ascending: numbers, lists of numbers, or
    /// points tables (flattened `x0, y0, x1, y1, …`), all of one shape, interpolated element-wise
    /// (a points table point by point) and held flat outside the table.
    Table {
        points: Vec<(f64, Vec<f64>)>,
        /// The values are lists (or points tables), not single numbers.
        list: bool,
        /// Every value is written as an integer: the result is rounded to the nearest one (an
        /// `int` parameter such as kb-interp's `steps`).
        whole: bool,
    },
    /// `(intensity, value)` breakpoints of words or booleans (an `enum`, `text` or `bool`
    /// parameter), intensity ascending: the value of the last breakpoint at or below the
    /// intensity (the first one below them all).
    Steps(Vec<(f64, Value)>),
}

impl ParamRule {
    /// The value at intensity `x`.
    pub fn at(&self, x: f64) -> Value {
        match self {
            ParamRule::Constant(v) => v.clone(),
            ParamRule::Steps(steps) => steps
                .iter()
                .rev()
                .find(|(at, _)| *at <= x)
                .unwrap_or(&steps[0])
                .1
                .clone(),
            ParamRule::Table {
                points,
                list,
                whole,
            } => {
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
                match (list, whole) {
                    (true, _) => Value::FloatList(values),
                    (false, true) => Value::Int(values[0].round() as i64),
                    (false, false) => Value::Float(values[0]),
                }
            }
        }
    }

    /// The intensities where the function has a corner (for checking every value it can take).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            ParamRule::Constant(_) => vec![0.0],
            ParamRule::Table { points, .. } => points.iter().map(|p| p.0).collect(),
            ParamRule::Steps(steps) => steps.iter().map(|p| p.0).collect(),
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
    /// The states it applies in (every state when empty).
    pub when: When,
}

/// The states a chain stage is limited to: a state must match every list that is given, and a
/// list matches when it holds the state's emotion, region or physical state. Empty lists
/// limit nothing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct When {
    pub emotions: Vec<String>,
    /// Region names (`rage`), or the calm name for intensity 0.
    pub regions: Vec<String>,
    pub physical: Vec<String>,
}

impl When {
    /// Why a stage does not apply in this state (`None`: it does).
    pub fn excludes(&self, emotion: &str, region: &str, physical: &str) -> Option<String> {
        let lists = [
            ("emotion", &self.emotions, emotion),
            ("region", &self.regions, region),
            ("physical", &self.physical, physical),
        ];
        lists
            .into_iter()
            .find(|(_, list, value)| !list.is_empty() && !list.iter().any(|x| x == value))
            .map(|(what, list, value)| {
                format!("only for {what} {} (now {value})", list.join(" or "))
            })
    }

    /// `emotion anger, region rage`, or empty for a stage with no limits.
    pub fn describe(&self) -> String {
        let lists = [
            ("emotion", &self.emotions),
            ("region", &self.regions),
            ("physical", &self.physical),
        ];
        let parts: Vec<String> = lists
            .into_iter()
            .filter(|(_, list)| !list.is_empty())
            .map(|(what, list)| format!("{what} {}", list.join(" or ")))
            .collect();
        parts.join(", ")
    }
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
    /// The commands' keys in the rules file's `[commands]`, in the order of the fields above.
    pub const KEYS: [&str; 6] = [
        "set_mood",
        "set_emotion",
        "show_state",
        "hide_state",
        "play",
        "quit",
    ];

    /// Is `sentence` a reserved command (which the chatbot never sees)?
    pub fn matches(&self, sentence: &str) -> bool {
        let Commands {
            set_mood,
            set_emotion,
            show_state,
            hide_state,
            play,
            quit,
        } = self;
        [set_mood, set_emotion, show_state, hide_state, play, quit]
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
    /// How much the intensity falls per second of silence before a turn (0: not at all, the
    /// thesis's behaviour; the robot's mood then changes only with what is said).
    pub decay_per_second: f64,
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
    /// The shared chain: for every emotion without a chain of its own.
    pub chain: Vec<StageRule>,
    /// Chains of their own, by emotion (`[[chain.emotion.sadness.stage]]`).
    pub emotion_chains: BTreeMap<String, Vec<StageRule>>,
    /// Chains of their own, by region (`[[chain.region.calm.stage]]`): before the emotion's.
    pub region_chains: BTreeMap<String, Vec<StageRule>>,
    /// What the file allows but probably does not mean (triggers that overlap), as sentences
    /// with their lines; the commands print them at load.
    pub warnings: Vec<String>,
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
    greet_motion: Spanned<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIntensity {
    step: Spanned<f64>,
    decay: Spanned<f64>,
    #[serde(default)]
    decay_per_second: Option<Spanned<f64>>,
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
    #[serde(default)]
    stage: Vec<Spanned<RawStage>>,
    // Not `Spanned`: `[[chain.emotion.x.stage]]` makes `chain.emotion.x` an implicit table,
    // which has no span; errors take the line of its first stage.
    #[serde(default)]
    emotion: BTreeMap<String, RawStages>,
    #[serde(default)]
    region: BTreeMap<String, RawStages>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStages {
    stage: Vec<Spanned<RawStage>>,
}

impl RawStages {
    /// Where the first stage is (the chain's own table has no span of its own).
    fn span(&self) -> Span {
        self.stage.first().map_or(0..0, |s| s.span())
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStage {
    effect: String,
    #[serde(default)]
    params: BTreeMap<String, Spanned<toml::Value>>,
    #[serde(default)]
    emotion: Names,
    #[serde(default)]
    region: Names,
    #[serde(default)]
    physical: Names,
}

/// One name or a list of names (`emotion = "anger"`, `region = ["rage", "terror"]`).
#[derive(Default)]
struct Names(Vec<String>);

impl<'de> Deserialize<'de> for Names {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Names, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Names;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a name or a list of names")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Names, E> {
                Ok(Names(vec![v.to_string()]))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Names, A::Error> {
                let mut names = Vec::new();
                while let Some(n) = seq.next_element::<String>()? {
                    names.push(n);
                }
                Ok(Names(names))
            }
        }
        d.deserialize_any(Visitor)
    }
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

    /// Parses and checks rules text; `path` is used in errors. serde checks the shape (keys,
    /// types); each section's own rules are checked by one function below, in file order.
    pub fn parse(text: &str, path: &Path) -> Result<Rules, ConfigError> {
        let raw: RawRules = config::parse(text, path)?;
        let file = File { text, path };
        let emotions = file.emotions(&raw.emotion)?;
        let physical = file.physical(&raw.physical)?;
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
        let actions = file.actions(&raw.action)?;
        let triggers = known.triggers(&raw.trigger)?;
        let warnings = file.overlapping(&raw.trigger, &triggers);
        let captures = file.captures(&raw.capture)?;
        let trends = known.trends(&raw.trend, &triggers, raw.trends.window)?;
        let gestures = file.gestures(&raw.conversation.gestures)?;
        let commands = file.commands(&raw.commands)?;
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
            commands,
            chain,
            emotion_chains,
            region_chains,
            warnings,
        })
    }

    /// Checks the chain mapping against the loaded effects at every intensity where a
    /// parameter has a corner (and 0 and 1), and every physical state's stages: an unknown
    /// effect, posture or a value outside its spec is an error with the stage's line.
    pub fn check_effects(
        &self,
        effects: &adverb_core::effects::Effects,
    ) -> Result<(), ConfigError> {
        // Every stage of each chain, whatever it is limited to: all may apply together.
        let own = self
            .emotion_chains
            .values()
            .chain(self.region_chains.values());
        for chain in std::iter::once(&self.chain).chain(own) {
            let mut xs: Vec<f64> = vec![0.0, 1.0];
            for stage in chain {
                for p in stage.params.values() {
                    xs.extend(p.breakpoints());
                }
            }
            for &x in &xs {
                let plan: Vec<StagePlan> = chain.iter().map(|s| s.plan(x)).collect();
                build_chain(&plan, &self.path, effects)?;
            }
        }
        for p in self.physical.values() {
            let plan: Vec<StagePlan> = p.stages.iter().map(|s| s.plan(0.0)).collect();
            build_chain(&plan, &self.path, effects)?;
        }
        Ok(())
    }

    /// The chain a state moves by, and which it is: the region's own (`region calm`), else the
    /// emotion's own (`emotion sadness`), else the shared one (`None`).
    pub fn chain_for(&self, emotion: &str, region: &str) -> (&[StageRule], Option<String>) {
        if let Some(chain) = self.region_chains.get(region) {
            return (chain, Some(format!("region {region}")));
        }
        match self.emotion_chains.get(emotion) {
            Some(chain) => (chain, Some(format!("emotion {emotion}"))),
            None => (&self.chain, None),
        }
    }

    /// The declared emotion called `name`.
    pub fn emotion(&self, name: &str) -> Option<&EmotionRule> {
        self.emotions.iter().find(|e| e.name == name)
    }
}

/// The rules text being checked, for errors with its path and lines.
struct File<'a> {
    text: &'a str,
    path: &'a Path,
}

type Span = std::ops::Range<usize>;

impl File<'_> {
    fn line(&self, span: Span) -> Option<usize> {
        Some(config::line_of(self.text, span.start))
    }

    /// An error at `span` about `key`.
    fn bad(&self, span: Span, key: &str, message: impl Into<String>) -> ConfigError {
        ConfigError::invalid(self.path, self.line(span), key, message)
    }

    /// A case-insensitive regex.
    fn regex(&self, span: Span, key: &str, pattern: &str) -> Result<Regex, ConfigError> {
        RegexBuilder::new(pattern)
            .case_insensitive(true)
            .build()
            .map_err(|e| self.bad(span, key, format!("not a valid regex: {e}")))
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
            emotions.push(EmotionRule {
                name: e.name.clone(),
                opposite: e.opposite.clone(),
                regions: e.regions.clone(),
                motion: e.motion.clone(),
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
            if !p.posture.is_empty()
                && let Err(e) = adverb_motion::posture::Posture::resolve(&p.posture)
            {
                let key = format!("physical.{name}.posture");
                return Err(self.bad(span, &key, problem(&e, &p.posture, POSTURES)));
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
                    line: config::line_of(self.text, span.start),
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

    /// Keyword actions (rule 3).
    fn actions(&self, raw: &[Spanned<RawAction>]) -> Result<Vec<ActionRule>, ConfigError> {
        let names: Vec<(&str, Span)> = raw
            .iter()
            .map(|a| (a.get_ref().name.as_str(), a.span()))
            .collect();
        self.unique("action", &names)?;
        raw.iter()
            .map(|a| {
                let (span, a) = (a.span(), a.get_ref());
                let motion = Spanned::new(span.clone(), a.motion.clone());
                Ok(ActionRule {
                    name: a.name.clone(),
                    pattern: self.regex(span, &format!("action.{}.pattern", a.name), &a.pattern)?,
                    motion: self.motion(&motion, &format!("action.{}.motion", a.name))?,
                    flow: a.flow,
                    music: a.music.clone(),
                })
            })
            .collect()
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
        let name = v.get_ref();
        match adverb_motion::formats::basic_motion(name) {
            Ok(_) => Ok(name.clone()),
            Err(e) => Err(self.bad(v.span(), key, problem(&e, name, MOTIONS))),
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
                let line = config::line_of(self.file.text, span.start);
                let prefix = match of {
                    Some(own) => format!("chain.{own}.stage.{}", stage.effect),
                    None => format!("chain.stage.{}", stage.effect),
                };
                let mut params = BTreeMap::new();
                for (key, value) in &stage.params {
                    let key_path = format!("{prefix}.params.{key}");
                    let rule = param_rule(value.get_ref())
                        .map_err(|m| self.file.bad(value.span(), &key_path, m))?;
                    // A posture by name is checked here, where its line is known.
                    if (stage.effect.as_str(), key.as_str()) == (POSTURE_EFFECT.0, POSTURE_EFFECT.1)
                    {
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
                    effect: stage.effect.clone(),
                    params,
                    line,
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
fn literal_phrases(pattern: &str) -> Vec<String> {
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
fn param_rule(value: &toml::Value) -> Result<ParamRule, String> {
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
        let at = |text: &str, x: f64| {
            let v = toml::from_str::<toml::Table>(text).unwrap()["x"].clone();
            param_rule(&v).unwrap().at(x)
        };
        // Integers stay integers, rounded to the nearest: 2 + 0.3 x (7 - 2) = 3.5 -> 4.
        let steps = "x = { intensity = [[0, 2], [1, 7]] }";
        assert_eq!(at(steps, 0.3), Value::Int(4));
        assert_eq!(at(steps, 0.0), Value::Int(2));
        // Words and booleans by threshold: the last breakpoint at or below.
        let boundary = r#"x = { intensity = [[0.0, "clamp"], [0.6, "reflect"]] }"#;
        assert_eq!(at(boundary, 0.59), Value::Text("clamp".into()));
        assert_eq!(at(boundary, 0.6), Value::Text("reflect".into()));
        assert_eq!(
            at("x = { intensity = [[0.5, true]] }", 0.1),
            Value::Bool(true)
        );
        // A points table point by point: [[0, 0], [1, 1]] to [[0, 0], [1, 3]] at 0.5.
        let table = "x = { intensity = [[0.0, [[0, 0], [1, 1]]], [1.0, [[0, 0], [1, 3]]]] }";
        assert_eq!(at(table, 0.5), Value::FloatList(vec![0.0, 0.0, 1.0, 2.0]));
        for bad in [
            "x = { intensity = [] }",
            "x = { intensity = [[0.5, 1], [0.2, 2]] }",
            "x = { intensity = [[0.0, 1], [1.0, [2]]] }",
            "x = { intensity = [[2.0, 1]] }",
            "x = { slope = 2 }",
            r#"x = { intensity = [[0.0, "clamp"], [1.0, 2]] }"#,
            r#"x = { intensity = [[0.0, "clamp"], [1.0, true]] }"#,
            "x = { intensity = [[0.0, [[0, 0]]], [1.0, [[0, 0], [1, 1]]]] }",
        ] {
            let v = toml::from_str::<toml::Table>(bad).unwrap()["x"].clone();
            assert!(param_rule(&v).is_err(), "{bad}");
        }
    }
}
