//! The checks every effect gets besides its golden cases (after fundsp's habit of testing every
//! unit the same way): its defaults lie in their ranges, every parameter's range corners are
//! accepted, the same input gives the same output twice, and the output keeps the channels and
//! the rate (unless the spec says `changes_rate`) on a set of standard motions: the bundled
//! verbs, an empty motion, a one-frame motion and a keyframe motion with per-frame durations.
//! The host's own result checks (lengths, NaN, speed bytes, durations) apply to every call.
//!
//! `adverb check` runs them on any plugin, and this repository's `cargo test` runs them on the
//! bundled ones: one piece of code for both.

use std::fmt;

use crate::Value;
use crate::chain::Stage;
use crate::effects::Effects;
use crate::host::{CallUse, Plugin};
use crate::spec::{EffectSpec, ParamKind};
use adverb_motion::robot::RobotProfile;
use adverb_motion::{Channel, Motion, bundled, formats};

/// One check's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// What was checked, e.g. `deterministic`.
    pub check: &'static str,
    /// How many runs it took.
    pub runs: usize,
    /// Why it failed, one line each; empty when it passed.
    pub failures: Vec<String>,
}

/// Every check of one effect, and how close its calls came to the sandbox's limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The effect id.
    pub effect: String,
    /// One per check, in the order run.
    pub findings: Vec<Finding>,
    /// The most any call used: fuel and memory, with their limits.
    pub headroom: Option<CallUse>,
    /// On a robot with masses and soles: the robot's own motions through the effect at each
    /// range corner that bring it within its `min_margin_m` (or past an edge), in words. Notes,
    /// not failures: an extreme setting may well tip a robot, and the author should know which.
    pub balance: Vec<String>,
}

impl Report {
    /// True when every check passed.
    pub fn passed(&self) -> bool {
        self.findings.iter().all(|f| f.failures.is_empty())
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for finding in &self.findings {
            let verdict = if finding.failures.is_empty() {
                "ok  "
            } else {
                "FAIL"
            };
            let plural = if finding.runs == 1 { "" } else { "s" };
            writeln!(
                f,
                "{verdict} {} ({} run{plural})",
                finding.check, finding.runs
            )?;
            for failure in &finding.failures {
                writeln!(f, "       {failure}")?;
            }
        }
        for note in &self.balance {
            writeln!(f, "note balance: {note}")?;
        }
        if let Some(u) = &self.headroom {
            let pct = |a: f64, b: f64| 100.0 * a / b.max(1.0);
            writeln!(
                f,
                "     headroom: at most {} fuel of {} ({:.2} %), {:.1} MiB of memory of {} MiB ({:.0} %)",
                u.fuel,
                u.fuel_budget,
                pct(u.fuel as f64, u.fuel_budget as f64),
                u.memory_bytes as f64 / f64::from(1 << 20),
                u.memory_cap >> 20,
                pct(u.memory_bytes as f64, u.memory_cap as f64)
            )?;
        }
        Ok(())
    }
}

/// The motions every effect is run on: the bundled verbs, then the edge cases (no frames, one
/// frame, and three keyframes with durations, as a Kondo file has them), on the KHR-1's neck,
/// left elbow and right knee.
pub fn standard_motions() -> Vec<(String, Motion)> {
    let verbs = bundled::MOTIONS
        .iter()
        .filter_map(|(file, _)| {
            let name = file.strip_suffix(".csv")?;
            Some((name.to_string(), formats::basic_motion(name).ok()?))
        })
        .collect();
    let joints = ["neck", "left_elbow", "right_knee"].map(|j| (j, [90.0, 150.0, 60.0]));
    with_edge_cases(verbs, &joints)
}

/// The motions every effect is run on for `robot`: the bundled ones ([`standard_motions`]) for
/// a robot without motions of its own; else its own, then the edge cases on its first, middle
/// and last joints (the keyframes at home, halfway to the top limit, halfway to the bottom).
pub fn standard_motions_for(robot: &RobotProfile) -> Vec<(String, Motion)> {
    if robot.verbs.motions.is_empty() {
        return standard_motions();
    }
    let verbs = robot
        .verbs
        .motions
        .iter()
        .map(|(name, m)| (name.clone(), m.clone()))
        .collect();
    let n = robot.joints.len();
    let joints: Vec<(&str, [f32; 3])> = [0, n / 2, n.saturating_sub(1)]
        .iter()
        .filter_map(|&i| robot.joints.get(i))
        .map(|j| {
            let home = robot.home[j.slot];
            let keys = [home, (home + j.max) / 2.0, (home + j.min) / 2.0];
            (j.name.as_str(), keys)
        })
        .collect();
    with_edge_cases(verbs, &joints)
}

