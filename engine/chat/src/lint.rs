//! The reachability lint (`adverb explain --lint`): every motion the rules can play, in every
//! state they can reach, run through its chain on the robot, and every joint limit clamp and
//! velocity stretch that results, and every margin of balance under the robot's `min_margin_m`,
//! named by the stage that causes it.
//!
//! "Every motion": the greeting, the gestures, each emotion's and each action's alternatives;
//! `PLAY <motion>` plays any of them in any state, so each is tried in every state. "Every
//! state": each emotion at each intensity on the rules' step grid (and the start intensity),
//! in each physical state. A clamp is blamed on the first stage after which the joint is
//! outside its limits and stays so to the end (the motion itself, when the keyframes already
//! are); a stretch on the first stage after which the player has to slow frames and still does
//! at the end; a fall (or a near one) likewise, on the first stage after which a margin stays
//! under the robot's `min_margin_m`.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use adverb_cognition::{Mind, Mood, Rules, StagePlan, State, build_chain};
use adverb_core::effects::Effects;
use adverb_motion::Motion;
use adverb_motion::robot::RobotProfile;
use adverb_robot::player::Frames;

/// What the lint found.
#[derive(Debug, Default)]
pub struct Lint {
    /// The motions tried.
    pub motions: Vec<String>,
    /// The states tried, as `fear 0.75 (terror), tired`.
    pub states: usize,
    /// Distinct (motion, chain) runs made.
    pub runs: usize,
    /// Clamps and stretches, by motion, problem and stage, each with the states it occurs in.
    pub findings: Vec<Finding>,
    /// Chains that could not be built or stages that failed, as sentences.
    pub failures: Vec<String>,
}

/// One problem of one motion, caused by one stage, in some states.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    pub motion: String,
    pub problem: Problem,
    /// The stage it comes from: `stage 4, posture (line 310)`, or `the motion itself`.
    pub stage: String,
    /// The states it occurs in.
    pub states: Vec<String>,
}

/// A clamp or a stretch.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// A joint driven outside its limits, by up to `worst_deg`.
    Clamp {
        joint: String,
        worst_deg: f32,
        limits: (f32, f32),
    },
    /// Frames too fast for the servos, which the player makes longer.
    Slowed { frames: usize, of: usize },
    /// The centre of mass or the zero-moment point under the margin (outside: it falls).
    Balance {
        /// The worst margin, metres (negative: past the edge).
        margin_m: f64,
        /// Which point: `COM` (static) or `ZMP` (dynamic).
        point: &'static str,
        /// The edge it is nearest, and which way the robot would fall over it.
        edge: &'static str,
        direction: &'static str,
        /// When, seconds.
        time_s: f64,
    },
}

impl Problem {
    /// What to group by: the joint, or the stretch.
    fn key(&self) -> String {
        match self {
            Problem::Clamp { joint, .. } => format!("clamp {joint}"),
            Problem::Slowed { .. } => "slowed".into(),
            Problem::Balance { .. } => "balance".into(),
        }
    }

