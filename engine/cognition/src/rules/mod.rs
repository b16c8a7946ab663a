//! The interaction rules file (`effect-specs/rules/*.toml`): everything the cognition layer
//! decides by, declared as data. See the bundled `default.toml` for a commented example.
//!
//! Three layers: this module is the model the mind reads ([`Rules`] and its parts), `raw` is
//! the file as serde reads it (shapes and types only), and `check` turns the one into the
//! other, section by section, with every error at its line and key.

mod check;
mod raw;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use regex::Regex;
use serde::Deserialize;

use adverb_core::Value;
use adverb_core::spec::{EffectSpec, Role};

use crate::palette;
use adverb_motion::config::{self, ConfigError};
use raw::RawRules;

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
                    // The first breakpoint at or past x, by bisection: a long table costs log n.
                    let i = points.partition_point(|p| p.0 < x) - 1;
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
    /// Where each parameter's value is written: line and column.
    pub param_at: BTreeMap<String, (usize, u32)>,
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

impl StagePlan {
    /// As `adverb apply` takes it after `--effect`, each value as its effect's spec writes it
    /// (`waveshape table=0:0.28,1:0.28`), so a printed chain pastes back as the same chain.
    pub fn args(&self, effects: &adverb_core::effects::Effects) -> String {
        let spec = effects.spec(&self.effect);
        let mut out = self.effect.clone();
        for (k, v) in &self.params {
            let shown = match spec.and_then(|s| s.param(k)) {
                Some(p) => p.kind.show(v),
                None => v.to_string(),
            };
            out.push_str(&format!(" {k}={shown}"));
        }
        out
    }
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
    /// The basic motion played when this emotion is stirred (the fallback of `alternatives`).
    pub motion: String,
    /// How it shows in some states (`[[emotion.alternative]]`), tried in order, then `motion`
    /// as the last, unguarded one.
    pub alternatives: Vec<Alternative>,
    /// `#rrggbb`: the rules' own, or [`crate::palette::default_colour`].
    pub colour: String,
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

/// The effect a physical state's `posture` and `weight` are written for (the file's shorthand
/// for a stage of it): the bundled effect whose spec gives two parameters the roles `posture`
/// and `posture-weight`, with their ids. Read from the specs, not assumed from names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PostureEffect {
    /// The effect's id.
    pub effect: String,
    /// The parameter that names the posture.
    pub posture: String,
    /// The parameter that says how much of it.
    pub weight: String,
}

impl PostureEffect {
    /// The bundled one.
    pub fn bundled() -> &'static PostureEffect {
        static EFFECT: std::sync::OnceLock<PostureEffect> = std::sync::OnceLock::new();
        EFFECT.get_or_init(|| {
            adverb_core::bundled::SPECS
                .iter()
                .filter_map(|(file, text)| EffectSpec::parse(text, Path::new(file)).ok())
                .find_map(|spec| {
                    let posture = spec.param_with(Role::Posture)?.id.clone();
                    let weight = spec.param_with(Role::PostureWeight)?.id.clone();
                    Some(PostureEffect {
                        effect: spec.id.clone(),
                        posture,
                        weight,
                    })
                })
                .expect("a bundled spec declares the posture and posture-weight roles")
        })
    }
}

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

/// A keyword that triggers a motion: the first of its alternatives whose `when` holds (an
/// action none of whose alternatives applies does not fire, and the next action may).
#[derive(Debug, Clone)]
pub struct ActionRule {
    pub name: String,
    pub pattern: Regex,
    /// `[[action.alternative]]` in order, then the action's own `motion` (if it has one).
    pub alternatives: Vec<Alternative>,
}

/// One way of doing an action or showing an emotion, in the states `when` allows.
#[derive(Debug, Clone, PartialEq)]
pub struct Alternative {
    /// The states it is for (every state when empty: a fallback).
    pub when: When,
    pub motion: String,
    pub flow: Flow,
    /// A sound file to play with it, if configured.
    pub music: Option<PathBuf>,
    /// An emotion it stirs, one step, as a trigger would (a refusal out of fear stirs fear).
    pub stir: Option<String>,
    /// Its line in the rules file.
    pub line: usize,
}

