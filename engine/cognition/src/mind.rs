//! The robot's mind: one turn of the interaction rule system. What perception and dialogue
//! found goes in ([`Input`], the thesis's I_PC); what the robot does comes out ([`Response`],
//! I_CR). Every rule that fires is named in [`Response::fired`], so `adverb explain` can say why.

use std::collections::{BTreeMap, VecDeque};

use super::rules::{Alternative, Flip, Flow, Rules, Source, StagePlan};

/// An emotion and how strongly it is felt.
#[derive(Debug, Clone, PartialEq)]
pub struct Mood {
    /// A declared emotion's name.
    pub emotion: String,
    /// 0..=1, in steps.
    pub intensity: f64,
}

/// The whole state the rules act on.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub mood: Mood,
    /// A declared physical state's name.
    pub physical: String,
}

impl State {
    /// `EMOTION:INTENSITY[:PHYSICAL]` (`anger:0.5:tired`) under `rules`: a region's name stands
    /// for its emotion (`rage` is anger); the physical state defaults to the rules' start.
    pub fn parse(text: &str, rules: &Rules) -> Result<State, String> {
        let parts: Vec<&str> = text.split(':').collect();
        let (emotion, intensity, physical) = match parts.as_slice() {
            [e, i] => (*e, *i, rules.start_physical.as_str()),
            [e, i, p] => (*e, *i, *p),
            _ => {
                return Err(format!(
                    "`{text}`: write EMOTION:INTENSITY[:PHYSICAL], e.g. anger:0.5:tired"
                ));
            }
        };
        let Some(emotion) = rules
            .emotions
            .iter()
            .find(|e| e.name == emotion || e.regions.iter().any(|r| r == emotion))
            .map(|e| e.name.as_str())
        else {
            let known: Vec<&str> = rules.emotions.iter().map(|e| e.name.as_str()).collect();
            return Err(format!(
                "no emotion or region `{emotion}` in {} (emotions: {})",
                rules.path.display(),
                known.join(", ")
            ));
        };
        if !rules.physical.contains_key(physical) {
            return Err(format!(
                "no physical state `{physical}` in {}",
                rules.path.display()
            ));
        }
        let intensity: f64 = intensity
            .parse()
            .ok()
            .filter(|i| (0.0..=1.0).contains(i))
            .ok_or_else(|| format!("intensity `{intensity}` is not a number within 0..=1"))?;
        Ok(State {
            mood: Mood {
                emotion: emotion.into(),
                intensity,
            },
            physical: physical.into(),
        })
    }
}

/// A person the vision layer recognised, with how their last interaction ended (from memory).
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    pub name: String,
    /// The state their last interaction ended in, if they have one.
    pub last: Option<State>,
}

/// One turn's perception and dialogue.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Input {
    /// What the user said, if anything.
    pub sentence: Option<String>,
    /// What the chatbot answered.
    pub reply: Option<String>,
    /// How many faces the camera sees, if there is a camera.
    pub faces: Option<usize>,
    /// Who is there, if recognised (or given with `--user`).
    pub person: Option<Person>,
}

/// A reserved command's effect on the session (what the cognition layer does not act on).
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    ShowState,
    HideState,
    Quit,
}

/// What the robot does this turn.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// The chatbot's reply, to print and speak.
    pub reply: Option<String>,
    /// The basic motion to play, if any.
    pub motion: Option<String>,
    /// A sound file to play with it.
    pub music: Option<std::path::PathBuf>,
    /// May the next action interrupt this one?
    pub flow: Flow,
    /// The adverb chain for the motion.
    pub chain: Vec<StagePlan>,
    /// Why the chain is what it is: which chain (an emotion's own or the shared one), at which
    /// intensity, and each limited stage that applied or was left out, as sentences.
    pub chain_why: Vec<String>,
    /// When the chain changed with the state and the rules blend changes
    /// (`transitions.blend_s`): the chain the motion blends in from.
    pub blend: Option<Blend>,
    /// The state after the turn.
    pub state: State,
    /// Its region name, e.g. `annoyance`.
    pub region: String,
    /// The heartbeat.
    pub bpm: f64,
    /// The rules that fired, in order, as sentences.
    pub fired: Vec<String>,
    /// The names of the actions and triggers that fired (what the person memory keeps).
    pub keywords: Vec<String>,
    /// A reserved command for the session.
    pub command: Option<Command>,
    /// The interaction ended this turn (all faces gone).
    pub ended: bool,
}

