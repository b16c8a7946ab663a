//! Chains: an ordered list of effect stages with their parameters, from a TOML file
//!
//! ```toml
//! [[stage]]
//! effect = "kb-interp"
//! params = { steps = 3, tension = 0.3 }
//! ```
//!
//! or from the command line (`--effect kb-interp steps=3`). Every parameter is checked against
//! its effect's spec when the chain is built, before any plugin runs.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use crate::effects::Effects;
use crate::host::{PluginError, PluginErrorKind};
use crate::spec::{EffectSpec, Role};
use crate::{Params, Value};
use adverb_motion::Motion;
use adverb_motion::config::{self, ConfigError, ConfigErrorKind, DidYouMean};
use adverb_motion::posture::Posture;
use adverb_motion::robot::{ClampReport, RobotProfile};

/// One stage: an effect and its fully resolved parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// The effect id.
    pub effect: String,
    /// Every parameter of the effect's spec, defaults filled in.
    pub params: Params,
    /// Postures named by `host_fills` parameters: (the float-list parameter to fill, posture).
    /// Their offsets depend on the motion's channels, so they are filled when the stage runs.
    pub postures: Vec<(String, Posture)>,
    /// The parameter the robot's mirror map fills (a spec's `mirror-map` role), when the
    /// effect has one.
    pub mirror_map: Option<String>,
    /// The parameter the robot's mass model fills (a spec's `balance-model` role), when the
    /// effect has one; with it, the parameter naming the joints it moves (role `channels`).
    pub balance_model: Option<String>,
    balance_joints: Option<String>,
}

impl Stage {
    /// A stage of `spec`'s effect with resolved `params`, loading any posture a `host_fills`
    /// parameter names.
    pub fn new(spec: &EffectSpec, params: Params) -> Result<Stage, ConfigError> {
        let mut postures = Vec::new();
        for p in &spec.params {
            let (Some(target), Some(Value::Text(name))) = (&p.host_fills, params.get(&p.id)) else {
                continue;
            };
            if !name.is_empty() {
                postures.push((target.clone(), Posture::resolve(name)?));
            }
        }
        Ok(Stage {
            effect: spec.id.clone(),
            params,
            postures,
            mirror_map: spec.param_with(Role::MirrorMap).map(|p| p.id.clone()),
            balance_model: spec.param_with(Role::BalanceModel).map(|p| p.id.clone()),
            balance_joints: spec.param_with(Role::Channels).map(|p| p.id.clone()),
        })
    }

    /// The parameters for a run on `motion`: posture offsets filled in for its channels.
    pub fn params_for(
        &self,
        motion: &Motion,
        robot: Option<&RobotProfile>,
    ) -> Result<Cow<'_, Params>, PluginErrorKind> {
        if self.postures.is_empty() && self.mirror_map.is_none() && self.balance_model.is_none() {
            return Ok(Cow::Borrowed(&self.params));
        }
        let Some(robot) = robot else {
            return Err(PluginErrorKind::NeedsRobot);
        };
        let mut params = self.params.clone();
        for (target, posture) in &self.postures {
            params.set(
                target,
                Value::FloatList(posture.on(robot).offsets(motion, robot)),
            );
        }
        if let Some(target) = &self.mirror_map {
            params.set(target, Value::FloatList(robot.mirror_map(motion)));
        }
        if let Some(target) = &self.balance_model {
            params.set(target, Value::FloatList(robot.balance_model(motion)));
        }
        Ok(Cow::Owned(params))
    }
}

impl Stage {
    /// Whether the stage moves joints beyond the motion's own: a mirror moves each channel's
    /// partner, a balance the legs and torso.
    fn widens(&self) -> bool {
        self.mirror_map.is_some() || self.balance_model.is_some()
    }

    /// Gives `motion` the channels this stage may move that it lacks, at home.
    fn widen(&self, motion: &mut Motion, robot: &RobotProfile) {
        if self.mirror_map.is_some() {
            robot.widen_mirror(motion);
        }
        if self.balance_model.is_some() {
            let joints = match self
                .balance_joints
                .as_ref()
                .and_then(|p| self.params.get(p))
            {
                Some(Value::Text(names)) => names.as_str(),
                _ => "",
            };
            robot.widen_balance(motion, joints);
        }
    }
}