impl Alternative {
    /// The first of `alternatives` for this state, with why each one before it did not apply.
    pub fn choose<'a>(
        alternatives: &'a [Alternative],
        emotion: &str,
        region: &str,
        physical: &str,
    ) -> (Option<&'a Alternative>, Vec<String>) {
        let mut passed = Vec::new();
        for a in alternatives {
            match a.when.excludes(emotion, region, physical) {
                None => return (Some(a), passed),
                Some(why) => passed.push(format!("the alternative at line {} is {why}", a.line)),
            }
        }
        (None, passed)
    }

    /// `the alternative at line 130, for emotion fear`, or `the fallback at line 125`.
    pub fn describe(&self) -> String {
        match self.when.describe() {
            w if w.is_empty() => format!("the fallback at line {}", self.line),
            w => format!("the alternative at line {}, for {w}", self.line),
        }
    }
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
    /// How long a change of chain (a new emotion or region) takes to blend in, in seconds: the
    /// next motion cross-fades from the old chain's result to the new one's over it (0: at once,
    /// the thesis's behaviour). See [`adverb_motion::blend::cross_fade`].
    pub blend_s: f64,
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

    /// The emotions in the order Plutchik's wheel draws them: each one not yet placed takes
    /// the next free place and its opposite the place across from it (the bundled rules, which
    /// list opposites in pairs, come out as his wheel: joy, trust, fear, surprise, sadness, …).
    pub fn wheel(&self) -> Vec<&EmotionRule> {
        let n = self.emotions.len();
        let mut places: Vec<Option<&EmotionRule>> = vec![None; n];
        let mut next = 0;
        for e in &self.emotions {
            if places.iter().flatten().any(|p| p.name == e.name) {
                continue;
            }
            while places[next].is_some() {
                next += 1;
            }
            places[next] = Some(e);
            let across = (next + n / 2) % n;
            if let Some(o) = self.emotions.iter().find(|o| o.name == e.opposite)
                && places[across].is_none()
                && !places.iter().flatten().any(|p| p.name == o.name)
            {
                places[across] = Some(o);
            }
        }
        places.into_iter().flatten().collect()
    }

    /// The colour emotion `name` is drawn in: its rule's, or the palette's for a name these
    /// rules do not declare (a past session's, say).
    pub fn colour_of(&self, name: &str) -> String {
        match self.emotions.iter().position(|e| e.name == name) {
            Some(i) => self.emotions[i].colour.clone(),
            None => palette::default_colour(name, &[], self.emotions.len()).to_string(),
        }
    }

    /// Parses and checks rules text; `path` is used in errors. serde checks the shape (keys,
    /// types); each section's own rules are checked by one function below, in file order.
    pub fn parse(text: &str, path: &Path) -> Result<Rules, ConfigError> {
        let raw: RawRules = config::parse(text, path)?;
        check::rules(&raw, text, path)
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
            .iter()
            .map(|(name, c)| (format!("the chain of emotion {name}"), c))
            .chain(
                self.region_chains
                    .iter()
                    .map(|(name, c)| (format!("the chain of region {name}"), c)),
            );
        for (which, chain) in
            std::iter::once(("the shared chain".to_string(), &self.chain)).chain(own)
        {
            let mut xs: Vec<f64> = vec![0.0, 1.0];
            for stage in chain {
                for p in stage.params.values() {
                    xs.extend(p.breakpoints());
                }
            }
            xs.sort_by(f64::total_cmp);
            xs.dedup();
            for &x in &xs {
                let plan: Vec<StagePlan> = chain.iter().map(|s| s.plan(x)).collect();
                // A value out of range says where in the table it is: which chain, which corner.
                build_chain(&plan, &self.path, effects).map_err(|e| ConfigError {
                    kind: adverb_motion::config::ConfigErrorKind::At {
                        error: Box::new(e.kind),
                        at: format!("in {which}, at intensity {x}"),
                    },
                    ..e
                })?;
            }
        }
        for p in self.physical.values() {
            let plan: Vec<StagePlan> = p.stages.iter().map(|s| s.plan(0.0)).collect();
            build_chain(&plan, &self.path, effects)?;
        }
        Ok(())
    }

    /// Checks the rules against `robot`, so that nothing they name fails only when it is
    /// played: every channel list (a parameter with the spec's `channels` role) names its
    /// joints, every posture (the `posture` role, a physical state's posture) sets only its
    /// joints, and every motion the rules can play drives only its joints. An unknown name is
    /// an error at its line, with the nearest joint and all of them listed.
    pub fn check_robot(
        &self,
        effects: &adverb_core::effects::Effects,
        robot: &adverb_motion::robot::RobotProfile,
    ) -> Result<(), ConfigError> {
        let stages = self
            .chain
            .iter()
            .chain(self.emotion_chains.values().flatten())
            .chain(self.region_chains.values().flatten())
            .chain(self.physical.values().flat_map(|p| &p.stages));
        let joints: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
        let not_a_joint = |name: &str| {
            format!(
                "no joint `{name}` on the {} ({}its joints: {})",
                robot.name,
                adverb_motion::config::DidYouMean::among(name, joints.iter().copied()),
                joints.join(", ")
            )
        };
        for stage in stages {
            let Some(spec) = effects.spec(&stage.effect) else {
                continue;
            };
            for role in [Role::Channels, Role::Posture] {
                let Some(param) = spec.param_with(role) else {
                    continue;
                };
                let Some(rule) = stage.params.get(&param.id) else {
                    continue;
                };
                for x in rule.breakpoints() {
                    let Value::Text(names) = rule.at(x) else {
                        continue;
                    };
                    let unknown = match role {
                        Role::Channels => names
                            .split(',')
                            .map(str::trim)
                            .find(|n| !n.is_empty() && !joints.contains(n))
                            .map(not_a_joint),
                        _ => posture_joints(&names, robot)
                            .into_iter()
                            .find(|n| robot.joint(n).is_none())
                            .map(|n| format!("posture `{names}` sets {}", not_a_joint(&n))),
                    };
                    if let Some(message) = unknown {
                        let key = format!("{}.params.{}", stage.effect, param.id);
                        let (line, column) = stage
                            .param_at
                            .get(&param.id)
                            .map_or((stage.line, None), |&(l, c)| (l, Some(c)));
                        let mut e = ConfigError::invalid(&self.path, Some(line), key, message);
                        e.column = column;
                        return Err(e);
                    }
                }
            }
        }
        for (key, name, line) in self.motions() {
            let Ok(motion) = robot.basic_motion(name) else {
                continue; // Named motions were read when the rules were.
            };
            if let Some(c) = motion
                .channels
                .iter()
                .find(|c| robot.joint(&c.name).is_none())
            {
                let message = format!(
                    "motion `{name}` drives {}: it is another robot's motion (give the {} rules \
                     whose motions are its own)",
                    not_a_joint(&c.name),
                    robot.name
                );
                return Err(ConfigError::invalid(&self.path, line, key, message));
            }
        }
        Ok(())
    }

    /// Every basic motion the rules can play: the key that names it, the name, and its line
    /// where the rules keep it.
    fn motions(&self) -> Vec<(String, &str, Option<usize>)> {
        let mut out = vec![("greet_motion".to_string(), self.greet_motion.as_str(), None)];
        for e in &self.emotions {
            let key = format!("emotion.{}.motion", e.name);
            out.push((key, e.motion.as_str(), None));
            for a in &e.alternatives {
                let key = format!("emotion.{}.alternative.motion", e.name);
                out.push((key, a.motion.as_str(), Some(a.line)));
            }
        }
        for action in &self.actions {
            for a in &action.alternatives {
                let key = format!("action.{}.motion", action.name);
                out.push((key, a.motion.as_str(), Some(a.line)));
            }
        }
        out.extend(
            self.gestures
                .iter()
                .map(|g| ("gestures".to_string(), g.as_str(), None)),
        );
        out.retain(|(_, name, _)| !name.is_empty());
        out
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

/// The joints posture `name` sets on `robot` (none when it cannot be read: the rules were
/// checked for that when they were read).
fn posture_joints(name: &str, robot: &adverb_motion::robot::RobotProfile) -> Vec<String> {
    adverb_motion::posture::Posture::resolve(name)
        .map(|p| {
            p.on(robot)
                .angles
                .iter()
                .map(|(joint, _)| joint.clone())
                .collect()
        })
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::check::*;
    use super::*;

    #[test]
    fn the_wheel_puts_opposites_across_and_every_emotion_has_a_colour() {
        let rules = Rules::default_rules();
        let wheel: Vec<&str> = rules.wheel().iter().map(|e| e.name.as_str()).collect();
        // Plutchik's order: joy, trust (acceptance), fear, surprise, sadness, disgust, anger,
        // anticipation (curiosity).
        assert_eq!(
            wheel,
            [
                "joy",
                "acceptance",
                "fear",
                "surprise",
                "sadness",
                "disgust",
                "anger",
                "curiosity"
            ]
        );
        assert_eq!(rules.colour_of("joy"), "#f9d423");
        // Renamed, curiosity keeps anticipation's colour by its regions; an unknown name is not
        // grey.
        let renamed = include_str!("../../../../effect-specs/rules/default.toml")
            .replace("\"curiosity\"", "\"expectancy\"")
            .replace("chain.emotion.curiosity.", "chain.emotion.expectancy.");
        let renamed = Rules::parse(&renamed, Path::new("renamed.toml")).unwrap();
        assert_eq!(renamed.colour_of("expectancy"), "#fb8c00");
        assert!(crate::palette::is_colour(&renamed.colour_of("boredom")));
        let bad = include_str!("../../../../effect-specs/rules/default.toml").replace(
            "regions = [\"serenity\", \"joy\", \"ecstasy\"]",
            "regions = [\"serenity\", \"joy\", \"ecstasy\"]\ncolour = \"yellow\"",
        );
        let e = Rules::parse(&bad, Path::new("bad.toml")).unwrap_err();
        assert!(
            e.to_string()
                .contains("`emotion.joy.colour`: `yellow` is not a #rrggbb colour"),
            "{e}"
        );
    }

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
