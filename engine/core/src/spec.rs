//! Effect specs (`effect-specs/<id>.toml`): what an effect is, which WebAssembly file implements
//! it, and every parameter with its type, range, default, unit and doc.
//!
//! The spec is the source of truth for parameters. The host checks every value against it
//! ([`EffectSpec::resolve`]) before a plugin runs, and fills in defaults, so a plugin only reads.

use std::collections::HashSet;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

pub use adverb_plugin::ParamType;

use crate::{Params, Value};
use adverb_motion::config::{self, ConfigError, DidYouMean, ParamError, ParamErrorKind};

/// The WIT contract versions this engine loads: the SDK's, and 0.1.0 (whose motions carry no
/// durations; see `crate::host`).
pub const SUPPORTED_APIS: &[&str] = &[adverb_plugin::API_VERSION, "0.1.0"];

/// A parameter's type, with the rules its values obey.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamKind {
    /// A real number in `min..=max`.
    Float { min: f64, max: f64 },
    /// A whole number in `min..=max`.
    Int { min: i64, max: i64 },
    /// `true` or `false`.
    Bool,
    /// One of a fixed set of names.
    Enum { values: Vec<String> },
    /// Any text (e.g. a posture name the host resolves).
    Text,
    /// A list of reals, each in `min..=max`, with `min_len..=max_len` items.
    FloatList {
        min: f64,
        max: f64,
        min_len: usize,
        max_len: usize,
    },
    /// A table of `(x, y)` points, x strictly ascending, each coordinate in its range, with
    /// `min_len..=max_len` points. Written `[[x, y], …]` in TOML and `x:y,x:y` on the command
    /// line; it reaches the plugin as the flat list `x0, y0, x1, y1, …`.
    Points {
        x: (f64, f64),
        y: (f64, f64),
        min_len: usize,
        max_len: usize,
    },
}

impl ParamKind {
    /// The spec's type of this kind.
    pub fn param_type(&self) -> ParamType {
        match self {
            ParamKind::Float { .. } => ParamType::Float,
            ParamKind::Int { .. } => ParamType::Int,
            ParamKind::Bool => ParamType::Bool,
            ParamKind::Enum { .. } => ParamType::Enum,
            ParamKind::Text => ParamType::Text,
            ParamKind::FloatList { .. } => ParamType::FloatList,
            ParamKind::Points { .. } => ParamType::Points,
        }
    }

    /// The spec's name for this type.
    pub fn name(&self) -> &'static str {
        self.param_type().name()
    }

    /// A short description of the allowed values, e.g. `-1..1` or `clamp|reflect`.
    pub fn range(&self) -> String {
        match self {
            ParamKind::Float { min, max } => bounds(*min, *max),
            ParamKind::Int { min, max } => {
                let open = |x: i64| {
                    if x == i64::MIN || x == i64::MAX {
                        f64::INFINITY.copysign(x as f64)
                    } else {
                        x as f64
                    }
                };
                bounds(open(*min), open(*max))
            }
            ParamKind::Bool => "true|false".into(),
            ParamKind::Enum { values } => values.join("|"),
            ParamKind::Text => "text".into(),
            ParamKind::FloatList {
                min,
                max,
                min_len,
                max_len,
            } => {
                format!(
                    "{} items, each {}",
                    lengths(*min_len, *max_len),
                    bounds(*min, *max)
                )
            }
            ParamKind::Points {
                x,
                y,
                min_len,
                max_len,
            } => format!(
                "{} points (x ascending, x {}, y {})",
                lengths(*min_len, *max_len),
                bounds(x.0, x.1),
                bounds(y.0, y.1)
            ),
        }
    }

    /// A value of this kind as a person writes it on the command line (points as `x:y,x:y`), so
    /// that what is printed reads back as the same value: numbers to 1e-9 (float noise such as
    /// 0.30000000000000004 dropped, 0.8125 kept whole).
    pub fn show(&self, value: &Value) -> String {
        let number = |x: f64| ((x * 1e9).round() / 1e9).to_string();
        let list = |xs: &[f64]| xs.iter().map(|&x| number(x)).collect::<Vec<_>>().join(",");
        match (self, value) {
            (_, Value::FloatList(xs)) if xs.is_empty() => "[]".into(),
            (ParamKind::Points { .. }, Value::FloatList(flat)) => flat
                .chunks(2)
                .map(|p| {
                    format!(
                        "{}:{}",
                        number(p[0]),
                        number(p.get(1).copied().unwrap_or(f64::NAN))
                    )
                })
                .collect::<Vec<_>>()
                .join(","),
            (_, Value::FloatList(xs)) => list(xs),
            (_, Value::Float(x)) => number(*x),
            (_, Value::Text(t)) if t.is_empty() => "\"\"".into(),
            _ => value.to_string(),
        }
    }
}

/// `min..max`, or `any` / `>= min` / `<= max` where a bound is open.
fn bounds(min: f64, max: f64) -> String {
    match (min.is_finite(), max.is_finite()) {
        (true, true) => format!("{min}..{max}"),
        (true, false) => format!(">= {min}"),
        (false, true) => format!("<= {max}"),
        (false, false) => "any".into(),
    }
}

fn lengths(min: usize, max: usize) -> String {
    if max == usize::MAX {
        format!("{min}+")
    } else {
        format!("{min}..{max}")
    }
}

