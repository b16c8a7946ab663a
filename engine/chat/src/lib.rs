//! The interactive robot: the thesis's whole system as one session.
//!
//! Each turn, what the user said (or a face that appeared) goes to the chatbot
//! ([`adverb_dialogue`]) and then, with the reply, to the rules ([`adverb_cognition`]); the
//! motion they choose runs through its adverb chain ([`adverb_core::effects`]) and is handed to the
//! [`Performer`], which plays it on the robot or the simulator while the next input is read.
//! [`Chat`] is one turn at a time without any terminal; [`conversation::converse`] is the loop
//! over inputs that `adverb chat` runs, and the latency benchmark drives [`Chat`] the same way.
//!
//! Nothing a turn does can end the session: a plugin that fails is skipped, a chain that cannot
//! be built or a motion that cannot be read plays nothing, the person memory failing is a note,
//! a lost serial line stops motion until the port is back. Each such thing is a [`Turn::notes`]
//! line for the user.

pub mod conversation;
pub mod experiment;
pub mod lint;
pub mod rule_tests;

use std::path::PathBuf;
use std::time::Instant;

use regex::Regex;

use adverb_cognition::{
    Command, Flow, Input, Memory, Mind, Person, Response, Rules, StagePlan, TurnRecord, build_chain,
};
use adverb_core::effects::Effects;
use adverb_dialogue::{Bot, Session};
use adverb_motion::Motion;
use adverb_motion::robot::RobotProfile;
use adverb_robot::performer::{Cue, Event, Performer};
use experiment::{Trial, TrialLog};

/// How a session runs.
#[derive(Debug, Clone)]
pub struct ChatOptions {
    /// Who is talking when no camera says (the person memory keys on it).
    pub user: String,
    /// Experiment mode: the state stays hidden, `GUESS <emotion>` is taken, trials go to this
    /// log.
    pub experiment: Option<PathBuf>,
    /// Write each turn's motion (adverb CSV) here, and a figure of the last one at the end.
    pub record: Option<PathBuf>,
    /// Start with the state line hidden (`SHOW STATE` shows it).
    pub hide_state: bool,
    /// Every motion gives way to the next, whatever the rules' flow: a session that reads on
    /// without waiting for its motions (`chat --no-wait`) must not let them queue.
    pub newest_wins: bool,
}

impl Default for ChatOptions {
    fn default() -> Self {
        ChatOptions {
            user: "guest".into(),
            experiment: None,
            record: None,
            hide_state: false,
            newest_wins: false,
        }
    }
}

/// What one turn did.
#[derive(Debug, Clone)]
pub struct Turn {
    /// The chatbot's answer, to print and speak.
    pub reply: Option<String>,
    /// What the rules decided (`None` for a `GUESS`).
    pub response: Option<Response>,
    /// The motion handed to the performer: its cue id and name.
    pub cue: Option<(u64, String)>,
    /// The state line (emotion, intensity, bpm, physical state, motion, chain), unless hidden.
    pub state_line: Option<StateLine>,
    /// Problems and notices, one line each.
    pub notes: Vec<String>,
    /// The user asked to end the session.
    pub quit: bool,
    /// When the input arrived (the start of the text-to-motion latency).
    pub received: Instant,
}

impl Turn {
    fn new(received: Instant) -> Turn {
        Turn {
            reply: None,
            response: None,
            cue: None,
            state_line: None,
            notes: Vec::new(),
            quit: false,
            received,
        }
    }
}

/// What the robot feels and does after a turn: `[anger 0.5 (anger) · neutral · 100 bpm ·
/// push-ups (free flow) · kb-interp … → resample rate=1.2 → …]` as one line ([`Display`]), or
/// laid out for a terminal's width ([`StateLine::fit`]).
///
/// [`Display`]: std::fmt::Display
#[derive(Debug, Clone, PartialEq)]
pub struct StateLine {
    /// The state, the heartbeat and the motion.
    pub state: String,
    /// The chain's stages as `--effect` takes them (empty when no motion plays).
    pub chain: Vec<String>,
}