/// A change of chain to blend in: the motion runs through both chains and the result
/// cross-fades from `from`'s to the new chain's over `seconds`
/// ([`adverb_motion::blend::cross_fade`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Blend {
    /// The chain of the state before the turn.
    pub from: Vec<StagePlan>,
    /// How long the cross-fade takes.
    pub seconds: f64,
}

/// What a reserved command did: the session command, the motion to play, and a sentence.
type Handled = (Option<Command>, Option<String>, String);

/// The context variable whose change the rules report as a change of subject.
pub const TOPIC: &str = "Topic";
/// The context variable that holds the recognised person's name.
pub const USERNAME: &str = "Username";

/// What the rules of one turn have decided so far.
#[derive(Default)]
struct Turn {
    /// The rules that fired, as sentences.
    fired: Vec<String>,
    /// The actions and triggers that fired.
    keywords: Vec<String>,
    /// Did a rule stir an emotion (so rule 6 does not apply)?
    stirred: bool,
    /// The motion chosen, with its flow and music.
    motion: Option<(String, Flow, Option<std::path::PathBuf>)>,
    /// The interaction ended.
    ended: bool,
}

/// The interaction rule system, with its state between turns.
#[derive(Debug, Clone)]
pub struct Mind {
    rules: Rules,
    state: State,
    interacting: bool,
    faces: usize,
    /// Context variables (Topic, It, Username, …).
    context: BTreeMap<String, String>,
    /// Which triggers fired in each of the last turns (newest last).
    history: VecDeque<Vec<String>>,
    next_gesture: usize,
    turns: usize,
}

impl Mind {
    /// A mind in the rules' start state (rule 1).
    pub fn new(rules: Rules) -> Mind {
        let state = State {
            mood: Mood {
                emotion: rules.start_emotion.clone(),
                intensity: rules.start_intensity,
            },
            physical: rules.start_physical.clone(),
        };
        Mind {
            rules,
            state,
            interacting: false,
            faces: 0,
            context: BTreeMap::new(),
            history: VecDeque::new(),
            next_gesture: 0,
            turns: 0,
        }
    }