/// One parameter of an effect.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpec {
    /// The stable id used in chains, on the command line and by the plugin.
    pub id: String,
    /// Its type and allowed values.
    pub kind: ParamKind,
    /// The value used when none is given.
    pub default: Value,
    /// The unit shown to people (`deg`, `x`, `frames`, or empty).
    pub unit: String,
    /// One line saying what it does.
    pub doc: String,
    /// For a `text` parameter naming a posture: the `float-list` parameter the host fills with
    /// that posture's offsets (posture − home, per channel) before the plugin runs.
    pub host_fills: Option<String>,
    /// What the parameter is for, where the host or the studio must know (`role = "…"`).
    pub role: Option<Role>,
}

/// What a parameter is for, declared in its spec so that nothing guesses it from a name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Per-band gains of a multiresolution filter (a `float-list`): the studio shows the bands
    /// of the stage's input beside it.
    BandGains,
    /// The name of a posture (a `text` that fills a list of offsets): the rules' physical
    /// states set it.
    Posture,
    /// How much of the posture (a `float`): the rules' physical states set it.
    PostureWeight,
    /// The channels the effect acts on (a `text`, comma-separated names, empty for all): a rules
    /// file's values are checked against the robot's joints when it loads.
    Channels,
    /// The robot's left ↔ right map for the motion (a `float-list`), filled by the host from
    /// the profile's mirror pairs ([`adverb_motion::robot::RobotProfile::mirror_map`]): four
    /// numbers per channel. The host first adds each channel's missing partner at home.
    MirrorMap,
    /// The robot's mass model and soles for the motion (a `float-list`), filled by the host
    /// from the URDF's inertials and the robot file's feet
    /// ([`adverb_motion::robot::RobotProfile::balance_model`]); empty on a robot without them.
    BalanceModel,
}

impl Role {
    /// Every role, with the type its parameter must have.
    pub const ALL: [(Role, ParamType); 6] = [
        (Role::BandGains, ParamType::FloatList),
        (Role::Posture, ParamType::Text),
        (Role::PostureWeight, ParamType::Float),
        (Role::Channels, ParamType::Text),
        (Role::MirrorMap, ParamType::FloatList),
        (Role::BalanceModel, ParamType::FloatList),
    ];

    /// The name a spec writes.
    pub fn name(self) -> &'static str {
        match self {
            Role::BandGains => "band-gains",
            Role::Posture => "posture",
            Role::PostureWeight => "posture-weight",
            Role::Channels => "channels",
            Role::MirrorMap => "mirror-map",
            Role::BalanceModel => "balance-model",
        }
    }

    /// The type a parameter with this role must have.
    pub fn param_type(self) -> ParamType {
        Role::ALL
            .iter()
            .find(|(r, _)| *r == self)
            .map(|(_, t)| *t)
            .expect("every role is listed")
    }

    fn from_name(name: &str) -> Option<Role> {
        Role::ALL.iter().map(|(r, _)| *r).find(|r| r.name() == name)
    }
}

/// An effect's spec.
#[derive(Debug, Clone, PartialEq)]
pub struct EffectSpec {
    /// The stable id, e.g. `kb-interp`.
    pub id: String,
    /// The name shown to people.
    pub name: String,
    /// The plugin's version.
    pub version: String,
    /// The WIT contract version the plugin implements.
    pub api: String,
    /// The WebAssembly file: relative to the spec's folder, else one built into adverb.
    pub wasm: String,
    /// What the effect does.
    pub description: String,
    /// The LMA / Disney qualities it serves, e.g. `Exaggeration`, `Time Effort`.
    pub qualities: Vec<String>,
    /// Whether the effect may change the frame rate.
    pub changes_rate: bool,
    /// The parameters, in order.
    pub params: Vec<ParamSpec>,
    /// The file the spec came from.
    pub path: PathBuf,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    id: String,
    name: String,
    version: String,
    api: String,
    wasm: String,
    description: String,
    #[serde(default)]
    qualities: Vec<String>,
    #[serde(default)]
    changes_rate: bool,
    #[serde(default, rename = "param")]
    params: Vec<Spanned<RawParam>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParam {
    id: String,
    #[serde(rename = "type", deserialize_with = "param_type")]
    kind: ParamType,
    default: Option<toml::Value>,
    min: Option<f64>,
    max: Option<f64>,
    values: Option<Vec<String>>,
    min_len: Option<usize>,
    max_len: Option<usize>,
    x_min: Option<f64>,
    x_max: Option<f64>,
    y_min: Option<f64>,
    y_max: Option<f64>,
    host_fills: Option<String>,
    role: Option<String>,
    #[serde(default)]
    unit: String,
    doc: String,
}

/// Reads a `type = "…"` by the SDK's names, saying which there are.
fn param_type<'de, D: serde::Deserializer<'de>>(d: D) -> Result<ParamType, D::Error> {
    let name = String::deserialize(d)?;
    ParamType::from_name(&name).ok_or_else(|| {
        let known: Vec<String> = ParamType::ALL
            .iter()
            .map(|t| format!("`{}`", t.name()))
            .collect();
        serde::de::Error::custom(format!(
            "unknown type `{name}`, expected one of {}",
            known.join(", ")
        ))
    })
}

/// The optional keys a parameter of type `t` may have (beside `id`, `type`, `default`,
/// `unit`, `doc` and `role`): one table instead of a check per key.
fn keys(t: ParamType) -> &'static [&'static str] {
    match t {
        ParamType::Float | ParamType::Int => &["min", "max"],
        ParamType::FloatList => &["min", "max", "min_len", "max_len"],
        ParamType::Points => &["min_len", "max_len", "x_min", "x_max", "y_min", "y_max"],
        ParamType::Enum => &["values"],
        ParamType::Text => &["host_fills"],
        ParamType::Bool => &[],
    }
}

