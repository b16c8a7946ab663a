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

use crate::config::{self, ConfigError, ConfigErrorKind};
use crate::effects::Effects;
use crate::host::PluginError;
use crate::robot::{ClampReport, Posture, RobotProfile};
use crate::spec::EffectSpec;
use crate::{Motion, Params, Value};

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
        })
    }

    /// The parameters for a run on `motion`: posture offsets filled in for its channels.
    pub fn params_for(
        &self,
        motion: &Motion,
        robot: Option<&RobotProfile>,
    ) -> Result<Cow<'_, Params>, String> {
        if self.postures.is_empty() {
            return Ok(Cow::Borrowed(&self.params));
        }
        let Some(robot) = robot else {
            return Err(
                "a posture needs a robot profile (its offsets are posture minus home)".into(),
            );
        };
        let mut params = self.params.clone();
        for (target, posture) in &self.postures {
            params.set(target, Value::FloatList(posture.offsets(motion, robot)));
        }
        Ok(Cow::Owned(params))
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
        let mut stages = Vec::new();
        for stage in raw {
            let line = Some(config::line_of(text, stage.effect.span().start));
            let id = stage.effect.into_inner();
            let spec = effects.spec(&id).ok_or_else(|| {
                ConfigError::new(
                    path,
                    line,
                    ConfigErrorKind::UnknownEffect {
                        id: id.clone(),
                        known: effects.ids(),
                    },
                )
            })?;
            let mut given = Vec::new();
            for (key, value) in &stage.params {
                let line = Some(config::line_of(text, value.span().start));
                let v = spec
                    .toml_value(key, value.get_ref())
                    .and_then(|v| spec.check(key, &v).map(|()| v))
                    .map_err(|e| ConfigError::new(path, line, e))?;
                given.push((key.as_str(), v));
            }
            let params = spec
                .resolve(given)
                .map_err(|e| ConfigError::new(path, line, e))?;
            let stage = Stage::new(spec, params).map_err(|e| ConfigError {
                line: e.line.or(line),
                ..e
            })?;
            stages.push(stage);
        }
        Ok(Chain { stages })
    }

    /// Builds a chain from stages given as effect ids and TOML parameter values (what the
    /// cognition layer computes); `origin` names where they came from in errors, with `line`
    /// per stage if known.
    pub fn from_values<'a>(
        stages: impl IntoIterator<Item = (&'a str, &'a BTreeMap<String, toml::Value>, Option<usize>)>,
        origin: &Path,
        effects: &Effects,
    ) -> Result<Chain, ConfigError> {
        let mut out = Vec::new();
        for (id, values, line) in stages {
            let spec = effects.spec(id).ok_or_else(|| {
                ConfigError::new(
                    origin,
                    line,
                    ConfigErrorKind::UnknownEffect {
                        id: id.to_string(),
                        known: effects.ids(),
                    },
                )
            })?;
            let mut given = Vec::new();
            for (key, value) in values {
                let v = spec
                    .toml_value(key, value)
                    .and_then(|v| spec.check(key, &v).map(|()| v))
                    .map_err(|e| ConfigError::new(origin, line, e))?;
                given.push((key.as_str(), v));
            }
            let params = spec
                .resolve(given)
                .map_err(|e| ConfigError::new(origin, line, e))?;
            out.push(Stage::new(spec, params)?);
        }
        Ok(Chain { stages: out })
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
        let spec = effects.spec(id).ok_or_else(|| {
            ConfigError::new(
                &origin,
                None,
                ConfigErrorKind::UnknownEffect {
                    id: id.clone(),
                    known: effects.ids(),
                },
            )
        })?;
        let mut given: Vec<(&str, Value)> = Vec::new();
        for item in items {
            let Some((key, text)) = item.split_once('=') else {
                return Err(ConfigError::invalid(
                    &origin,
                    None,
                    format!("--effect {id}"),
                    format!("`{item}` is not key=value"),
                ));
            };
            let value = spec
                .parse_value(key.trim(), text)
                .map_err(|e| ConfigError::new(&origin, None, e))?;
            given.push((key.trim(), value));
        }
        let params = spec
            .resolve(given)
            .map_err(|e| ConfigError::new(&origin, None, e))?;
        Stage::new(spec, params)
    }
}