/// An ordered list of stages.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Chain {
    /// The stages, run first to last.
    pub stages: Vec<Stage>,
}

/// What a chain run produced.
#[derive(Debug, Clone)]
pub struct ChainRun {
    /// The result (after joint limits).
    pub motion: Motion,
    /// The stages that failed and were skipped.
    pub failures: Vec<PluginError>,
    /// What the joint limits changed.
    pub clamped: ClampReport,
}

/// A stage as written in TOML.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStage {
    effect: Spanned<String>,
    #[serde(default)]
    params: BTreeMap<String, Spanned<toml::Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChain {
    #[serde(default)]
    stage: Vec<RawStage>,
}

impl Chain {
    /// Reads a chain file, checking it against the loaded effects.
    pub fn load(path: &Path, effects: &Effects) -> Result<Chain, ConfigError> {
        Self::parse(&config::read(path)?, path, effects)
    }

    /// Parses chain text; `path` is used in errors.
    pub fn parse(text: &str, path: &Path, effects: &Effects) -> Result<Chain, ConfigError> {
        let raw: RawChain = config::parse(text, path)?;
        Self::from_raw(raw.stage, text, path, effects)
    }

    pub(crate) fn from_raw(
        raw: Vec<RawStage>,
        text: &str,
        path: &Path,
        effects: &Effects,
    ) -> Result<Chain, ConfigError> {
        let line_of = |span: std::ops::Range<usize>| Some(config::line_of(text, span.start));
        let stages = raw.iter().map(|stage| {
            let given = stage.params.iter().map(|(key, value)| {
                (
                    key.as_str(),
                    Given::Toml(value.get_ref()),
                    line_of(value.span()),
                )
            });
            build_stage(
                effects,
                stage.effect.get_ref(),
                given,
                path,
                line_of(stage.effect.span()),
            )
        });
        Ok(Chain {
            stages: stages.collect::<Result<_, _>>()?,
        })
    }