impl RawParam {
    /// The optional keys this parameter was given.
    fn given_keys(&self) -> Vec<&'static str> {
        let given = [
            ("min", self.min.is_some()),
            ("max", self.max.is_some()),
            ("values", self.values.is_some()),
            ("min_len", self.min_len.is_some()),
            ("max_len", self.max_len.is_some()),
            ("x_min", self.x_min.is_some()),
            ("x_max", self.x_max.is_some()),
            ("y_min", self.y_min.is_some()),
            ("y_max", self.y_max.is_some()),
            ("host_fills", self.host_fills.is_some()),
        ];
        given
            .into_iter()
            .filter(|(_, g)| *g)
            .map(|(k, _)| k)
            .collect()
    }
}

impl EffectSpec {
    /// Reads a spec file.
    pub fn load(path: &Path) -> Result<EffectSpec, ConfigError> {
        Self::parse(&config::read(path)?, path)
    }

    /// Parses and checks spec text; `path` is used in errors and to find the wasm file.
    pub fn parse(text: &str, path: &Path) -> Result<EffectSpec, ConfigError> {
        let raw: RawSpec = config::parse(text, path)?;
        let invalid = |line, key: &str, msg: String| ConfigError::invalid(path, line, key, msg);
        if raw.id.is_empty()
            || !raw
                .id
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
        {
            return Err(invalid(
                None,
                "id",
                format!("`{}` must be lowercase letters, digits and `-`", raw.id),
            ));
        }
        if !SUPPORTED_APIS.contains(&raw.api.as_str()) {
            return Err(invalid(
                None,
                "api",
                format!(
                    "version {} is not one this engine loads ({}); rebuild the plugin against adverb-plugin {}",
                    raw.api,
                    SUPPORTED_APIS.join(", "),
                    adverb_plugin::API_VERSION
                ),
            ));
        }
        let mut params = Vec::new();
        let mut seen = HashSet::new();
        for spanned in raw.params {
            let span = spanned.span();
            let line = Some(config::line_of(text, span.start));
            // An error about one key of the table is at that key's own line.
            let key_line = |key: &str| Some(config::key_line(text, span.clone(), key));
            let p = spanned.into_inner();
            if !seen.insert(p.id.clone()) {
                return Err(invalid(
                    line,
                    &format!("param.{}", p.id),
                    "the id is used twice".into(),
                ));
            }
            let param = build_param(p).map_err(|(key, msg)| invalid(key_line(&key), &key, msg))?;
            params.push((line, param));
        }
        for (line, p) in &params {
            let Some(target) = &p.host_fills else {
                continue;
            };
            let fills_a_list = params
                .iter()
                .any(|(_, t)| &t.id == target && matches!(t.kind, ParamKind::FloatList { .. }));
            if !fills_a_list || p.kind != ParamKind::Text {
                return Err(invalid(
                    *line,
                    &format!("param.{}.host_fills", p.id),
                    format!(
                        "must be on a text parameter and name a float-list parameter of this spec (`{target}` is not one)"
                    ),
                ));
            }
        }
        for (i, (line, p)) in params.iter().enumerate() {
            if let Some(role) = p.role
                && let Some((_, first)) = params[..i].iter().find(|(_, q)| q.role == Some(role))
            {
                return Err(invalid(
                    *line,
                    &format!("param.{}.role", p.id),
                    format!("`{}` already has role `{}`", first.id, role.name()),
                ));
            }
        }
        let params = params.into_iter().map(|(_, p)| p).collect();
        Ok(EffectSpec {
            id: raw.id,
            name: raw.name,
            version: raw.version,
            api: raw.api,
            wasm: raw.wasm,
            description: raw.description,
            qualities: raw.qualities,
            changes_rate: raw.changes_rate,
            params,
            path: path.to_path_buf(),
        })
    }

    /// The parameter called `id`.
    pub fn param(&self, id: &str) -> Option<&ParamSpec> {
        self.params.iter().find(|p| p.id == id)
    }

    /// The parameter with `role`, if the spec declares one.
    pub fn param_with(&self, role: Role) -> Option<&ParamSpec> {
        self.params.iter().find(|p| p.role == Some(role))
    }

    /// Every parameter at its default, with the given values applied over them after checking
    /// each against the spec.
    pub fn resolve<'a>(
        &self,
        given: impl IntoIterator<Item = (&'a str, Value)>,
    ) -> Result<Params, ParamError> {
        let mut params = Params::from_pairs(
            self.params
                .iter()
                .map(|p| (p.id.clone(), p.default.clone())),
        );
        for (id, value) in given {
            self.check(id, &value)?;
            params.set(id, value);
        }
        Ok(params)
    }