    /// The rules it runs.
    pub fn rules(&self) -> &Rules {
        &self.rules
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Puts the mind in `state` (e.g. `adverb explain --state`).
    pub fn set_state(&mut self, state: State) {
        self.state = state;
    }

    /// Marks the interaction as already under way (so the next input is not a greeting).
    pub fn set_interacting(&mut self, interacting: bool) {
        self.interacting = interacting;
    }

    /// Is an interaction under way (someone talked, or a face appeared, and has not gone)?
    pub fn interacting(&self) -> bool {
        self.interacting
    }

    /// The captured context variables.
    pub fn context(&self) -> &BTreeMap<String, String> {
        &self.context
    }

    /// Turns taken so far.
    pub fn turns(&self) -> usize {
        self.turns
    }

    /// The heartbeat at `intensity` (rule 8).
    pub fn bpm(&self, intensity: f64) -> f64 {
        self.rules.min_bpm + (self.rules.max_bpm - self.rules.min_bpm) * intensity
    }

    /// The region name of a mood: mild up to 1/3, basic up to 2/3, intense above; 0 is calm.
    pub fn region(&self, mood: &Mood) -> String {
        let Some(e) = self.rules.emotion(&mood.emotion) else {
            return mood.emotion.clone();
        };
        match region_band(mood.intensity) {
            0 => self.rules.calm_name.clone(),
            band => e.regions[usize::from(band) - 1].clone(),
        }
    }

    /// Stirs `emotion` once (rules 5 and 7); returns what happened, as a sentence.
    fn stir(&mut self, emotion: &str, why: &str) -> String {
        let step = self.rules.step;
        let before = self.state.mood.clone();
        let opposite = self
            .rules
            .emotion(&before.emotion)
            .is_some_and(|e| e.opposite == emotion);
        if before.intensity <= 0.0 {
            // Nothing is felt: the new emotion starts at one step, whatever it is.
            self.state.mood = Mood {
                emotion: emotion.into(),
                intensity: step,
            };
            format!("{why}: {emotion} starts at {step}")
        } else if before.emotion == emotion {
            self.state.mood.intensity = round(before.intensity + step).min(1.0);
            format!(
                "{why}: {emotion} again, intensity rises to {}",
                self.state.mood.intensity
            )
        } else if opposite {
            let lowered = round(before.intensity - self.rules.opposite_steps * step);
            if lowered < 0.0 {
                let flipped = match self.rules.flip {
                    Flip::OneMinusPrevious => 1.0 - before.intensity,
                    Flip::Remainder => -lowered,
                    Flip::Fixed(x) => x,
                };
                self.state.mood = Mood {
                    emotion: emotion.into(),
                    intensity: round(flipped).clamp(0.0, 1.0),
                };
                format!(
                    "{why}: the opposite of {} lowers it below 0, so it flips to {emotion} at {}",
                    before.emotion, self.state.mood.intensity
                )
            } else {
                self.state.mood.intensity = lowered;
                format!(
                    "{why}: the opposite of {}, intensity falls to {lowered}",
                    before.emotion
                )
            }
        } else {
            self.state.mood = Mood {
                emotion: emotion.into(),
                intensity: step,
            };
            format!("{why}: {emotion} replaces {}, at {step}", before.emotion)
        }
    }

    /// One turn: a reserved command acts alone; otherwise the faces, then the thesis's rules in
    /// order, each in its own method below.
    pub fn turn(&mut self, input: &Input) -> Response {
        self.turns += 1;
        let sentence = input
            .sentence
            .as_deref()
            .map(str::trim)
            .filter(|s| !s.is_empty());
        if let Some(s) = sentence
            && let Some(handled) = self.command(s)
        {
            return self.command_response(input, handled);
        }
        // The chain before the turn, to blend from if the turn changes it.
        let before = (self.rules.blend_s > 0.0).then(|| self.chain_key());
        let mut turn = Turn::default();
        let appeared = self.faces(input, &mut turn);
        self.rule_2_interaction_starts(input, sentence.is_some(), appeared, &mut turn);
        self.capture_context(input, sentence, &mut turn);
        if let Some(s) = sentence {
            self.rule_3_action(s, &mut turn);
            let seen = self.rule_5_triggers(s, &mut turn);
            self.rule_7_trends(&seen, &mut turn);
            self.rule_6_boredom(&mut turn);
            self.rule_4_and_9_motion(&mut turn);
            turn.keywords.extend(seen);
        }
        let mut out = self.response(input, turn.fired);
        out.keywords = turn.keywords;
        out.ended = turn.ended;
        if let Some((m, flow, music)) = turn.motion {
            out.motion = Some(m);
            out.flow = flow;
            out.music = music;
            (out.chain, out.chain_why) = self.chain_with_reasons();
            // A new emotion, region or physical state whose chain reads differently (joy and
            // anger at one intensity share the shared chain: nothing to blend).
            if let Some((key, from)) = before
                && key != self.chain_key().0
                && from != out.chain
            {
                let seconds = self.rules.blend_s;
                out.chain_why.push(format!(
                    "blends in over {seconds} s from the chain of {key} (transitions.blend_s)"
                ));
                out.blend = Some(Blend { from, seconds });
            }
        }
        out
    }

    /// What picks the chain (`joy (serenity, neutral)`: emotion, region, physical state), and
    /// the chain.
    fn chain_key(&self) -> (String, Vec<StagePlan>) {
        let State { mood, physical } = &self.state;
        let key = format!("{} ({}, {physical})", mood.emotion, self.region(mood));
        (key, self.chain())
    }

    /// `seconds` of silence pass: the intensity falls by the rules' `decay_per_second` (down to
    /// 0). Call it before a turn (and before the chatbot answers, so the words know the mood
    /// too); returns what it did, as a sentence, if anything.
    pub fn pass_time(&mut self, seconds: f64) -> Option<String> {
        let rate = self.rules.decay_per_second;
        if !(seconds > 0.0 && rate > 0.0) {
            return None;
        }
        let before = self.state.mood.intensity;
        let after = round_3((before - rate * seconds).max(0.0));
        if after == before {
            return None;
        }
        self.state.mood.intensity = after;
        Some(format!(
            "{seconds:.1} s of silence ({rate} per second): intensity decays from {before} to {after}"
        ))
    }

    /// A response that only reports the state, with `fired` as its reasons.
    fn response(&self, input: &Input, fired: Vec<String>) -> Response {
        Response {
            reply: input.reply.clone(),
            motion: None,
            music: None,
            flow: Flow::Free,
            chain: Vec::new(),
            chain_why: Vec::new(),
            blend: None,
            state: self.state.clone(),
            region: self.region(&self.state.mood),
            bpm: self.bpm(self.state.mood.intensity),
            fired,
            keywords: Vec::new(),
            command: None,
            ended: false,
        }
    }

    /// What a reserved command answers: no chatbot reply, its session command, and its motion
    /// (`PLAY`) with the current chain.
    fn command_response(&self, input: &Input, handled: Result<Handled, String>) -> Response {
        let (command, motion, what) = match handled {
            Ok(handled) => handled,
            Err(e) => {
                let mut out = self.response(input, vec![e]);
                out.reply = None;
                return out;
            }
        };
        let mut out = self.response(input, vec![what]);
        out.reply = None;
        out.command = command;
        if let Some(m) = motion {
            // PLAY of a motion an action plays moves as that action does (dance is bound).
            if let Some(a) = self
                .rules
                .actions
                .iter()
                .flat_map(|a| &a.alternatives)
                .find(|a| a.motion == m)
            {
                out.flow = a.flow;
                out.music = a.music.clone();
            }
            (out.chain, out.chain_why) = self.chain_with_reasons();
            out.motion = Some(m);
        }
        out
    }

    /// Faces: a face where there was none starts the interaction (the return value); none left
    /// ends it.
    fn faces(&mut self, input: &Input, turn: &mut Turn) -> bool {
        let Some(n) = input.faces else {
            return false;
        };
        let before = self.faces;
        self.faces = n;
        if n == 0 && before > 0 && self.interacting {
            self.interacting = false;
            turn.ended = true;
            turn.fired
                .push("all faces gone: the interaction ends".into());
        }
        n > 0 && before == 0
    }

    /// Rule 2: an interaction starts with the greeting emotion, or where a returning person's
    /// last interaction ended; a face that appears without words is greeted with a motion.
    fn rule_2_interaction_starts(
        &mut self,
        input: &Input,
        spoken: bool,
        appeared: bool,
        turn: &mut Turn,
    ) {
        if self.interacting || !(spoken || appeared) {
            return;
        }
        self.interacting = true;
        let remembered = input
            .person
            .as_ref()
            .and_then(|p| p.last.as_ref().map(|l| (p, l)));
        // A state remembered under other rules may name an emotion these rules do not have: the
        // interaction then starts afresh; an unknown physical state becomes the rules' start.
        let remembered = match remembered {
            Some((p, last)) if self.rules.emotion(&last.mood.emotion).is_none() => {
                turn.fired.push(format!(
                    "{} is back, but their last emotion `{}` is not in these rules: a fresh start",
                    p.name, last.mood.emotion
                ));
                None
            }
            other => other,
        };
        match remembered {
            Some((p, last)) => {
                self.state = last.clone();
                if !self.rules.physical.contains_key(&last.physical) {
                    self.state.physical = self.rules.start_physical.clone();
                    turn.fired.push(format!(
                        "their last physical state `{}` is not in these rules: `{}` instead",
                        last.physical, self.state.physical
                    ));
                }
                turn.fired.push(format!(
                    "{} is back: the robot starts where their last interaction ended ({} {}, {})",
                    p.name, last.mood.emotion, last.mood.intensity, self.state.physical
                ));
            }
            None => {
                let e = self.rules.greet_emotion.clone();
                turn.fired
                    .push(self.stir(&e, "rule 2, an interaction starts"));
            }
        }
        turn.stirred = true;
        if !spoken {
            let greet = self.rules.greet_motion.clone();
            turn.fired.push(format!("a face appeared: {greet}"));
            turn.motion = Some((greet, Flow::Free, None));
        }
    }

    /// Context variables captured from the input and the reply; the recognised person is the
    /// `Username`.
    fn capture_context(&mut self, input: &Input, sentence: Option<&str>, turn: &mut Turn) {
        for c in &self.rules.captures {
            let text = match c.from {
                Source::Input => sentence,
                Source::Reply => input.reply.as_deref(),
            };
            if let Some(value) = text
                .and_then(|t| c.pattern.captures(t))
                .and_then(|m| m.get(1))
            {
                let value = value.as_str().to_string();
                if c.variable == TOPIC && self.context.get(TOPIC).is_some_and(|t| *t != value) {
                    turn.fired.push(format!("the subject changes to {value}"));
                }
                turn.fired
                    .push(format!("captured {} = {value}", c.variable));
                self.context.insert(c.variable.clone(), value);
            }
        }
        if let Some(p) = &input.person {
            self.context.insert(USERNAME.into(), p.name.clone());
        }
    }

    /// Rule 3: a keyword action; the first that matches and has an alternative for the state
    /// before this sentence (the state the chatbot answers in) wins.
    fn rule_3_action(&mut self, sentence: &str, turn: &mut Turn) {
        let State { mood, physical } = &self.state;
        let region = self.region(mood);
        let mut chosen = None;
        for a in self
            .rules
            .actions
            .iter()
            .filter(|a| a.pattern.is_match(sentence))
        {
            match Alternative::choose(&a.alternatives, &mood.emotion, &region, physical) {
                (Some(alt), passed) => {
                    chosen = Some((a, alt, passed));
                    break;
                }
                (None, passed) => turn.fired.push(format!(
                    "action `{}` matches, but none of its alternatives applies: {}",
                    a.name,
                    passed.join("; ")
                )),
            }
        }
        let Some((a, alt, passed)) = chosen else {
            return;
        };
        let (name, alt) = (a.name.clone(), alt.clone());
        let mut why = format!("rule 3, action `{name}`: {}", alt.motion);
        if a.alternatives.len() > 1 || alt.when != super::rules::When::default() {
            why.push_str(&format!(" ({})", alt.describe()));
            for p in passed {
                why.push_str(&format!("; {p}"));
            }
        }
        turn.keywords.push(name.clone());
        turn.fired.push(why);
        if let Some(e) = &alt.stir {
            turn.fired
                .push(self.stir(e, &format!("action `{name}` stirs {e}")));
            turn.stirred = true;
        }
        turn.motion = Some((alt.motion, alt.flow, alt.music));
    }

    /// Rule 5: every trigger that matches stirs its emotion and sets its physical state.
    /// Returns the names of those that fired.
    fn rule_5_triggers(&mut self, sentence: &str, turn: &mut Turn) -> Vec<String> {
        let matching: Vec<_> = self
            .rules
            .triggers
            .iter()
            .filter(|t| t.pattern.is_match(sentence))
            .cloned()
            .collect();
        let mut seen = Vec::new();
        for t in matching {
            seen.push(t.name.clone());
            if let Some(e) = &t.emotion {
                turn.fired
                    .push(self.stir(e, &format!("trigger `{}`", t.name)));
                turn.stirred = true;
            }
            if let Some(p) = &t.physical {
                turn.fired
                    .push(format!("trigger `{}`: physical state {p}", t.name));
                self.state.physical = p.clone();
            }
        }
        seen
    }

    /// Rule 7's trends: a trigger seen often enough in the last turns raises its emotion again.
    fn rule_7_trends(&mut self, seen: &[String], turn: &mut Turn) {
        self.history.push_back(seen.to_vec());
        while self.history.len() > self.rules.trend_window {
            self.history.pop_front();
        }
        let trends: Vec<_> = self.rules.trends.clone();
        for t in trends.iter().filter(|t| seen.contains(&t.trigger)) {
            let count = self
                .history
                .iter()
                .filter(|turn| turn.contains(&t.trigger))
                .count();
            if count >= t.at_least {
                let why = format!(
                    "trend `{}` ({} {count} times in the last {} turns)",
                    t.name,
                    t.trigger,
                    self.history.len()
                );
                match &t.emotion {
                    Some(e) => turn.fired.push(self.stir(e, &why)),
                    None => turn.fired.push(why),
                }
            }
        }
    }

    /// Rule 6: an input that stirs nothing bores the robot.
    fn rule_6_boredom(&mut self, turn: &mut Turn) {
        if turn.stirred {
            return;
        }
        let before = self.state.mood.intensity;
        self.state.mood.intensity = round(before - self.rules.decay).max(0.0);
        turn.fired.push(format!(
            "rule 6, nothing stirred: intensity decays to {}",
            self.state.mood.intensity
        ));
    }

    /// The motion when no action chose one: the stirred emotion's (rule 9), else the next
    /// conversational gesture (rule 4).
    fn rule_4_and_9_motion(&mut self, turn: &mut Turn) {
        if turn.motion.is_some() {
            return;
        }
        if turn.stirred
            && let Some(e) = self.rules.emotion(&self.state.mood.emotion)
        {
            let region = self.region(&self.state.mood);
            let (alt, passed) =
                Alternative::choose(&e.alternatives, &e.name, &region, &self.state.physical);
            let alt = alt.expect("an emotion's own motion is its unguarded last alternative");
            let mut why = format!("rule 9, {} shows as {}", e.name, alt.motion);
            if e.alternatives.len() > 1 {
                why.push_str(&format!(" ({})", alt.describe()));
                for p in passed {
                    why.push_str(&format!("; {p}"));
                }
            }
            turn.fired.push(why);
            turn.motion = Some((alt.motion.clone(), alt.flow, alt.music.clone()));
        } else {
            let g = self.rules.gestures[self.next_gesture % self.rules.gestures.len()].clone();
            self.next_gesture += 1;
            turn.fired
                .push(format!("rule 4, ordinary conversation: gesture {g}"));
            turn.motion = Some((g, Flow::Free, None));
        }
    }

    /// Handles a reserved command: `(session command, motion to play, what happened)`, or an
    /// error sentence; `None` when `s` is no command.
    fn command(&mut self, s: &str) -> Option<Result<Handled, String>> {
        let c = &self.rules.commands;
        if c.show_state.is_match(s) {
            return Some(Ok((
                Some(Command::ShowState),
                None,
                "command: show the state".into(),
            )));
        }
        if c.hide_state.is_match(s) {
            return Some(Ok((
                Some(Command::HideState),
                None,
                "command: hide the state".into(),
            )));
        }
        if c.quit.is_match(s) {
            return Some(Ok((Some(Command::Quit), None, "command: quit".into())));
        }
        if let Some(m) = c.play.captures(s) {
            let motion = m.get(1).map_or("", |g| g.as_str()).to_string();
            return Some(Ok((
                None,
                Some(motion.clone()),
                format!("command: play {motion}"),
            )));
        }
        if let Some(m) = c.set_mood.captures(s) {
            let p = m.get(1).map_or("", |g| g.as_str()).to_lowercase();
            if !self.rules.physical.contains_key(&p) {
                let known: Vec<&str> = self.rules.physical.keys().map(String::as_str).collect();
                return Some(Err(format!(
                    "no physical state `{p}` ({}known: {})",
                    adverb_motion::config::DidYouMean::among(&p, known.iter().copied()),
                    known.join(", ")
                )));
            }
            self.state.physical = p.clone();
            return Some(Ok((None, None, format!("command: physical state {p}"))));
        }
        if let Some(m) = c.set_emotion.captures(s) {
            let e = m.get(1).map_or("", |g| g.as_str()).to_lowercase();
            let i: Option<f64> = m.get(2).and_then(|g| g.as_str().parse().ok());
            if self.rules.emotion(&e).is_none() {
                let known: Vec<&str> = self
                    .rules
                    .emotions
                    .iter()
                    .map(|x| x.name.as_str())
                    .collect();
                return Some(Err(format!(
                    "no emotion `{e}` (known: {})",
                    known.join(", ")
                )));
            }
            let Some(i) = i.filter(|i| (0.0..=1.0).contains(i)) else {
                return Some(Err("the intensity must be a number within 0..=1".into()));
            };
            self.state.mood = Mood {
                emotion: e.clone(),
                intensity: i,
            };
            return Some(Ok((None, None, format!("command: emotion {e} at {i}"))));
        }
        None
    }

    /// The chain for the current state: the emotion's own chain, or the shared one, at the
    /// effective intensity (the intensity plus the physical state's shift), without the stages
    /// limited to other states; then the physical state's stages.
    pub fn chain(&self) -> Vec<StagePlan> {
        self.chain_with_reasons().0
    }

    /// [`Mind::chain`], and why (see [`Response::chain_why`]).
    pub fn chain_with_reasons(&self) -> (Vec<StagePlan>, Vec<String>) {
        let State { mood, physical } = &self.state;
        let physical_rule = self.rules.physical.get(physical);
        let shift = physical_rule.map_or(0.0, |p| p.shift);
        let x = round((mood.intensity + shift).clamp(0.0, 1.0));
        let region = self.region(mood);
        let (stages, own) = self.rules.chain_for(&mood.emotion, &region);
        let at = match shift {
            0.0 => format!("at intensity {x}"),
            _ => format!(
                "at intensity {x} ({} {shift:+} for {physical})",
                mood.intensity
            ),
        };
        let mut why = vec![match own {
            Some(own) => format!("the chain of {own}, {at}"),
            None => format!(
                "the shared chain (no chain of its own for emotion {} or region {region}), {at}",
                mood.emotion
            ),
        }];
        let mut plan = Vec::new();
        for s in stages {
            match s.when.excludes(&mood.emotion, &region, physical) {
                Some(reason) => {
                    why.push(format!("left out {} (line {}): {reason}", s.effect, s.line))
                }
                None => {
                    if s.when != super::rules::When::default() {
                        why.push(format!(
                            "{} (line {}) applies: for {}",
                            s.effect,
                            s.line,
                            s.when.describe()
                        ));
                    }
                    plan.push(s.plan(x));
                }
            }
        }
        if let Some(p) = physical_rule.filter(|p| !p.stages.is_empty()) {
            why.push(format!("then the {physical} state's posture {}", p.posture));
            plan.extend(p.stages.iter().map(|s| s.plan(x)));
        }
        (plan, why)
    }

    /// The state as one line of text, its parts joined by `sep`: `anger 0.5 (anger), tired,
    /// 100 bpm`.
    pub fn state_text(&self, state: &State, sep: &str) -> String {
        format!(
            "{} {} ({}){sep}{}{sep}{:.0} bpm",
            state.mood.emotion,
            state.mood.intensity,
            self.region(&state.mood),
            state.physical,
            self.bpm(state.mood.intensity)
        )
    }
}

/// Which region an intensity is in: 0 calm (intensity 0), 1 mild (up to 1/3), 2 basic (up to
/// 2/3), 3 intense.
pub fn region_band(intensity: f64) -> u8 {
    match intensity {
        i if i <= 0.0 => 0,
        i if i <= 1.0 / 3.0 + 1e-9 => 1,
        i if i <= 2.0 / 3.0 + 1e-9 => 2,
        _ => 3,
    }
}

/// A value as the state line shows it, to 3 decimals: an intensity that time has moved, a
/// chain's parameters.
pub(crate) fn round_3(x: f64) -> f64 {
    (x * 1e3).round() / 1e3
}

/// Rounds away float noise from repeated steps (0.1 + 0.2 style), to 1e-9.
fn round(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}