impl std::fmt::Display for StateLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.chain.is_empty() {
            true => write!(f, "[{}]", self.state),
            false => write!(f, "[{} · {}]", self.state, self.chain.join(" → ")),
        }
    }
}

impl StateLine {
    /// The line in `width` columns without the terminal breaking words: whole when it fits;
    /// else the state on one line and the chain below it, broken between stages (a stage
    /// longer than a line keeps its own). Every line starts with `indent`.
    pub fn fit(&self, indent: &str, width: usize) -> Vec<String> {
        let whole = format!("{indent}{self}");
        if whole.chars().count() <= width || self.chain.is_empty() {
            return vec![whole];
        }
        let mut lines = vec![format!("{indent}[{}]", self.state)];
        let lead = format!("{indent}  chain: ");
        let mut line = lead.clone();
        for (i, stage) in self.chain.iter().enumerate() {
            let piece = match i {
                0 => stage.clone(),
                _ => format!(" → {stage}"),
            };
            if i > 0 && line.chars().count() + piece.chars().count() > width {
                lines.push(line);
                line = format!("{}→ {stage}", " ".repeat(lead.chars().count()));
            } else {
                line.push_str(&piece);
            }
        }
        lines.push(line);
        lines
    }
}

/// One person's session with the robot.
pub struct Chat<'e> {
    effects: &'e Effects,
    robot: RobotProfile,
    bot: Bot,
    dialogue: Session,
    mind: Mind,
    memory: Option<Memory>,
    person: Person,
    /// The person memory's id of the interaction under way.
    interaction: Option<i64>,
    performer: Performer,
    show_state: bool,
    log: Option<TrialLog>,
    /// The last motion shown in experiment mode, waiting for its guess.
    trial: Option<Trial>,
    guess: Regex,
    record: Option<PathBuf>,
    /// [`ChatOptions::newest_wins`].
    newest_wins: bool,
    /// The last motion played, with its label (turn, state, motion, chain) for the figure.
    last_motion: Option<(Motion, String)>,
    turns: usize,
    next_cue: u64,
    /// When the last turn was taken (for the rules' decay per second of silence).
    last_turn: Option<Instant>,
}

/// The file `--record` keeps a turn's motion in: `turn-007-anger-greet.csv`, by the turn, the
/// emotion and the motion's file stem (when the rules give it by path).
fn record_file(turn: usize, emotion: &str, motion: &str) -> String {
    let stem = std::path::Path::new(motion)
        .file_stem()
        .map_or_else(|| motion.to_string(), |s| s.to_string_lossy().into_owned());
    format!("turn-{turn:03}-{emotion}-{stem}.csv")
}

/// The AIML predicates the session sets to the robot's state before every reply: the emotion,
/// its intensity (0..=1), the region's name (`annoyance`, `rage`, `calm`…) and the physical
/// state. They describe the robot, not the person, so they are not kept in the person memory.
pub const MOOD_PREDICATES: [&str; 4] = ["emotion", "intensity", "region", "physical"];

/// The lines a performer event is worth telling the user; the routine ones (started, finished)
/// are silent.
pub fn describe(event: &Event) -> Option<String> {
    match event {
        Event::Skipped { why, .. } => Some(format!("motion not played: {why}")),
        Event::Lost(why) => Some(format!(
            "serial line lost ({why}); continuing without motion until the port is back"
        )),
        Event::Reconnected(port) => Some(format!("the robot is back on {port}")),
        Event::Started {
            adjustments: Some(what),
            ..
        } => Some(format!("motion played with limits: {what}")),
        Event::Started { .. }
        | Event::Sent { .. }
        | Event::Finished { .. }
        | Event::Homing { .. } => None,
    }
}

/// Whether `text` may be said to the robot: not longer than
/// [`adverb_limits::MAX_CHAT_LINE_BYTES`] (a line pasted by mistake, or a flood, would otherwise
/// go to the chatbot and the memory whole).
pub fn check_line(text: &str) -> Result<(), String> {
    let limit = adverb_limits::MAX_CHAT_LINE_BYTES;
    if text.len() > limit {
        return Err(format!(
            "not said: the line has {} bytes, more than the {} KiB a line may have",
            text.len(),
            limit >> 10
        ));
    }
    Ok(())
}