    /// Checks one value against parameter `id`: that it exists, has its type, and lies in its
    /// range, choices and list length.
    pub fn check(&self, id: &str, value: &Value) -> Result<(), ParamError> {
        let spec = self.param_or_error(id)?;
        check(&spec.kind, value).map_err(|kind| self.error(id, kind))
    }

    /// Converts a `key=value` string from the command line into a value of the parameter's type.
    pub fn parse_value(&self, id: &str, text: &str) -> Result<Value, ParamError> {
        let spec = self.param_or_error(id)?;
        parse_text(&spec.kind, text.trim()).ok_or_else(|| {
            self.error(
                id,
                ParamErrorKind::WrongType {
                    expected: spec.kind.name().into(),
                    found: format!("`{text}`"),
                },
            )
        })
    }

    /// Takes a typed value for parameter `id`, converting a whole number between `int` and
    /// `float` where the parameter wants the other (a computed value does not know the spec).
    pub fn coerce(&self, id: &str, value: &Value) -> Result<Value, ParamError> {
        let spec = self.param_or_error(id)?;
        let converted = match (&spec.kind, value) {
            (ParamKind::Float { .. }, Value::Int(i)) => Some(Value::Float(*i as f64)),
            (ParamKind::Int { .. }, Value::Float(x)) if x.fract() == 0.0 && x.abs() < 9e15 => {
                Some(Value::Int(*x as i64))
            }
            (ParamKind::Float { .. }, Value::Float(_))
            | (ParamKind::Int { .. }, Value::Int(_))
            | (ParamKind::Bool, Value::Bool(_))
            | (ParamKind::Enum { .. } | ParamKind::Text, Value::Text(_))
            | (ParamKind::FloatList { .. } | ParamKind::Points { .. }, Value::FloatList(_)) => {
                Some(value.clone())
            }
            _ => None,
        };
        converted.ok_or_else(|| {
            self.error(
                id,
                ParamErrorKind::WrongType {
                    expected: spec.kind.name().into(),
                    found: format!("a {} ({value})", value.type_name()),
                },
            )
        })
    }

    /// Converts a TOML value (from a chain file) into a value of the parameter's type.
    pub fn toml_value(&self, id: &str, value: &toml::Value) -> Result<Value, ParamError> {
        let spec = self.param_or_error(id)?;
        value_from_toml(value, Some(&spec.kind)).map_err(|_| {
            self.error(
                id,
                ParamErrorKind::WrongType {
                    expected: spec.kind.name().into(),
                    found: format!("`{value}`"),
                },
            )
        })
    }

    /// Where this spec and another disagree on what the plugin must accept: id, parameter ids,
    /// types and defaults. Empty when they agree.
    pub fn contract_differences(&self, built: &EffectSpec) -> Vec<String> {
        let mut out = Vec::new();
        if self.id != built.id {
            out.push(format!("id `{}` vs `{}`", self.id, built.id));
        }
        for p in &self.params {
            match built.param(&p.id) {
                None => out.push(format!("parameter `{}` is not in the plugin", p.id)),
                Some(b) if b.kind.name() != p.kind.name() => out.push(format!(
                    "parameter `{}` is a {} here but a {} in the plugin",
                    p.id,
                    p.kind.name(),
                    b.kind.name()
                )),
                Some(b) if b.kind != p.kind => out.push(format!(
                    "parameter `{}` allows {} here but {} in the plugin",
                    p.id,
                    p.kind.range(),
                    b.kind.range()
                )),
                Some(b) if b.default != p.default => out.push(format!(
                    "parameter `{}` defaults to {} here but {} in the plugin",
                    p.id, p.default, b.default
                )),
                Some(_) => {}
            }
        }
        for b in &built.params {
            if self.param(&b.id).is_none() {
                out.push(format!(
                    "the plugin has parameter `{}`, this spec does not",
                    b.id
                ));
            }
        }
        out
    }

    fn param_or_error(&self, id: &str) -> Result<&ParamSpec, ParamError> {
        self.param(id).ok_or_else(|| {
            self.error(
                id,
                ParamErrorKind::Unknown {
                    suggestion: DidYouMean::among(id, self.params.iter().map(|p| p.id.as_str())),
                    known: self.param_list(),
                },
            )
        })
    }

    fn param_list(&self) -> String {
        if self.params.is_empty() {
            return "it has none".into();
        }
        let ids: Vec<&str> = self.params.iter().map(|p| p.id.as_str()).collect();
        format!("it has {}", ids.join(", "))
    }

    fn error(&self, param: &str, kind: ParamErrorKind) -> ParamError {
        ParamError {
            effect: self.id.clone(),
            param: param.to_string(),
            kind,
        }
    }
}