/// `verbs`, then the edge cases on `joints` (each with its three keyframes' values; one frame
/// holds the first).
fn with_edge_cases(
    mut motions: Vec<(String, Motion)>,
    joints: &[(&str, [f32; 3])],
) -> Vec<(String, Motion)> {
    let channels = |values: &dyn Fn(&[f32; 3]) -> Vec<f32>| {
        joints
            .iter()
            .map(|(j, keys)| Channel::new(*j, values(keys)))
            .collect()
    };
    let empty = Motion::new(20.0, channels(&|_| Vec::new()));
    let one = Motion::new(20.0, channels(&|k| vec![k[0]]));
    let mut keyframes = Motion::new(2.0, channels(&|k| k.to_vec()));
    keyframes.speed = Some(vec![4, 6, 2]);
    keyframes.durations = Some(vec![0.2, 0.52, 0.29]);
    motions.push(("no frames".into(), empty));
    motions.push(("one frame".into(), one));
    motions.push(("three keyframes with durations".into(), keyframes));
    motions
}

/// Runs every check of `plugin` on `motions` (see [`standard_motions`]), with `robot` for the
/// parameters the host fills (postures).
pub fn check(
    effects: &Effects,
    plugin: &Plugin,
    motions: &[(String, Motion)],
    robot: &RobotProfile,
) -> Report {
    let spec = plugin.spec();
    let mut headroom: Option<CallUse> = None;
    let mut run = |stage: &Stage, motion: &Motion| -> Result<Motion, String> {
        let params = stage
            .params_for(motion, Some(robot))
            .map_err(|k| k.to_string())?;
        let mut out = motion.clone();
        let used = effects
            .host()
            .apply_measured(plugin, &params, &mut out)
            .map_err(|e| e.kind.to_string())?;
        headroom = Some(match headroom {
            None => used,
            Some(h) => CallUse {
                fuel: h.fuel.max(used.fuel),
                fuel_budget: h.fuel_budget.max(used.fuel_budget),
                memory_bytes: h.memory_bytes.max(used.memory_bytes),
                memory_cap: used.memory_cap,
            },
        });
        Ok(out)
    };
    let mut findings = vec![defaults_in_range(spec)];

    // Every parameter at each end of its range (each enum value, both bools), the others at
    // their defaults, on the first standard motion.
    let mut corners = Finding {
        check: "every parameter's range corners are accepted",
        runs: 0,
        failures: Vec::new(),
    };
    if let Some((name, motion)) = motions.first() {
        for (param, value) in corner_values(spec) {
            corners.runs += 1;
            let shown = spec
                .param(&param)
                .map_or(String::new(), |p| p.kind.show(&value));
            let outcome = spec
                .resolve([(param.as_str(), value)])
                .map_err(|e| e.to_string())
                .and_then(|params| Stage::new(spec, params).map_err(|e| e.to_string()))
                .and_then(|stage| run(&stage, motion));
            if let Err(e) = outcome {
                corners
                    .failures
                    .push(format!("{param} = {shown} on {name}: {e}"));
            }
        }
    }
    findings.push(corners);

    // Defaults on every motion, twice: no failure, the same result, the promised shape.
    let mut shape = Finding {
        check: "deterministic, channels and rate kept, no NaN, on every standard motion",
        runs: 0,
        failures: Vec::new(),
    };
    match spec
        .resolve([])
        .map_err(|e| e.to_string())
        .and_then(|p| Stage::new(spec, p).map_err(|e| e.to_string()))
    {
        Err(e) => shape.failures.push(format!("the defaults: {e}")),
        Ok(stage) => {
            for (name, motion) in motions {
                shape.runs += 2;
                let (first, second) = (run(&stage, motion), run(&stage, motion));
                match (first, second) {
                    (Err(e), _) | (_, Err(e)) => shape.failures.push(format!("{name}: {e}")),
                    (Ok(a), Ok(b)) => {
                        if a != b {
                            shape
                                .failures
                                .push(format!("{name}: two runs gave different motions"));
                        }
                        if !spec.changes_rate && a.rate_hz != motion.rate_hz {
                            shape.failures.push(format!(
                                "{name}: rate {} Hz, the input's is {} Hz",
                                a.rate_hz, motion.rate_hz
                            ));
                        }
                        if a.durations.is_some() != motion.durations.is_some() {
                            shape.failures.push(format!(
                                "{name}: the input {} durations, the output {}",
                                if motion.durations.is_some() {
                                    "has"
                                } else {
                                    "has no"
                                },
                                if a.durations.is_some() {
                                    "has"
                                } else {
                                    "has none"
                                },
                            ));
                        }
                    }
                }
            }
        }
    }
    findings.push(shape);
    // Balance on the robot's own motions at every range corner (and the defaults).
    let mut balance = Vec::new();
    if let (Ok(mass), false) = (robot.mass_model(), robot.verbs.motions.is_empty()) {
        // A posture parameter's values are the robot's own postures (the tired slouch is what
        // most often tips a robot).
        let postures = spec
            .params
            .iter()
            .filter(|p| p.role == Some(crate::spec::Role::Posture))
            .flat_map(|p| {
                robot
                    .verbs
                    .postures
                    .keys()
                    .map(|name| (p.id.clone(), Value::Text(name.clone())))
            });
        let settings = std::iter::once(None)
            .chain(corner_values(spec).into_iter().map(Some))
            .chain(postures.collect::<Vec<_>>().into_iter().map(Some));
        for setting in settings {
            let shown = setting
                .as_ref()
                .map_or("the defaults".to_string(), |(param, value)| {
                    let v = spec
                        .param(param)
                        .map_or(String::new(), |p| p.kind.show(value));
                    format!("{param} = {v}")
                });
            let Ok(stage) = spec
                .resolve(setting.iter().map(|(p, v)| (p.as_str(), v.clone())))
                .map_err(|e| e.to_string())
                .and_then(|params| Stage::new(spec, params).map_err(|e| e.to_string()))
            else {
                continue;
            };
            for (name, motion) in &robot.verbs.motions {
                let Ok(out) = run(&stage, motion) else {
                    continue;
                };
                if let Some(warning) = mass.judge(&out, robot).warning() {
                    balance.push(format!("{name} with {shown}: {warning}"));
                }
            }
        }
    }
    Report {
        effect: spec.id.clone(),
        findings,
        headroom,
        balance,
    }
}