/// The name a bot's lines go under: its `name` property, else `robot`.
pub fn bot_name(bot: &Bot) -> String {
    match bot.property("name") {
        "" => "robot".to_string(),
        n => n.to_string(),
    }
}

/// What a session is made of: the robot it drives and how, who it talks as, how it decides,
/// and where it remembers people.
pub struct Parts {
    /// The robot's profile.
    pub robot: RobotProfile,
    /// The chatbot.
    pub bot: Bot,
    /// The interaction rules.
    pub rules: Rules,
    /// The background player, connected to the robot or the simulator.
    pub performer: Performer,
    /// The person memory (none: nobody is remembered).
    pub memory: Option<Memory>,
}

impl<'e> Chat<'e> {
    /// A session of `parts`, running its chains through `effects`. The person's last
    /// interaction and dialogue predicates are read now; the notes say what could not be.
    pub fn new(
        effects: &'e Effects,
        parts: Parts,
        options: ChatOptions,
    ) -> (Chat<'e>, Vec<String>) {
        let Parts {
            robot,
            bot,
            rules,
            performer,
            memory,
        } = parts;
        let mut chat = Chat {
            effects,
            robot,
            bot,
            dialogue: Session::new(&options.user),
            mind: Mind::new(rules),
            memory,
            person: Person {
                name: options.user.clone(),
                last: None,
            },
            interaction: None,
            performer,
            show_state: options.experiment.is_none() && !options.hide_state,
            log: options.experiment.as_deref().map(TrialLog::new),
            trial: None,
            guess: Regex::new(r"(?i)^\s*guess(?:\s+(\w+))?\s*$").expect("a valid pattern"),
            record: options.record,
            newest_wins: options.newest_wins,
            last_motion: None,
            turns: 0,
            next_cue: 0,
            last_turn: None,
        };
        let mut notes = Vec::new();
        chat.meet(&options.user, &mut notes);
        if let Some(dir) = &chat.record
            && let Err(e) = std::fs::create_dir_all(dir)
        {
            notes.push(format!("--record {}: {e}", dir.display()));
            chat.record = None;
        }
        (chat, notes)
    }

    /// The robot's name, for its lines ([`bot_name`]).
    pub fn name(&self) -> String {
        bot_name(&self.bot)
    }

    /// The performer (for its events and the simulator).
    pub fn performer(&mut self) -> &mut Performer {
        &mut self.performer
    }

    /// The interaction rules in use.
    pub fn rules(&self) -> &Rules {
        self.mind.rules()
    }

    /// Takes new rules (an edited rules file) without ending the session: the robot keeps its
    /// state, the next turn follows the new rules.
    pub fn set_rules(&mut self, rules: Rules) {
        let state = self.mind.state().clone();
        let interacting = self.mind.interacting();
        self.mind = Mind::new(rules);
        self.mind.set_state(state);
        self.mind.set_interacting(interacting);
    }

    /// Puts the robot in `state` (the studio restoring a session).
    pub fn set_state(&mut self, state: adverb_cognition::State) {
        self.mind.set_state(state);
    }

    /// The robot's state now, with its region's name and heartbeat.
    pub fn state(&self) -> (&adverb_cognition::State, String, f64) {
        let state = self.mind.state();
        (
            state,
            self.mind.region(&state.mood),
            self.mind.bpm(state.mood.intensity),
        )
    }

    /// Who the robot is talking to.
    pub fn person(&self) -> &str {
        &self.person.name
    }

    /// Takes `name` as the person present: their last state and dialogue predicates from memory.
    fn meet(&mut self, name: &str, notes: &mut Vec<String>) {
        self.person = Person {
            name: name.into(),
            last: None,
        };
        self.dialogue = Session::new(name);
        let Some(memory) = &self.memory else { return };
        match memory.last_interaction(name) {
            Ok(last) => self.person.last = last.map(|i| i.state),
            Err(e) => notes.push(format!("person memory: {e}")),
        }
        match memory.predicates(name) {
            Ok(p) => self.dialogue.predicates.extend(p),
            Err(e) => notes.push(format!("person memory: {e}")),
        }
    }