    /// Builds a chain from stages a program computed (the cognition layer's plan): effect ids
    /// with typed values, each checked against its effect's spec. `origin` names where they came
    /// from in errors, with `line` per stage if known.
    pub fn from_plan<'a>(
        stages: impl IntoIterator<Item = (&'a str, &'a BTreeMap<String, Value>, Option<usize>)>,
        origin: &Path,
        effects: &Effects,
    ) -> Result<Chain, ConfigError> {
        let stages = stages.into_iter().map(|(id, values, line)| {
            let given = values
                .iter()
                .map(|(key, value)| (key.as_str(), Given::Value(value), line));
            build_stage(effects, id, given, origin, line)
        });
        Ok(Chain {
            stages: stages.collect::<Result<_, _>>()?,
        })
    }

    /// Builds a stage from command-line words: the effect id, then `key=value` items (list
    /// values are comma-separated: `gains=1,1.5,1.5`).
    pub fn stage_from_args(words: &[String], effects: &Effects) -> Result<Stage, ConfigError> {
        let origin = config::pseudo_path("command line");
        let Some((id, items)) = words.split_first() else {
            return Err(ConfigError::invalid(
                &origin,
                None,
                "--effect",
                "needs an effect id",
            ));
        };
        let mut given = Vec::new();
        for item in items {
            let Some((key, text)) = item.split_once('=') else {
                return Err(ConfigError::invalid(
                    &origin,
                    None,
                    format!("--effect {id}"),
                    format!("`{item}` is not key=value"),
                ));
            };
            given.push((key.trim(), Given::Text(text), None));
        }
        build_stage(effects, id, given, &origin, None)
    }

    /// Adds to `motion` every joint a posture stage of this chain names and the motion does not
    /// drive, held at home ([`Posture::widen`]): how a conversation starts a motion, so that a
    /// posture shows on the whole body and not only on the joints the motion moves.
    pub fn widen_postures(&self, motion: &mut Motion, robot: &RobotProfile) {
        for (_, posture) in self.stages.iter().flat_map(|s| &s.postures) {
            posture.on(robot).widen(motion, robot);
        }
    }

    /// Runs the chain over a motion. A stage whose plugin fails is reported and skipped (the
    /// motion goes on unchanged); after the last stage every joint the robot names is clamped
    /// to its limits.
    pub fn run(&self, effects: &Effects, motion: Motion, robot: Option<&RobotProfile>) -> ChainRun {
        let mut motion = motion;
        let failures = (0..self.stages.len())
            .filter_map(|i| self.run_stage(i, effects, &mut motion, robot).err())
            .collect();
        let clamped = robot.map(|r| r.clamp(&mut motion)).unwrap_or_default();
        ChainRun {
            motion,
            failures,
            clamped,
        }
    }

    /// Runs stage `i` alone over `motion` (no joint limits): what [`Chain::run`] does for each
    /// stage, for callers that look between stages (the studio's per-stage errors and bands).
    /// On an error `motion` is unchanged.
    pub fn run_stage(
        &self,
        i: usize,
        effects: &Effects,
        motion: &mut Motion,
        robot: Option<&RobotProfile>,
    ) -> Result<(), PluginError> {
        let stage = &self.stages[i];
        let fail = |kind| PluginError {
            plugin: stage.effect.clone(),
            kind,
        };
        let plugin = effects
            .get(&stage.effect)
            .ok_or_else(|| fail(PluginErrorKind::NotLoaded))?;
        // A stage that moves joints the motion may lack works on a copy that gains them, at
        // home (an error leaves `motion` as it was).
        if let Some(robot) = robot.filter(|_| stage.widens()) {
            let mut widened = motion.clone();
            stage.widen(&mut widened, robot);
            let params = stage.params_for(&widened, Some(robot)).map_err(fail)?;
            effects.host().apply(plugin, &params, &mut widened)?;
            *motion = widened;
            return Ok(());
        }
        let params = stage.params_for(motion, robot).map_err(fail)?;
        effects.host().apply(plugin, &params, motion)
    }
}

/// A parameter value as its source wrote it, before the spec gives it a type.
enum Given<'a> {
    /// `key=value` on the command line.
    Text(&'a str),
    /// A value in a TOML file (a chain or a golden case).
    Toml(&'a toml::Value),
    /// A typed value a program computed (an int where the spec wants a float is taken).
    Value(&'a Value),
}

/// The one way a stage is built, whatever it came from: the effect looked up, each value given
/// its type by the spec, then every value checked once and the defaults filled in by
/// [`EffectSpec::resolve`]. Errors name `path` and the line of the value (or of the stage).
fn build_stage<'a>(
    effects: &Effects,
    id: &str,
    given: impl IntoIterator<Item = (&'a str, Given<'a>, Option<usize>)>,
    path: &Path,
    line: Option<usize>,
) -> Result<Stage, ConfigError> {
    let spec = effects.spec(id).ok_or_else(|| {
        let loaded = effects.plugins().iter().map(|p| p.spec().id.as_str());
        let kind = ConfigErrorKind::UnknownEffect {
            id: id.into(),
            suggestion: DidYouMean::among(id, loaded),
            known: effects.ids(),
        };
        ConfigError::new(path, line, kind)
    })?;
    let mut values = Vec::new();
    let mut lines = Vec::new();
    for (key, value, value_line) in given {
        let value = match value {
            Given::Text(text) => spec.parse_value(key, text),
            Given::Toml(value) => spec.toml_value(key, value),
            Given::Value(value) => spec.coerce(key, value),
        };
        let value = value.map_err(|e| ConfigError::new(path, value_line.or(line), e))?;
        values.push((key, value));
        lines.push((key, value_line));
    }
    let params = spec.resolve(values).map_err(|e| {
        let at = lines
            .iter()
            .find(|(key, _)| *key == e.param)
            .and_then(|(_, l)| *l);
        ConfigError::new(path, at.or(line), e)
    })?;
    Stage::new(spec, params).map_err(|e| ConfigError {
        line: e.line.or(line),
        ..e
    })
}