fn build_param(p: RawParam) -> Result<ParamSpec, (String, String)> {
    let key = |k: &str| format!("param.{}.{k}", p.id);
    if let Some(k) = p
        .given_keys()
        .into_iter()
        .find(|k| !keys(p.kind).contains(k))
    {
        let takes = match keys(p.kind) {
            [] => "no other keys".to_string(),
            keys => keys.join(", "),
        };
        let message = format!(
            "not allowed for a {} parameter (it takes {takes})",
            p.kind.name()
        );
        return Err((key(k), message));
    }
    let range = |lo: Option<f64>, hi: Option<f64>, name: &str| {
        let (min, max) = (lo.unwrap_or(f64::NEG_INFINITY), hi.unwrap_or(f64::INFINITY));
        if min > max || min.is_nan() || max.is_nan() {
            return Err((
                key(name),
                format!("{name} {min} is above the maximum {max}"),
            ));
        }
        Ok((min, max))
    };
    let lens = || {
        let (min_len, max_len) = (p.min_len.unwrap_or(0), p.max_len.unwrap_or(usize::MAX));
        if min_len > max_len {
            return Err((
                key("min_len"),
                format!("min_len {min_len} is above max_len {max_len}"),
            ));
        }
        Ok((min_len, max_len))
    };
    let kind = match p.kind {
        ParamType::Float => {
            let (min, max) = range(p.min, p.max, "min")?;
            ParamKind::Float { min, max }
        }
        ParamType::Int => {
            let (min, max) = range(p.min, p.max, "min")?;
            let whole = |x: f64| x.is_infinite() || x.fract() == 0.0;
            if !whole(min) || !whole(max) {
                return Err((
                    key("min"),
                    "bounds of an int parameter must be whole numbers".into(),
                ));
            }
            ParamKind::Int {
                min: min.max(i64::MIN as f64) as i64,
                max: max.min(i64::MAX as f64) as i64,
            }
        }
        ParamType::Bool => ParamKind::Bool,
        ParamType::Text => ParamKind::Text,
        ParamType::Enum => {
            let values = p.values.clone().unwrap_or_default();
            if values.is_empty() {
                return Err((
                    key("values"),
                    "an enum parameter needs a non-empty `values` list".into(),
                ));
            }
            ParamKind::Enum { values }
        }
        ParamType::FloatList => {
            let (min, max) = range(p.min, p.max, "min")?;
            let (min_len, max_len) = lens()?;
            ParamKind::FloatList {
                min,
                max,
                min_len,
                max_len,
            }
        }
        ParamType::Points => {
            let (min_len, max_len) = lens()?;
            let (x, y) = (
                range(p.x_min, p.x_max, "x_min")?,
                range(p.y_min, p.y_max, "y_min")?,
            );
            ParamKind::Points {
                x,
                y,
                min_len,
                max_len,
            }
        }
    };
    let Some(raw_default) = &p.default else {
        return Err((key("default"), "every parameter needs a default".into()));
    };
    let default = value_from_toml(raw_default, Some(&kind)).map_err(|e| (key("default"), e))?;
    check(&kind, &default).map_err(|e| (key("default"), e.to_string()))?;
    let role = match &p.role {
        None => None,
        Some(name) => {
            let known: Vec<&str> = Role::ALL.iter().map(|(r, _)| r.name()).collect();
            let role = Role::from_name(name).ok_or_else(|| {
                let message = format!("`{name}` is not a role ({})", known.join(", "));
                (key("role"), message)
            })?;
            if role.param_type() != kind.param_type() {
                let message = format!(
                    "a `{}` parameter must be a {}, not a {}",
                    role.name(),
                    role.param_type().name(),
                    kind.name()
                );
                return Err((key("role"), message));
            }
            Some(role)
        }
    };
    Ok(ParamSpec {
        id: p.id,
        kind,
        default,
        unit: p.unit,
        doc: p.doc,
        host_fills: p.host_fills,
        role,
    })
}

/// A TOML value as a parameter value: the one converter, for specs (their defaults), chain
/// files and the rules. With `kind`, it must have that type's shape (a whole number where a
/// float is wanted is that float; points are `[[x, y], …]`, flattened as plugins get them);
/// without, it is typed by how it is written (an array of pairs flattens as points do) and
/// [`EffectSpec::coerce`] fits it to its parameter later.
pub fn value_from_toml(v: &toml::Value, kind: Option<&ParamKind>) -> Result<Value, String> {
    let real = |v: &toml::Value| {
        v.as_float()
            .or_else(|| v.as_integer().map(|i| i as f64))
            .ok_or_else(|| format!("{v} is not a number"))
    };
    let wrong = |kind: &ParamKind| format!("`{v}` is not a {}", kind.name());
    let Some(kind) = kind else {
        return Ok(match v {
            toml::Value::Integer(i) => Value::Int(*i),
            toml::Value::Float(x) => Value::Float(*x),
            toml::Value::Boolean(b) => Value::Bool(*b),
            toml::Value::String(s) => Value::Text(s.clone()),
            toml::Value::Array(items) => {
                let mut flat = Vec::new();
                for item in items {
                    match item {
                        toml::Value::Array(pair) if pair.len() == 2 => {
                            for x in pair {
                                flat.push(real(x)?);
                            }
                        }
                        x => flat.push(real(x)?),
                    }
                }
                Value::FloatList(flat)
            }
            other => return Err(format!("{other} is not a parameter value")),
        });
    };
    let value = match kind {
        ParamKind::Float { .. } => real(v).ok().map(Value::Float),
        ParamKind::Int { .. } => v.as_integer().map(Value::Int),
        ParamKind::Bool => v.as_bool().map(Value::Bool),
        ParamKind::Enum { .. } | ParamKind::Text => v.as_str().map(|s| Value::Text(s.to_string())),
        ParamKind::FloatList { .. } => v
            .as_array()
            .and_then(|items| {
                items
                    .iter()
                    .map(|x| real(x).ok())
                    .collect::<Option<Vec<f64>>>()
            })
            .map(Value::FloatList),
        ParamKind::Points { .. } => v.as_array().and_then(|points| {
            let mut flat = Vec::new();
            for point in points {
                match point.as_array()?.as_slice() {
                    [x, y] => flat.extend([real(x).ok()?, real(y).ok()?]),
                    _ => return None,
                }
            }
            Some(Value::FloatList(flat))
        }),
    };
    value.ok_or_else(|| wrong(kind))
}