    /// A person the camera recognised: when no interaction is under way, the robot will greet
    /// them as someone it remembers.
    pub fn recognised(&mut self, name: &str) -> Vec<String> {
        let mut notes = Vec::new();
        if self.person.name != name && self.interaction.is_none() {
            self.meet(name, &mut notes);
            notes.push(format!("recognised {name}"));
        }
        notes
    }

    /// Faces seen by the camera: `count` where there were none starts the interaction (the
    /// robot greets), none left ends it.
    pub fn faces(&mut self, count: usize) -> Turn {
        let mut turn = Turn::new(Instant::now());
        self.pass_time(&mut turn);
        let input = Input {
            faces: Some(count),
            person: Some(self.person.clone()),
            ..Input::default()
        };
        if count > 0 && self.interaction.is_none() {
            let name = self.person.name.clone();
            self.person.last = self
                .memory
                .as_ref()
                .and_then(|m| m.last_interaction(&name).ok().flatten())
                .map(|i| i.state);
        }
        let r = self.mind.turn(&input);
        self.respond(&mut turn, None, false, r);
        turn
    }

    /// The silence since the last turn passes over the robot's mood (the rules'
    /// `decay_per_second`); a note says what it did.
    fn pass_time(&mut self, turn: &mut Turn) {
        if let Some(last) = self.last_turn.replace(turn.received)
            && let Some(what) = self
                .mind
                .pass_time(turn.received.duration_since(last).as_secs_f64())
        {
            turn.notes.push(what);
        }
    }

    /// What the user said. A line past [`adverb_limits::MAX_CHAT_LINE_BYTES`] is not said:
    /// the turn has only a note why ([`check_line`]).
    pub fn say(&mut self, text: &str) -> Turn {
        let mut turn = Turn::new(Instant::now());
        if let Err(why) = check_line(text) {
            turn.notes.push(why);
            return turn;
        }
        self.pass_time(&mut turn);
        let text = text.trim();
        if self.log.is_some()
            && let Some(g) = self.guess.captures(text)
        {
            match g.get(1) {
                Some(word) => self.take_guess(word.as_str(), &mut turn),
                None => turn.notes.push(format!(
                    "GUESS needs the emotion you saw: GUESS <emotion> (one of: {})",
                    self.emotion_names().join(", ")
                )),
            }
            return turn;
        }
        // A reserved command is for the robot, not the chatbot.
        let command = self.mind.rules().commands.matches(text);
        let input = Input {
            sentence: Some(text.into()),
            reply: None,
            faces: None,
            person: Some(self.person.clone()),
        };
        let words = Some((&mut self.bot, &mut self.dialogue));
        let taken = take_turn(&mut self.mind, words, input);
        turn.notes
            .extend(taken.warnings.iter().map(|w| format!("dialogue: {w}")));
        self.respond(&mut turn, Some(text), command, taken.response);
        turn
    }

    /// Acts on the rules' response: session commands, memory, the motion, the state line.
    fn respond(&mut self, turn: &mut Turn, text: Option<&str>, command: bool, r: Response) {
        self.turns += 1;
        match r.command {
            Some(Command::ShowState) if self.log.is_some() => turn
                .notes
                .push("the state stays hidden in experiment mode".into()),
            Some(Command::ShowState) => self.show_state = true,
            Some(Command::HideState) => self.show_state = false,
            Some(Command::Quit) => turn.quit = true,
            None => {}
        }
        // The motion first: the robot should move as soon as it can; the memory can wait.
        if let Some(name) = &r.motion {
            self.perform(turn, name, &r);
        }
        if command {
            // What the command did, or why it could not; a refused SHOW STATE said why above.
            let refused = matches!(r.command, Some(Command::ShowState)) && self.log.is_some();
            if !refused {
                turn.notes.extend(r.fired.iter().cloned());
            }
        } else {
            self.remember(text, &r, &mut turn.notes);
        }
        if self.show_state && !turn.quit {
            turn.state_line = Some(self.state_line(&r));
        }
        turn.reply = r.reply.clone().filter(|s| !s.is_empty());
        turn.response = Some(r);
    }