    /// The larger of two findings of one kind (the worst clamp, the most frames).
    fn worst(self, other: &Problem) -> Problem {
        match (self, other) {
            (
                Problem::Clamp {
                    joint,
                    worst_deg,
                    limits,
                },
                Problem::Clamp { worst_deg: w, .. },
            ) => Problem::Clamp {
                joint,
                worst_deg: worst_deg.max(*w),
                limits,
            },
            (Problem::Slowed { frames, of }, Problem::Slowed { frames: f, of: o }) => {
                match frames >= *f {
                    true => Problem::Slowed { frames, of },
                    false => Problem::Slowed { frames: *f, of: *o },
                }
            }
            (Problem::Balance { margin_m, .. }, other @ Problem::Balance { margin_m: m, .. })
                if *m < margin_m =>
            {
                other.clone()
            }
            (p, _) => p,
        }
    }
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.problem {
            Problem::Clamp {
                joint,
                worst_deg,
                limits: (lo, hi),
            } => write!(
                f,
                "clamp  {}: {joint} up to {worst_deg:.1}° past its limits ({lo}..{hi}), from {}",
                self.motion, self.stage
            )?,
            Problem::Slowed { frames, of } => write!(
                f,
                "slowed {}: up to {frames} of {of} frames too fast for the servos (the player \
                 makes them longer), from {}",
                self.motion, self.stage
            )?,
            Problem::Balance {
                margin_m,
                point,
                edge,
                direction,
                time_s,
            } if *margin_m < 0.0 => write!(
                f,
                "balance {}: tips over {direction} at {time_s:.1} s: {point} {:.1} cm past the \
                 {edge} edge, from {}",
                self.motion,
                -margin_m * 100.0,
                self.stage
            )?,
            Problem::Balance {
                margin_m,
                point,
                edge,
                time_s,
                ..
            } => write!(
                f,
                "balance {}: close to tipping at {time_s:.1} s: {point} {:.1} cm inside the \
                 {edge} edge, from {}",
                self.motion,
                margin_m * 100.0,
                self.stage
            )?,
        }
        let shown: Vec<&str> = self.states.iter().take(4).map(String::as_str).collect();
        match self.states.len() - shown.len() {
            0 => write!(f, "; in {}", shown.join("; ")),
            more => write!(f, "; in {} and {more} more states", shown.join("; ")),
        }
    }
}

/// Lints `rules` on `robot` with `effects` (see the module's comment).
pub fn lint(rules: &Rules, effects: &Effects, robot: &RobotProfile) -> Lint {
    let mut motions: BTreeSet<String> = BTreeSet::new();
    motions.insert(rules.greet_motion.clone());
    motions.extend(rules.gestures.iter().cloned());
    for e in &rules.emotions {
        motions.extend(e.alternatives.iter().map(|a| a.motion.clone()));
    }
    for a in &rules.actions {
        motions.extend(a.alternatives.iter().map(|a| a.motion.clone()));
    }
    let mut grid: Vec<f64> = (0..)
        .map(|k| (f64::from(k) * rules.step * 1e9).round() / 1e9)
        .take_while(|x| *x < 1.0)
        .chain([1.0, rules.start_intensity])
        .collect();
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let mut out = Lint {
        motions: motions.iter().cloned().collect(),
        ..Lint::default()
    };
    let home = robot.home_pose();
    let mut mind = Mind::new(rules.clone());
    // (motion, chain) → its problems; a chain shared by many states runs once.
    let mut runs: HashMap<(String, String), Vec<(Problem, String)>> = HashMap::new();
    // (motion, problem key, stage) → the worst of it and its states, in the order found.
    let mut groups: BTreeMap<(String, String, String), (Problem, Vec<String>)> = BTreeMap::new();
    for e in &rules.emotions {
        for &x in &grid {
            for physical in rules.physical.keys() {
                mind.set_state(State {
                    mood: Mood {
                        emotion: e.name.clone(),
                        intensity: x,
                    },
                    physical: physical.clone(),
                });
                let state = mind.state_text(mind.state(), ", ");
                let state = state
                    .rsplit_once(", ")
                    .map_or(state.clone(), |(s, _)| s.into());
                out.states += 1;
                let plan = mind.chain();
                for motion in &motions {
                    let key = (motion.clone(), format!("{plan:?}"));
                    let problems = runs.entry(key).or_insert_with(|| {
                        out.runs += 1;
                        let (problems, failures) = run(motion, &plan, rules, effects, robot, &home);
                        out.failures
                            .extend(failures.into_iter().map(|f| format!("{motion}: {f}")));
                        problems
                    });
                    for (problem, stage) in problems.iter() {
                        let key = (motion.clone(), problem.key(), stage.clone());
                        let group = groups
                            .entry(key)
                            .or_insert_with(|| (problem.clone(), Vec::new()));
                        group.0 = group.0.clone().worst(problem);
                        group.1.push(state.clone());
                    }
                }
            }
        }
    }
    out.failures.sort();
    out.failures.dedup();
    out.findings = groups
        .into_iter()
        .map(|((motion, _, stage), (problem, states))| Finding {
            motion,
            problem,
            stage,
            states,
        })
        .collect();
    out
}

