//! The rules file as written: serde's view of it (its shapes and types; unknown keys are
//! errors). What the values must be is `check`'s.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::Deserialize;
use toml::Spanned;

use super::{Flow, Source};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRules {
    pub(super) start: RawStart,
    pub(super) intensity: RawIntensity,
    pub(super) heartbeat: RawHeartbeat,
    pub(super) emotion: Vec<Spanned<RawEmotion>>,
    pub(super) physical: BTreeMap<String, Spanned<RawPhysical>>,
    #[serde(default)]
    pub(super) action: Vec<Spanned<RawAction>>,
    #[serde(default)]
    pub(super) trigger: Vec<Spanned<RawTrigger>>,
    #[serde(default)]
    pub(super) capture: Vec<Spanned<RawCapture>>,
    #[serde(default)]
    pub(super) trends: RawTrends,
    #[serde(default)]
    pub(super) trend: Vec<Spanned<RawTrend>>,
    pub(super) conversation: RawConversation,
    #[serde(default)]
    pub(super) transitions: Option<Spanned<RawTransitions>>,
    pub(super) commands: BTreeMap<String, Spanned<String>>,
    pub(super) chain: RawChain,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStart {
    pub(super) emotion: Spanned<String>,
    pub(super) intensity: Spanned<f64>,
    pub(super) physical: Spanned<String>,
    pub(super) greet_emotion: Spanned<String>,
    pub(super) greet_motion: Spanned<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawIntensity {
    pub(super) step: Spanned<f64>,
    pub(super) decay: Spanned<f64>,
    #[serde(default)]
    pub(super) decay_per_second: Option<Spanned<f64>>,
    pub(super) opposite_steps: Spanned<f64>,
    pub(super) flip: Spanned<toml::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTransitions {
    #[serde(default)]
    pub(super) blend_s: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawHeartbeat {
    pub(super) min_bpm: Spanned<f64>,
    pub(super) max_bpm: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEmotion {
    pub(super) name: String,
    pub(super) opposite: String,
    pub(super) regions: Vec<String>,
    pub(super) motion: String,
    pub(super) colour: Option<String>,
    /// Motions for some states, tried in order before `motion` (rule 9's choice by state).
    #[serde(default)]
    pub(super) alternative: Vec<Spanned<RawAlternative>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPhysical {
    #[serde(default)]
    pub(super) posture: String,
    #[serde(default = "one")]
    pub(super) weight: f64,
    #[serde(default)]
    pub(super) shift: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAction {
    pub(super) name: String,
    pub(super) pattern: String,
    /// The fallback (tried after every `[[action.alternative]]`); optional when there are
    /// alternatives.
    #[serde(default)]
    pub(super) motion: Option<String>,
    #[serde(default)]
    pub(super) flow: Option<Flow>,
    #[serde(default)]
    pub(super) music: Option<PathBuf>,
    #[serde(default)]
    pub(super) stir: Option<String>,
    #[serde(default)]
    pub(super) when: Option<RawWhen>,
    #[serde(default)]
    pub(super) alternative: Vec<Spanned<RawAlternative>>,
}

/// One way of doing an action (or showing an emotion) in some states: `when` it applies, and
/// what is done.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAlternative {
    #[serde(default)]
    pub(super) when: Option<RawWhen>,
    pub(super) motion: String,
    #[serde(default)]
    pub(super) flow: Option<Flow>,
    #[serde(default)]
    pub(super) music: Option<PathBuf>,
    #[serde(default)]
    pub(super) stir: Option<String>,
}

/// The states something is limited to, as a table (`when = { emotion = "fear" }`).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWhen {
    #[serde(default)]
    pub(super) emotion: Names,
    #[serde(default)]
    pub(super) region: Names,
    #[serde(default)]
    pub(super) physical: Names,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTrigger {
    pub(super) name: String,
    pub(super) pattern: String,
    #[serde(default)]
    pub(super) emotion: Option<String>,
    #[serde(default)]
    pub(super) physical: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCapture {
    pub(super) variable: String,
    pub(super) from: Source,
    pub(super) pattern: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTrends {
    pub(super) window: usize,
}

impl Default for RawTrends {
    fn default() -> Self {
        RawTrends { window: 5 }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTrend {
    pub(super) name: String,
    pub(super) trigger: String,
    pub(super) at_least: usize,
    #[serde(default)]
    pub(super) emotion: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawConversation {
    pub(super) gestures: Spanned<Vec<String>>,
    #[serde(default = "calm")]
    pub(super) calm_name: String,
}

fn calm() -> String {
    "calm".into()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawChain {
    #[serde(default)]
    pub(super) stage: Vec<Spanned<RawStage>>,
    // Not `Spanned`: `[[chain.emotion.x.stage]]` makes `chain.emotion.x` an implicit table,
    // which has no span; errors take the line of its first stage.
    #[serde(default)]
    pub(super) emotion: BTreeMap<String, RawStages>,
    #[serde(default)]
    pub(super) region: BTreeMap<String, RawStages>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStages {
    pub(super) stage: Vec<Spanned<RawStage>>,
}

impl RawStages {
    /// Where the first stage is (the chain's own table has no span of its own).
    pub(super) fn span(&self) -> std::ops::Range<usize> {
        self.stage.first().map_or(0..0, |s| s.span())
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStage {
    /// Spanned, so an unknown effect is reported at this key's own line.
    pub(super) effect: Spanned<String>,
    #[serde(default)]
    pub(super) params: BTreeMap<String, Spanned<toml::Value>>,
    #[serde(default)]
    pub(super) emotion: Names,
    #[serde(default)]
    pub(super) region: Names,
    #[serde(default)]
    pub(super) physical: Names,
}

/// One name or a list of names (`emotion = "anger"`, `region = ["rage", "terror"]`).
#[derive(Default)]
pub(super) struct Names(pub(super) Vec<String>);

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