    /// Writes the turn to the person memory (starting the interaction on its first turn).
    fn remember(&mut self, text: Option<&str>, r: &Response, notes: &mut Vec<String>) {
        let Some(memory) = &mut self.memory else {
            return;
        };
        let mut errors = Vec::new();
        if self.interaction.is_none() && self.mind.interacting() {
            match memory.begin(&self.person.name, &r.state) {
                Ok(id) => self.interaction = Some(id),
                Err(e) => errors.push(e),
            }
        }
        if let Some(id) = self.interaction {
            let chain = r
                .motion
                .as_ref()
                .map(|_| chain_text(&r.chain, " | ", self.effects));
            let record = TurnRecord {
                input: text,
                reply: r.reply.as_deref(),
                keywords: r.keywords.clone(),
                region: &r.region,
                bpm: r.bpm,
                motion: r.motion.as_deref(),
                chain: chain.as_deref(),
            };
            if let Err(e) = memory.record_turn(id, &record, &r.state) {
                errors.push(e);
            }
            if r.ended {
                errors.extend(self.close_interaction().err());
            }
        }
        notes.extend(errors.into_iter().map(|e| format!("person memory: {e}")));
    }

    /// Ends the interaction under way in the memory, keeping the dialogue's predicates.
    fn close_interaction(&mut self) -> Result<(), adverb_cognition::MemoryError> {
        let (Some(memory), Some(id)) = (&mut self.memory, self.interaction.take()) else {
            return Ok(());
        };
        memory.end(id, self.mind.state())?;
        let about_the_person = self
            .dialogue
            .predicates
            .iter()
            .filter(|(k, _)| !MOOD_PREDICATES.contains(&k.as_str()));
        for (k, v) in about_the_person {
            memory.set_predicate(&self.person.name, k, v)?;
        }
        Ok(())
    }