/// One motion through one chain, stage by stage: its problems with the stage each comes from,
/// and what failed.
fn run(
    name: &str,
    plan: &[StagePlan],
    rules: &Rules,
    effects: &Effects,
    robot: &RobotProfile,
    home: &[f32],
) -> (Vec<(Problem, String)>, Vec<String>) {
    let mut failures = Vec::new();
    let mut motion = match robot.basic_motion(name) {
        Ok(m) => m,
        Err(e) => return (Vec::new(), vec![e.to_string()]),
    };
    let chain = match build_chain(plan, &rules.path, effects) {
        Ok(c) => c,
        Err(e) => return (Vec::new(), vec![e.to_string()]),
    };
    chain.widen_postures(&mut motion, robot);
    let stage_name = |i: usize| {
        let s = &plan[i];
        match s.line {
            Some(line) => format!("stage {}, {} (line {line})", i + 1, s.effect),
            None => format!("stage {}, {}", i + 1, s.effect),
        }
    };
    // Since when each joint has been outside its limits, and the player has had to slow it.
    let mut outside: HashMap<String, String> = HashMap::new();
    let mut slowed_since: Option<String> = None;
    let mut unbalanced_since: Option<String> = None;
    let mut unbalanced: Option<Problem> = None;
    let mut look = |motion: &Motion, stage: &str| {
        let report = robot.clamp_report(motion);
        outside.retain(|joint, _| report.clamped.iter().any(|c| c.channel == *joint));
        for c in &report.clamped {
            outside
                .entry(c.channel.clone())
                .or_insert_with(|| stage.to_string());
        }
        let slowed = slowed(motion, robot, home);
        match (slowed, &slowed_since) {
            (0, _) => slowed_since = None,
            (_, None) => slowed_since = Some(stage.to_string()),
            _ => {}
        }
        unbalanced = balance(motion, robot);
        match (&unbalanced, &unbalanced_since) {
            (None, _) => unbalanced_since = None,
            (Some(_), None) => unbalanced_since = Some(stage.to_string()),
            _ => {}
        }
    };
    look(&motion, "the motion itself");
    for i in 0..chain.stages.len() {
        if let Err(e) = chain.run_stage(i, effects, &mut motion, Some(robot)) {
            failures.push(format!("{e}; stage skipped"));
        }
        look(&motion, &stage_name(i));
    }
    let mut problems = Vec::new();
    for c in robot.clamp_report(&motion).clamped {
        let joint = robot
            .joint(&c.channel)
            .expect("reported channels are joints");
        let stage = outside.get(&c.channel).cloned().unwrap_or_default();
        let problem = Problem::Clamp {
            joint: c.channel,
            worst_deg: c.worst_deg,
            limits: (joint.min, joint.max),
        };
        problems.push((problem, stage));
    }
    let frames = slowed(&motion, robot, home);
    if let (true, Some(stage)) = (frames > 0, slowed_since) {
        let of = motion.frames();
        problems.push((Problem::Slowed { frames, of }, stage));
    }
    // The last look saw the final motion.
    if let (Some(problem), Some(stage)) = (unbalanced, unbalanced_since) {
        problems.push((problem, stage));
    }
    (problems, failures)
}

/// The worst margin of `motion` played on `robot` (the player clamps it), when it is under
/// the robot's `min_margin_m` (`None` on a robot without masses or soles). The rules' motions
/// are blended into (their flow), so each is judged from its own first pose, not from a jump
/// out of home.
fn balance(motion: &Motion, robot: &RobotProfile) -> Option<Problem> {
    let report = adverb_robot::balance::entered(motion, robot).ok()?;
    let (i, measure) = report.worst_of_both()?;
    let margin_m = report.margin(i, measure);
    (margin_m < report.min_margin_m).then(|| Problem::Balance {
        margin_m,
        point: measure.point(),
        edge: report.edge(i, measure).name(),
        direction: report.direction(i, measure),
        time_s: report.rows[i].time_s,
    })
}

/// How many frames of `motion` the player slows, played from `home` after the joint limits.
fn slowed(motion: &Motion, robot: &RobotProfile, home: &[f32]) -> usize {
    let mut clamped = motion.clone();
    robot.clamp(&mut clamped);
    Frames::slowed(&clamped, robot, home).map_or(0, |f| f.len())
}