fn parse_text(kind: &ParamKind, text: &str) -> Option<Value> {
    let reals = |items: &mut dyn Iterator<Item = &str>| {
        items
            .map(|x| x.trim().parse().ok())
            .collect::<Option<Vec<f64>>>()
            .map(Value::FloatList)
    };
    match kind {
        ParamKind::Float { .. } => text.parse().ok().map(Value::Float),
        ParamKind::Int { .. } => text.parse().ok().map(Value::Int),
        ParamKind::Bool => match text {
            "true" | "yes" | "on" | "1" => Some(Value::Bool(true)),
            "false" | "no" | "off" | "0" => Some(Value::Bool(false)),
            _ => None,
        },
        ParamKind::Enum { .. } | ParamKind::Text => Some(Value::Text(text.to_string())),
        // Empty, or `[]` as `adverb effects` shows an empty default.
        ParamKind::FloatList { .. } | ParamKind::Points { .. }
            if text.is_empty() || text == "[]" =>
        {
            Some(Value::FloatList(Vec::new()))
        }
        ParamKind::FloatList { .. } => reals(&mut text.split(',')),
        ParamKind::Points { .. } => {
            let pairs: Option<Vec<(&str, &str)>> =
                text.split(',').map(|p| p.split_once(':')).collect();
            reals(&mut pairs?.into_iter().flat_map(|(x, y)| [x, y]))
        }
    }
}