    /// Runs motion `name` through the response's chain and cues it.
    fn perform(&mut self, turn: &mut Turn, name: &str, r: &Response) {
        let mut motion = match self.robot.basic_motion(name) {
            Ok(m) => m,
            Err(e) => {
                turn.notes.push(format!("motion not played: {e}"));
                return;
            }
        };
        let chain = match build_chain(&r.chain, &self.mind.rules().path, self.effects) {
            Ok(c) => c,
            Err(e) => {
                turn.notes.push(format!("motion not played: {e}"));
                return;
            }
        };
        chain.widen_postures(&mut motion, &self.robot);
        let from = r.blend.as_ref().map(|b| (b, motion.clone()));
        let mut run = chain.run(self.effects, motion, Some(&self.robot));
        for f in &run.failures {
            turn.notes.push(format!("{f}; stage skipped"));
        }
        if let Some((blend, motion)) = from {
            match blended(&run.motion, motion, blend, self) {
                Ok(m) => run.motion = m,
                Err(e) => turn.notes.push(format!("not blended: {e}")),
            }
        }
        // What this motion is, for the recorded file and the figure.
        let label = format!(
            "turn {}: {} · {name} · {}",
            self.turns,
            self.mind.state_text(&r.state, " · "),
            chain_text(&r.chain, " | ", self.effects)
        );
        if let Some(dir) = &self.record {
            if run.clamped.total() > 0 {
                turn.notes.push(format!("{name}: {}", run.clamped));
            }
            let path = dir.join(record_file(self.turns, &r.state.mood.emotion, name));
            let text = format!(
                "# {label}\n{}",
                adverb_motion::formats::csv::write(&run.motion)
            );
            if let Err(e) = std::fs::write(&path, text) {
                turn.notes.push(format!("{}: {e}", path.display()));
            }
        }
        self.next_cue += 1;
        let id = self.next_cue;
        self.last_motion = Some((run.motion.clone(), label));
        self.performer.cue(Cue {
            id,
            motion: run.motion,
            interruptible: self.newest_wins || r.flow == Flow::Free,
            speed: None,
        });
        turn.cue = Some((id, name.to_string()));
        if let Some(log) = &self.log {
            if let Some(t) = self.trial.take()
                && let Err(e) = log.append(&t)
            {
                turn.notes.push(format!("experiment log: {e}"));
            }
            self.trial = Some(Trial {
                time_s: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0.0, |d| d.as_secs_f64()),
                person: self.person.name.clone(),
                turn: self.turns,
                emotion: r.state.mood.emotion.clone(),
                intensity: r.state.mood.intensity,
                region: r.region.clone(),
                physical: r.state.physical.clone(),
                motion: name.into(),
                chain: chain_text(&r.chain, " | ", self.effects),
                guess: None,
            });
        }
    }

    /// The rules' emotions, for messages.
    fn emotion_names(&self) -> Vec<String> {
        self.mind
            .rules()
            .emotions
            .iter()
            .map(|e| e.name.clone())
            .collect()
    }

    /// Records the observer's guess for the last motion shown.
    fn take_guess(&mut self, word: &str, turn: &mut Turn) {
        let word = word.to_lowercase();
        let rules = self.mind.rules();
        let emotion = rules
            .emotions
            .iter()
            .find(|e| e.name == word || e.regions.contains(&word))
            .map(|e| e.name.clone())
            .or_else(|| (word == rules.calm_name).then(|| word.clone()));
        let Some(emotion) = emotion else {
            turn.notes.push(format!(
                "`{word}` is no emotion of the rules (guess one of: {}, or a region name)",
                self.emotion_names().join(", ")
            ));
            return;
        };
        match &mut self.trial {
            None => turn.notes.push("no motion to guess yet".into()),
            Some(t) => {
                if t.guess.is_some() {
                    turn.notes.push("guess changed".into());
                }
                t.guess = Some(emotion.clone());
                turn.notes.push(format!("guess recorded: {emotion}"));
            }
        }
    }

    fn state_line(&self, r: &Response) -> StateLine {
        let motion = match &r.motion {
            Some(name) => format!("{name} ({} flow)", r.flow),
            None => "no motion".into(),
        };
        StateLine {
            state: format!("{} · {motion}", self.mind.state_text(&r.state, " · ")),
            chain: match r.motion {
                Some(_) => r.chain.iter().map(|s| s.args(self.effects)).collect(),
                None => Vec::new(),
            },
        }
    }

    /// Ends the session: the last trial is logged, the interaction closed in the memory (with the
    /// dialogue's predicates), the robot sent home, and, with `record`, a figure of the last
    /// motion drawn. Returns the notes and the simulator's summary.
    pub fn close(mut self) -> (Vec<String>, Option<String>) {
        let mut notes = Vec::new();
        if let (Some(log), Some(t)) = (&self.log, self.trial.take())
            && let Err(e) = log.append(&t)
        {
            notes.push(format!("experiment log: {e}"));
        }
        if let Err(e) = self.close_interaction() {
            notes.push(format!("person memory: {e}"));
        }
        if let (Some(dir), Some((m, label))) = (&self.record, &self.last_motion) {
            let path = dir.join("last-motion.svg");
            let frames = adverb_motion::figure::spread(m.frames(), 6);
            match adverb_motion::figure::figure(m, &self.robot, &frames, label, &path) {
                Ok(()) => notes.push(format!("wrote {}", path.display())),
                Err(e) => notes.push(e.to_string()),
            }
        }
        let (events, summary) = self.performer.finish(4);
        notes.extend(events.iter().filter_map(describe));
        (notes, summary)
    }
}