fn defaults_in_range(spec: &EffectSpec) -> Finding {
    Finding {
        check: "defaults lie in their ranges",
        runs: spec.params.len(),
        failures: spec
            .params
            .iter()
            .filter_map(|p| {
                spec.check(&p.id, &p.default)
                    .err()
                    .map(|e| format!("{}: {e}", p.id))
            })
            .collect(),
    }
}

/// `(param, value)` for each end of each parameter's range: min and max of numbers (every item
/// of a list at once, as many items as the default has), each enum value, both bools. Text and
/// points keep their defaults (their ends are not a value).
fn corner_values(spec: &EffectSpec) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    for p in &spec.params {
        let id = p.id.clone();
        match &p.kind {
            ParamKind::Float { min, max } => {
                out.push((id.clone(), Value::Float(*min)));
                out.push((id, Value::Float(*max)));
            }
            ParamKind::Int { min, max } => {
                out.push((id.clone(), Value::Int(*min)));
                out.push((id, Value::Int(*max)));
            }
            ParamKind::Bool => {
                out.push((id.clone(), Value::Bool(false)));
                out.push((id, Value::Bool(true)));
            }
            ParamKind::Enum { values } => {
                out.extend(values.iter().map(|v| (id.clone(), Value::Text(v.clone()))));
            }
            ParamKind::FloatList {
                min,
                max,
                min_len,
                max_len,
            } => {
                let len = match &p.default {
                    Value::FloatList(d) => d.len(),
                    _ => 0,
                }
                .clamp(*min_len, *max_len);
                if len > 0 {
                    out.push((id.clone(), Value::FloatList(vec![*min; len])));
                    out.push((id, Value::FloatList(vec![*max; len])));
                }
            }
            ParamKind::Text | ParamKind::Points { .. } => {}
        }
    }
    out
}