/// Checks a value of the right type against the kind's range, choices and length.
fn check(kind: &ParamKind, value: &Value) -> Result<(), ParamErrorKind> {
    let out_of_range = |x: &dyn fmt::Display| ParamErrorKind::OutOfRange {
        value: x.to_string(),
        range: kind.range(),
    };
    let in_range = |x: f64, (min, max): (f64, f64)| match x.is_finite() && (min..=max).contains(&x)
    {
        true => Ok(()),
        false => Err(out_of_range(&x)),
    };
    let length = |len: usize, min: usize, max: usize| match (min..=max).contains(&len) {
        true => Ok(()),
        false => Err(ParamErrorKind::ListLength {
            len,
            range: kind.range(),
        }),
    };
    match (kind, value) {
        (ParamKind::Float { min, max }, Value::Float(x)) => in_range(*x, (*min, *max)),
        (ParamKind::Int { min, max }, Value::Int(x)) if (min..=max).contains(&x) => Ok(()),
        (ParamKind::Int { .. }, Value::Int(x)) => Err(out_of_range(x)),
        (ParamKind::Bool, Value::Bool(_)) | (ParamKind::Text, Value::Text(_)) => Ok(()),
        (ParamKind::Enum { values }, Value::Text(x)) if values.contains(x) => Ok(()),
        (ParamKind::Enum { values }, Value::Text(x)) => Err(ParamErrorKind::NotAChoice {
            value: x.clone(),
            suggestion: DidYouMean::among(x, values.iter().map(String::as_str)),
            choices: values.join(", "),
        }),
        (
            ParamKind::FloatList {
                min,
                max,
                min_len,
                max_len,
            },
            Value::FloatList(xs),
        ) => {
            length(xs.len(), *min_len, *max_len)?;
            // An item's error names the item and the range of one item, not the list's.
            match xs
                .iter()
                .position(|x| !(x.is_finite() && (min..=max).contains(&x)))
            {
                None => Ok(()),
                Some(i) => Err(ParamErrorKind::OutOfRange {
                    value: format!("item {} ({})", i + 1, xs[i]),
                    range: bounds(*min, *max),
                }),
            }
        }
        (
            ParamKind::Points {
                x,
                y,
                min_len,
                max_len,
            },
            Value::FloatList(flat),
        ) => {
            if flat.len() % 2 != 0 {
                return Err(ParamErrorKind::WrongType {
                    expected: "points".into(),
                    found: "an odd count of numbers".into(),
                });
            }
            length(flat.len() / 2, *min_len, *max_len)?;
            for (i, p) in flat.chunks(2).enumerate() {
                in_range(p[0], *x)?;
                in_range(p[1], *y)?;
                if i > 0 && flat[2 * i - 2] >= p[0] {
                    return Err(ParamErrorKind::NotAscending {
                        at: p[0].to_string(),
                    });
                }
            }
            Ok(())
        }
        (kind, value) => Err(ParamErrorKind::WrongType {
            expected: kind.name().into(),
            found: config::with_article(value.type_name()),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use adverb_motion::config::ConfigErrorKind;

    const HEAD: &str = "id = \"demo\"\nname = \"Demo\"\nversion = \"0.1.0\"\napi = \"0.1.0\"\nwasm = \"demo.wasm\"\ndescription = \"d\"\n";

    fn spec(params: &str) -> Result<EffectSpec, ConfigError> {
        EffectSpec::parse(&format!("{HEAD}{params}"), Path::new("demo.toml"))
    }

    fn full() -> EffectSpec {
        spec(
            "[[param]]\nid = \"tension\"\ntype = \"float\"\ndefault = 0\nmin = -1\nmax = 1\ndoc = \"t\"\n\
             [[param]]\nid = \"steps\"\ntype = \"int\"\ndefault = 7\nmin = 0\nmax = 100\ndoc = \"s\"\n\
             [[param]]\nid = \"keep_last\"\ntype = \"bool\"\ndefault = false\ndoc = \"k\"\n\
             [[param]]\nid = \"boundary\"\ntype = \"enum\"\nvalues = [\"clamp\", \"reflect\"]\ndefault = \"clamp\"\ndoc = \"b\"\n\
             [[param]]\nid = \"gains\"\ntype = \"float-list\"\ndefault = []\nmin = 0\nmax = 4\nmax_len = 3\ndoc = \"g\"\n",
        )
        .unwrap()
    }

    #[test]
    fn parses_every_type() {
        let s = full();
        assert_eq!(s.params.len(), 5);
        assert_eq!(
            s.param("tension").unwrap().kind,
            ParamKind::Float {
                min: -1.0,
                max: 1.0
            }
        );
        assert_eq!(s.param("steps").unwrap().default, Value::Int(7));
        assert_eq!(
            s.param("gains").unwrap().kind.range(),
            "0..3 items, each 0..4"
        );
    }

    #[test]
    fn show_writes_values_as_typed_on_the_command_line() {
        let points = ParamKind::Points {
            x: (0.0, 1.0),
            y: (0.0, 1.0),
            min_len: 0,
            max_len: 4,
        };
        assert_eq!(
            points.show(&Value::FloatList(vec![0.0, 0.5, 1.0, 1.0])),
            "0:0.5,1:1"
        );
        assert_eq!(points.show(&Value::FloatList(vec![])), "[]");
        let list = ParamKind::FloatList {
            min: 0.0,
            max: 4.0,
            min_len: 0,
            max_len: 3,
        };
        assert_eq!(list.show(&Value::FloatList(vec![])), "[]");
        assert_eq!(ParamKind::Text.show(&Value::Text(String::new())), "\"\"");
        // What is shown can be typed back.
        for kind in [&points, &list] {
            assert_eq!(parse_text(kind, "[]"), Some(Value::FloatList(vec![])));
        }
        assert_eq!(
            parse_text(&points, "0:0.5,1:1"),
            Some(Value::FloatList(vec![0.0, 0.5, 1.0, 1.0]))
        );
    }

    #[test]
    fn resolve_fills_defaults_and_checks_values() {
        let s = full();
        let p = s.resolve([("tension", Value::Float(0.5))]).unwrap();
        assert_eq!(p.float("tension"), Ok(0.5));
        assert_eq!(p.int("steps"), Ok(7));
        assert_eq!(p.text("boundary"), Ok("clamp".into()));

        let err = |id: &str, v: Value| s.resolve([(id, v)]).unwrap_err().to_string();
        assert_eq!(
            err("tension", Value::Float(1.5)),
            "effect `demo`, parameter `tension`: 1.5 is outside -1..1"
        );
        assert_eq!(
            err("tension", Value::Float(f64::NAN)),
            "effect `demo`, parameter `tension`: NaN is outside -1..1"
        );
        assert!(err("steps", Value::Int(-1)).contains("-1 is outside 0..100"));
        assert!(
            err("boundary", Value::Text("wrap".into()))
                .contains("`wrap` is not one of clamp, reflect")
        );
        assert!(err("gains", Value::FloatList(vec![1.0; 4])).contains("4 items given"));
        let e = err("gains", Value::FloatList(vec![1.0, 5.0]));
        assert!(e.contains("item 2 (5) is outside 0..4"), "{e}");
        assert!(
            err("bias", Value::Float(0.0))
                .contains("no such parameter (it has tension, steps, keep_last, boundary, gains)")
        );
        assert!(err("steps", Value::Float(1.0)).contains("expected an int, found a float"));
    }

    #[test]
    fn command_line_and_toml_values() {
        let s = full();
        assert_eq!(
            s.parse_value("gains", "1,1.5, 2"),
            Ok(Value::FloatList(vec![1.0, 1.5, 2.0]))
        );
        assert_eq!(s.parse_value("gains", ""), Ok(Value::FloatList(vec![])));
        assert_eq!(s.parse_value("keep_last", "yes"), Ok(Value::Bool(true)));
        assert!(
            s.parse_value("steps", "3.5")
                .unwrap_err()
                .to_string()
                .contains("expected an int, found `3.5`")
        );
        assert_eq!(
            s.toml_value("tension", &toml::Value::Integer(1)),
            Ok(Value::Float(1.0))
        );
        assert!(s.toml_value("steps", &toml::Value::Float(1.0)).is_err());
    }

    #[test]
    fn contract_differences_name_what_to_rebuild() {
        let a = full();
        let mut b = full();
        assert!(a.contract_differences(&b).is_empty());
        b.params[1].default = Value::Int(3);
        b.params.pop();
        let d = a.contract_differences(&b);
        assert_eq!(
            d,
            vec![
                "parameter `steps` defaults to 7 here but 3 in the plugin",
                "parameter `gains` is not in the plugin"
            ]
        );
    }

    fn err(params: &str) -> ConfigError {
        spec(params).unwrap_err()
    }

    #[test]
    fn a_role_is_declared_checked_against_the_type_and_found_by_it() {
        let param = |id: &str, ty: &str, default: &str, role: &str| {
            format!(
                "[[param]]\nid = \"{id}\"\ntype = \"{ty}\"\ndefault = {default}\nrole = \"{role}\"\ndoc = \"\"\n"
            )
        };
        let e = err(&param("g", "float", "1.0", "band-gains"));
        assert!(
            e.to_string().contains(
                "`param.g.role`: a `band-gains` parameter must be a float-list, not a float"
            ),
            "{e}"
        );
        let e = err(&param("g", "float", "1.0", "gain"));
        assert!(
            e.to_string().contains(
                "`gain` is not a role (band-gains, posture, posture-weight, channels, mirror-map, balance-model)"
            ),
            "{e}"
        );
        let twice = param("a", "float-list", "[]", "band-gains")
            + &param("b", "float-list", "[]", "band-gains");
        let e = err(&twice);
        assert!(
            e.to_string().contains("`a` already has role `band-gains`"),
            "{e}"
        );
        let spec = spec(&param("levels", "float-list", "[]", "band-gains")).unwrap();
        assert_eq!(
            spec.param_with(Role::BandGains).map(|p| p.id.as_str()),
            Some("levels")
        );
        assert_eq!(spec.param_with(Role::Posture), None);
    }

    #[test]
    fn spec_errors_name_line_and_key() {
        // HEAD is six lines: the [[param]] header is line 7, its `default` line 10.
        let e = err(
            "[[param]]\nid = \"x\"\ntype = \"float\"\ndefault = 2\nmin = 0\nmax = 1\ndoc = \"\"\n",
        );
        assert_eq!(e.line, Some(10), "the key's own line, not the table's");
        assert!(
            e.to_string()
                .contains("`param.x.default`: 2 is outside 0..1"),
            "{e}"
        );
        let e = err("[[param]]\nid = \"x\"\ntype = \"float\"\nmin = 0\ndoc = \"\"\n");
        assert!(e.to_string().contains("needs a default"));
        let e = err("[[param]]\nid = \"x\"\ntype = \"complex\"\ndefault = 1\ndoc = \"\"\n");
        assert!(
            e.to_string()
                .contains("unknown type `complex`, expected one of `float`"),
            "{e}"
        );
        let e = err("[[param]]\nid = \"x\"\ntype = \"bool\"\ndefault = 1\ndoc = \"\"\n");
        assert!(e.to_string().contains("`1` is not a bool"));
        let e =
            err("[[param]]\nid = \"x\"\ntype = \"bool\"\ndefault = true\nmin = 0\ndoc = \"\"\n");
        assert!(e.to_string().contains("`param.x.min`: not allowed"));
        let e = err("[[param]]\nid = \"x\"\ntype = \"enum\"\ndefault = \"a\"\ndoc = \"\"\n");
        assert!(e.to_string().contains("non-empty `values`"));
        let e = err("[[param]]\nid = \"x\"\ntype = \"int\"\ndefault = 1\nmin = 0.5\ndoc = \"\"\n");
        assert!(e.to_string().contains("whole numbers"));
        assert_eq!(e.line, Some(11));
        // A key the table lacks is at the table's line.
        let e = err("[[param]]\nid = \"x\"\ntype = \"float\"\nmin = 0\ndoc = \"\"\n");
        assert_eq!(e.line, Some(7), "{e}");
        let e = err(
            "[[param]]\nid = \"x\"\ntype = \"float\"\ndefault = 1\nmin = 2\nmax = 1\ndoc = \"\"\n",
        );
        assert!(e.to_string().contains("min 2 is above the maximum 1"));
        let e = err(
            "[[param]]\nid = \"x\"\ntype = \"float-list\"\ndefault = [1]\nmin_len = 2\ndoc = \"\"\n",
        );
        assert!(e.to_string().contains("1 items given"));
        let e = err(
            "[[param]]\nid = \"x\"\ntype = \"bool\"\ndefault = true\ndoc = \"\"\n[[param]]\nid = \"x\"\ntype = \"bool\"\ndefault = true\ndoc = \"\"\n",
        );
        assert!(
            e.to_string()
                .contains("demo.toml:12: `param.x`: the id is used twice"),
            "{e}"
        );
        let e = err("colour = \"red\"\n");
        assert_eq!(e.line, Some(7));
        assert!(matches!(e.kind, ConfigErrorKind::Syntax(_)));
        let e = EffectSpec::parse(
            &HEAD.replace("api = \"0.1.0\"", "api = \"0.9.0\""),
            Path::new("d.toml"),
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("version 0.9.0 is not one this engine loads")
        );
        let e = EffectSpec::parse(
            &HEAD.replace("id = \"demo\"", "id = \"Demo Effect\""),
            Path::new("d.toml"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("lowercase"));
        let e = EffectSpec::parse("id = 3", Path::new("d.toml")).unwrap_err();
        assert_eq!(e.line, Some(1));
    }
}