/// `motion` through `blend`'s old chain, cross-faded into `new` (its result through the new
/// chain); a failing old stage is skipped, as in the new chain.
fn blended(
    new: &Motion,
    motion: Motion,
    blend: &adverb_cognition::Blend,
    chat: &Chat,
) -> Result<Motion, adverb_motion::config::ConfigError> {
    let chain = build_chain(&blend.from, &chat.mind.rules().path, chat.effects)?;
    let old = chain.run(chat.effects, motion, Some(&chat.robot));
    Ok(adverb_motion::blend::cross_fade(
        &old.motion,
        new,
        blend.seconds,
    ))
}

/// What one turn of words and rules gave ([`take_turn`]).
pub struct TakenTurn {
    /// The rules' response (its `reply` the chatbot's).
    pub response: Response,
    /// The mood predicates the chatbot saw (none for a reserved command).
    pub mood: Vec<(&'static str, String)>,
    /// The chatbot's warnings of the turn.
    pub warnings: Vec<String>,
}

/// One input as a conversation takes it: unless its sentence is a reserved command, the
/// chatbot (`words`) is told the mood and answers; then the rules act on the sentence and that
/// reply (without `words`, on `input.reply` as given).
pub fn take_turn(
    mind: &mut Mind,
    words: Option<(&mut Bot, &mut Session)>,
    mut input: Input,
) -> TakenTurn {
    let sentence = input.sentence.clone().unwrap_or_default();
    let (mut mood, mut warnings) = (Vec::new(), Vec::new());
    if let Some((bot, session)) = words
        && !mind.rules().commands.matches(&sentence)
    {
        mood = tell_the_mood(mind, session);
        input.reply = Some(bot.respond(session, &sentence));
        warnings = bot.warnings.drain(..).collect();
    }
    TakenTurn {
        response: mind.turn(&input),
        mood,
        warnings,
    }
}

/// Sets the [`MOOD_PREDICATES`] of a dialogue `session` to `mind`'s state, as a conversation
/// does before each reply (and `adverb explain`, to show the same words); returns them.
pub fn tell_the_mood(mind: &Mind, session: &mut Session) -> Vec<(&'static str, String)> {
    let state = mind.state();
    let mood = vec![
        ("emotion", state.mood.emotion.clone()),
        ("intensity", format!("{}", state.mood.intensity)),
        ("region", mind.region(&state.mood)),
        ("physical", state.physical.clone()),
    ];
    for (name, value) in &mood {
        session.predicates.insert(name.to_string(), value.clone());
    }
    mood
}

/// A chain as its `--effect` stages joined by `sep` (each pastes back: [`StagePlan::args`]).
pub fn chain_text(chain: &[StagePlan], sep: &str, effects: &Effects) -> String {
    chain
        .iter()
        .map(|s| s.args(effects))
        .collect::<Vec<_>>()
        .join(sep)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_state_line_fits_the_terminal_between_stages() {
        let line = StateLine {
            state: "anger 0.5 (anger) · neutral · 100 bpm · push-ups (free flow)".into(),
            chain: vec![
                "kb-interp keep_duration=true steps=3 tension=0".into(),
                "resample rate=1.2".into(),
                "multires gains=1,1.1,1.1".into(),
            ],
        };
        let one = "  [anger 0.5 (anger) · neutral · 100 bpm · push-ups (free flow) · kb-interp \
                   keep_duration=true steps=3 tension=0 → resample rate=1.2 → multires gains=1,1.1,1.1]";
        assert_eq!(line.fit("  ", 200), [one]);
        assert_eq!(
            line.fit("  ", 80),
            [
                "  [anger 0.5 (anger) · neutral · 100 bpm · push-ups (free flow)]",
                "    chain: kb-interp keep_duration=true steps=3 tension=0 → resample rate=1.2",
                "           → multires gains=1,1.1,1.1",
            ]
        );
        for l in line.fit("  ", 80) {
            assert!(l.chars().count() <= 80, "{l}");
        }
    }

    #[test]
    fn a_recorded_motion_is_named_by_its_file_stem() {
        assert_eq!(record_file(5, "joy", "greet"), "turn-005-joy-greet.csv");
        assert_eq!(
            record_file(12, "anger", "my/motions/walk.csv"),
            "turn-012-anger-walk.csv"
        );
    }
}
