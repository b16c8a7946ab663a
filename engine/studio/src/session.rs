//! The studio's one session: the motion on the bench, its chain, the conversation, the rules,
//! the golden cases and the robot. It lives on one thread and every browser tab talks to it
//! through [`Request`]s, so all tabs see one consistent state: each change is applied here and
//! its result sent to every tab.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use serde_json::{Value as Json, json};
use tokio::sync::mpsc::UnboundedSender;

use adverb_chat::{Chat, chain_text, describe};
use adverb_cognition::{Rules, build_chain};
use adverb_core::chain::Chain;
use adverb_core::effects::Effects;
use adverb_core::spec::{ParamType, Role};
use adverb_core::{Value, golden};
use adverb_motion::config::pseudo_path;
use adverb_motion::figure::slots_at;
use adverb_motion::formats::{self, Format, Loaded};
use adverb_motion::robot::RobotProfile;
use adverb_motion::{Motion, bundled};
use adverb_robot::performer::{Cue, Event};
use adverb_robot::player::Frames;

use crate::protocol::{
    BodyInfo, CatalogEntry, ChatLine, ClientMessage, EditStage, EmotionInfo, FormatInfo,
    GoldenChannel, Hello, JointInfo, Layout, LimbInfo, Mood, PlayStatus, RulesError, RunResult,
    ServerMessage, StageError, TurnPoint,
};
use crate::wire;

/// A message for one tab: JSON text, or a binary frame of [`wire::frame`].
#[derive(Debug, Clone)]
pub enum Out {
    Text(String),
    Binary(Vec<u8>),
}

/// What the web side hands the session.
pub enum Request {
    /// A tab connected; this is where its messages go.
    Open(u64, UnboundedSender<Out>),
    /// A tab's message, or why it could not be read.
    Message(u64, Result<ClientMessage, String>),
    /// A tab's WebSocket closed.
    Close(u64),
}

/// The folders and files the session may read and write; nothing the page sends names a path.
#[derive(Debug, Clone, Default)]
pub struct Folders {
    /// Motion files offered beside the bundled ones (searched recursively).
    pub motions: Option<PathBuf>,
    /// The rules file edits are saved to (none: the bundled rules, edited in memory only).
    pub rules: Option<PathBuf>,
    /// Golden cases (folders with a `chain.toml`).
    pub golden: Option<PathBuf>,
}

/// Where a motion of the list comes from.
#[derive(Debug, Clone)]
enum Source {
    Bundled(&'static str),
    File(PathBuf, Format),
    Upload(Loaded),
}

#[derive(Debug, Clone)]
struct Entry {
    name: String,
    /// Where it is from, for the list: `bundled`, the file's path under the folder, `upload`.
    origin: String,
    source: Source,
}

/// One open tab: where its messages go, where its timeline cursor is, and whether it has
/// taken the last result.
struct Tab {
    tx: UnboundedSender<Out>,
    /// The cursor's time, seconds: its figure is posed there.
    t: f64,
    /// The last result sent to it that it has not said it took (seq, when sent).
    unacked: Option<(u64, Instant)>,
    /// The channels it plots: its results carry only these (all until it says).
    channels: Option<Vec<String>>,
    /// The last input number it sent (its latency marks pair up by it).
    input_seq: u64,
    /// What the bands it was last sent were computed from ([`Session::bands_key`]).
    bands: Option<String>,
}

/// How long a result waits for the tab that asked for it to take the one before: a tab that
/// stopped answering must not stall the others.
const ACK_WAIT: Duration = Duration::from_millis(500);

/// Says the robot's replies aloud (the `--speak` backend), if the studio was asked to.
pub type Speak<'e> = Box<dyn FnMut(&str) + 'e>;

/// The session.
pub struct Session<'e> {
    effects: &'e Effects,
    robot: RobotProfile,
    chat: Chat<'e>,
    folders: Folders,
    /// The rules text shown in the editor, and the last load error (line, message).
    rules_text: String,
    rules_error: Option<(Option<usize>, String)>,
    speak: Option<Speak<'e>>,
    tabs: BTreeMap<u64, Tab>,
    entries: Vec<Entry>,
    /// The motion on the bench: its list name and what was read.
    current: Option<(String, Loaded)>,
    chain: Vec<EditStage>,
    selected: Option<usize>,
    /// The last result, for export and play.
    result: Option<Motion>,
    run_seq: u64,
    /// The tab whose edit caused the next run (it keeps its controls as they are).
    edited_by: Option<u64>,
    dirty: bool,
    /// The play on the robot under way (or last), for the page's counters.
    playing: PlayStatus,
    next_cue: u64,
    turns: Vec<TurnPoint>,
    chat_log: Vec<ChatLine>,
}

/// Cue ids of the studio's own plays start here, apart from the conversation's.
const STUDIO_CUES: u64 = 1 << 32;

impl<'e> Session<'e> {
    /// A session over `chat` (which owns the performer) with `rules_text` in the rules editor.
    pub fn new(
        effects: &'e Effects,
        robot: RobotProfile,
        chat: Chat<'e>,
        folders: Folders,
        rules_text: String,
        speak: Option<Speak<'e>>,
    ) -> Session<'e> {
        let mut session = Session {
            effects,
            robot,
            chat,
            folders,
            rules_text,
            rules_error: None,
            speak,
            tabs: BTreeMap::new(),
            entries: Vec::new(),
            current: None,
            chain: Vec::new(),
            selected: None,
            result: None,
            run_seq: 0,
            edited_by: None,
            dirty: false,
            playing: PlayStatus::default(),
            next_cue: STUDIO_CUES,
            turns: Vec::new(),
            chat_log: Vec::new(),
        };
        session.scan_motions();
        if let Some(first) = session.entries.first().map(|e| e.name.clone()) {
            // Nothing is open yet, so there is no one to tell of an error.
            let _ = session.open_motion(&first);
        }
        session
    }

    /// Serves requests until `stop` is set or the web side ends.
    pub fn run(&mut self, requests: &Receiver<Request>, stop: &AtomicBool) {
        while !stop.load(Ordering::Relaxed) {
            match requests.recv_timeout(Duration::from_millis(15)) {
                Ok(r) => {
                    self.handle(r);
                    // Everything already waiting is applied before the chain runs once: a
                    // slider dragged faster than the chain runs costs one run, not a queue.
                    while let Ok(r) = requests.try_recv() {
                        self.handle(r);
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            // A new result waits until the tab that edited has taken the last one: a slider
            // dragged faster than results travel and draw is answered with its latest value,
            // not with a queue of stale ones.
            if self.dirty && !self.waiting_for_tab() {
                self.dirty = false;
                self.rerun();
            }
            self.poll_robot();
        }
    }

    /// Ends the session: the robot goes home, the conversation is saved.
    pub fn close(self) -> (Vec<String>, Option<String>) {
        self.chat.close()
    }

    fn handle(&mut self, request: Request) {
        match request {
            Request::Open(tab, tx) => {
                self.tabs.insert(
                    tab,
                    Tab {
                        tx,
                        t: 0.0,
                        unacked: None,
                        channels: None,
                        input_seq: 0,
                        bands: None,
                    },
                );
                self.welcome(tab);
            }
            Request::Close(tab) => {
                self.tabs.remove(&tab);
                if self.tabs.is_empty() && self.chat.performer().busy() {
                    // No one is watching: the robot stops where it is and holds that pose.
                    self.chat.performer().stop();
                    self.playing.note = "stopped: the last page closed (pose held)".into();
                }
            }
            Request::Message(tab, message) => {
                if let Err(message) = message.and_then(|m| self.message(tab, m)) {
                    self.send_to(tab, &ServerMessage::Error { message });
                }
            }
        }
    }

    /// One handler per message.
    fn message(&mut self, tab: u64, message: ClientMessage) -> Result<(), String> {
        use ClientMessage as M;
        match message {
            M::Open { name } => self.open_motion(&name),
            M::Upload { name, text, format } => self.upload(&name, &text, format.as_deref()),
            M::Add { effect, at } => self.add_stage(&effect, at),
            M::Remove { stage } => self.remove_stage(stage),
            M::Move { stage, to } => self.move_stage(stage, to),
            M::Bypass { stage, bypass } => self.bypass_stage(stage, bypass),
            M::Set {
                stage,
                param,
                value,
                seq,
            } => self.set_param(tab, stage, param, value, seq),
            M::Reset { stage } => self.reset_stage(stage),
            M::Select { stage } => {
                self.selected = stage;
                self.chain_changed(Some(tab));
                Ok(())
            }
            M::LoadChain { text } => self.load_chain(&text),
            M::SaveChain => {
                let text = self.chain_toml()?;
                let name = "chain.toml".into();
                self.send_to(tab, &ServerMessage::Download { name, text });
                Ok(())
            }
            M::Export { format } => {
                let (name, text) = self.export(&format)?;
                self.send_to(tab, &ServerMessage::Download { name, text });
                Ok(())
            }
            M::Bands { stage, channel } => self.send_bands(tab, stage, &channel),
            M::Pose { t } => {
                if let Some(tab) = self.tabs.get_mut(&tab) {
                    tab.t = t.max(0.0);
                }
                self.send_pose(tab);
                Ok(())
            }
            M::Channels { names } => {
                if let Some(tab) = self.tabs.get_mut(&tab) {
                    tab.channels = Some(names);
                }
                self.dirty = true;
                Ok(())
            }
            M::Ack { seq } => {
                if let Some(tab) = self.tabs.get_mut(&tab)
                    && tab.unacked.is_some_and(|(s, _)| Some(s) == seq)
                {
                    tab.unacked = None;
                }
                Ok(())
            }
            M::Play => self.play(),
            M::Stop => {
                self.chat.performer().stop();
                self.playing.note = "stopped (pose held)".into();
                self.send_playing();
                Ok(())
            }
            M::Home => {
                self.chat.performer().home(4);
                self.playing.note = "going home".into();
                self.send_playing();
                Ok(())
            }
            M::Say { text } => {
                self.say(&text);
                Ok(())
            }
            M::RulesApply { text } => {
                self.apply_rules(text, true);
                Ok(())
            }
            M::RulesReload => self.reload_rules(),
            M::Golden { case } => self.golden(case.as_deref()),
        }
    }

    fn add_stage(&mut self, effect: &str, at: Option<usize>) -> Result<(), String> {
        let stage = self.fresh_stage(effect)?;
        let at = at.unwrap_or(self.chain.len()).min(self.chain.len());
        self.chain.insert(at, stage);
        self.selected = Some(at);
        self.chain_changed(None);
        Ok(())
    }

    fn remove_stage(&mut self, stage: usize) -> Result<(), String> {
        let i = self.stage_index(stage)?;
        self.chain.remove(i);
        self.selected = None;
        self.chain_changed(None);
        Ok(())
    }

    fn move_stage(&mut self, stage: usize, to: usize) -> Result<(), String> {
        let from = self.stage_index(stage)?;
        let to = to.min(self.chain.len() - 1);
        let moved = self.chain.remove(from);
        self.chain.insert(to, moved);
        self.selected = Some(to);
        self.chain_changed(None);
        Ok(())
    }

    fn bypass_stage(&mut self, stage: usize, bypass: Option<bool>) -> Result<(), String> {
        let i = self.stage_index(stage)?;
        self.chain[i].bypass = bypass.unwrap_or(!self.chain[i].bypass);
        self.chain_changed(None);
        Ok(())
    }

    fn set_param(
        &mut self,
        tab: u64,
        stage: usize,
        param: String,
        value: Json,
        seq: Option<u64>,
    ) -> Result<(), String> {
        let i = self.stage_index(stage)?;
        let spec = self
            .effects
            .spec(&self.chain[i].effect)
            .ok_or("no such effect")?;
        let p = spec
            .param(&param)
            .ok_or_else(|| format!("`{}` has no parameter `{param}`", spec.id))?;
        let value = match value {
            Json::Null => wire::to_json(&p.kind, &p.default),
            v => v,
        };
        self.chain[i].params.insert(param, value);
        // The page numbers its inputs; the result says up to which one it answers.
        if let (Some(seq), Some(t)) = (seq, self.tabs.get_mut(&tab)) {
            t.input_seq = t.input_seq.max(seq);
        }
        // The tab that moved the control keeps it as it is; the others follow.
        self.chain_changed(Some(tab));
        Ok(())
    }

    fn reset_stage(&mut self, stage: usize) -> Result<(), String> {
        let i = self.stage_index(stage)?;
        let fresh = self.fresh_stage(&self.chain[i].effect.clone())?;
        self.chain[i].params = fresh.params;
        self.chain_changed(None);
        Ok(())
    }

    fn load_chain(&mut self, text: &str) -> Result<(), String> {
        let chain = Chain::parse(text, &pseudo_path("chain file"), self.effects)
            .map_err(|e| e.to_string())?;
        self.chain = chain
            .stages
            .iter()
            .map(|s| self.edit_stage(&s.effect, s.params.iter()))
            .collect();
        self.selected = None;
        self.chain_changed(None);
        Ok(())
    }

    /// The bands of `stage` for `channel`, unless this tab has them already: the page asks
    /// after every result, and while the stage's own gains (or a later stage) are dragged,
    /// its input and so its bands stay as they were.
    fn send_bands(&mut self, tab: u64, stage: usize, channel: &str) -> Result<(), String> {
        let key = self.bands_key(stage, channel);
        if self
            .tabs
            .get(&tab)
            .is_none_or(|t| t.bands.as_ref() != Some(&key))
        {
            let frame = self.bands(stage, channel)?;
            self.send_binary(Some(tab), frame);
            if let Some(t) = self.tabs.get_mut(&tab) {
                t.bands = Some(key);
            }
        }
        Ok(())
    }

    fn reload_rules(&mut self) -> Result<(), String> {
        let Some(path) = self.folders.rules.clone() else {
            return Err(
                "the bundled rules have no file to reload: start the studio with --rules FILE"
                    .into(),
            );
        };
        let text =
            adverb_limits::read_text(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        self.apply_rules(text, false);
        Ok(())
    }

    fn stage_index(&self, i: usize) -> Result<usize, String> {
        if i < self.chain.len() {
            Ok(i)
        } else {
            Err(format!("no stage {i} (the chain has {})", self.chain.len()))
        }
    }

    // ----- sending -----

    fn send_to(&self, tab: u64, message: &ServerMessage) {
        if let Some(t) = self.tabs.get(&tab) {
            let _ = t.tx.send(Out::Text(message.to_text()));
        }
    }

    fn send_all(&self, message: &ServerMessage) {
        let text = message.to_text();
        for t in self.tabs.values() {
            let _ = t.tx.send(Out::Text(text.clone()));
        }
    }

    fn send_binary(&self, tab: Option<u64>, frame: Vec<u8>) {
        match tab {
            Some(tab) => {
                if let Some(t) = self.tabs.get(&tab) {
                    let _ = t.tx.send(Out::Binary(frame));
                }
            }
            None => {
                for t in self.tabs.values() {
                    let _ = t.tx.send(Out::Binary(frame.clone()));
                }
            }
        }
    }

    /// Has the tab whose edit waits not yet taken the last result off its socket (and not for
    /// too long)? One result in flight keeps a fast drag from queueing results behind a busy
    /// page. Only that tab is waited for: a tab in the background draws nothing and must not
    /// slow the one being used.
    fn waiting_for_tab(&self) -> bool {
        self.edited_by
            .and_then(|id| self.tabs.get(&id))
            .is_some_and(|t| t.unacked.is_some_and(|(_, sent)| sent.elapsed() < ACK_WAIT))
    }

    /// Everything a new tab needs, then the bench's motion and result.
    fn welcome(&mut self, tab: u64) {
        let robot = &self.robot;
        let hello = Hello {
            you: tab,
            robot: robot.name.clone(),
            port: self.chat.performer().port().to_string(),
            effects: self
                .effects
                .plugins()
                .iter()
                .map(|p| wire::effect_info(p.spec()))
                .collect(),
            joints: robot
                .joints
                .iter()
                .map(|j| JointInfo {
                    name: j.name.clone(),
                    min: j.min,
                    max: j.max,
                    home: robot.home[j.slot],
                })
                .collect(),
            body: robot.kinematics.as_ref().map(|b| BodyInfo {
                head_radius: b.head_radius,
                torso: b.torso.clone(),
                limbs: b
                    .limbs
                    .iter()
                    .map(|l| LimbInfo {
                        name: l.name.clone(),
                        points: 1 + l.links.len() + usize::from(l.tip.is_some()),
                    })
                    .collect(),
            }),
            postures: bundled::POSTURES
                .iter()
                .map(|(f, _)| f.trim_end_matches(".csv").to_string())
                .collect(),
            formats: Format::ALL
                .iter()
                .map(|f| FormatInfo {
                    name: f.name().into(),
                    summary: f.summary().into(),
                })
                .collect(),
            param_types: ParamType::ALL.iter().map(|t| t.name().into()).collect(),
        };
        self.send_to(tab, &ServerMessage::Hello(hello));
        self.send_to(tab, &self.catalog());
        self.send_to(tab, &self.rules_message(None));
        self.send_to(tab, &self.mood(None));
        self.send_to(tab, &self.golden_list());
        if let Some(frame) = self.motion_frame() {
            self.send_binary(Some(tab), frame);
        }
        self.send_to(tab, &self.chain_message(None));
        self.dirty = true;
    }

    // ----- motions -----

    fn scan_motions(&mut self) {
        let mut entries: Vec<Entry> = bundled::MOTIONS
            .iter()
            .map(|(file, _)| Entry {
                name: file.trim_end_matches(".csv").to_string(),
                origin: "bundled".into(),
                source: Source::Bundled(file),
            })
            .collect();
        if let Some(dir) = &self.folders.motions
            && let Ok((_, files)) = adverb_limits::walk(dir)
        {
            for file in files {
                let Some(format) = Format::from_path(&file) else {
                    continue;
                };
                let rel = file
                    .strip_prefix(dir)
                    .unwrap_or(&file)
                    .display()
                    .to_string();
                // The bundled motions are the folder's own top-level CSVs: listed once.
                if bundled::MOTIONS.iter().any(|(f, _)| *f == rel) {
                    continue;
                }
                // A profile or posture folder holds no motions to edit.
                if rel.starts_with("robots/") || rel.starts_with("postures/") {
                    continue;
                }
                entries.push(Entry {
                    name: rel.clone(),
                    origin: dir.join(&rel).display().to_string(),
                    source: Source::File(file, format),
                });
            }
        }
        let uploads = self
            .entries
            .iter()
            .filter(|e| matches!(e.source, Source::Upload(_)))
            .cloned();
        entries.extend(uploads);
        self.entries = entries;
    }

    fn catalog(&self) -> ServerMessage {
        ServerMessage::Catalog {
            motions: self
                .entries
                .iter()
                .map(|e| CatalogEntry {
                    name: e.name.clone(),
                    origin: e.origin.clone(),
                })
                .collect(),
            current: self.current.as_ref().map(|(n, _)| n.clone()),
        }
    }

    fn open_motion(&mut self, name: &str) -> Result<(), String> {
        let entry = self
            .entries
            .iter()
            .find(|e| e.name == name)
            .ok_or_else(|| format!("no motion `{name}` in the list"))?;
        let loaded = match &entry.source {
            Source::Bundled(file) => {
                let text = bundled::MOTIONS
                    .iter()
                    .find(|(f, _)| f == file)
                    .map(|(_, t)| *t)
                    .unwrap_or_default();
                formats::parse(
                    text,
                    &Path::new("motions").join(file),
                    Format::Csv,
                    &self.robot,
                )
            }
            Source::File(path, format) => formats::read(path, *format, &self.robot),
            Source::Upload(loaded) => Ok(loaded.clone()),
        }
        .map_err(|e| e.to_string())?;
        self.current = Some((name.to_string(), loaded));
        self.motion_changed();
        Ok(())
    }

    /// An uploaded file, read by the same readers as `adverb apply`'s input. `format` is the
    /// page's choice; by default the extension says, and a `.csv` that is not adverb CSV is
    /// tried as Heart-to-Heart.
    fn upload(&mut self, name: &str, text: &str, format: Option<&str>) -> Result<(), String> {
        let path = PathBuf::from(
            Path::new(name)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "upload".into()),
        );
        let chosen = format
            .filter(|f| *f != "auto")
            .map(|f| {
                Format::ALL
                    .iter()
                    .copied()
                    .find(|x| x.name() == f)
                    .ok_or_else(|| format!("unknown format `{f}`"))
            })
            .transpose()?;
        let loaded = match chosen.or_else(|| Format::from_path(&path)) {
            Some(Format::Csv) if chosen.is_none() => {
                formats::parse(text, &path, Format::Csv, &self.robot).or_else(|csv_error| {
                    formats::parse(text, &path, Format::H2h, &self.robot).map_err(|_| csv_error)
                })
            }
            Some(f) => formats::parse(text, &path, f, &self.robot),
            None => {
                return Err(format!(
                    "{}: say its format (csv, h2h, scr, bvh): the extension does not",
                    path.display()
                ));
            }
        };
        let loaded = match loaded {
            Ok(l) => l,
            Err(e) => {
                self.send_all(&ServerMessage::UploadError {
                    file: path.display().to_string(),
                    line: e.line,
                    message: e.to_string(),
                });
                return Ok(());
            }
        };
        self.put_on_bench(path.display().to_string(), "upload", loaded);
        Ok(())
    }

    /// A motion read here (an upload, the conversation's) joins the list, replacing one of
    /// its name, and goes on the bench.
    fn put_on_bench(&mut self, name: String, origin: &str, loaded: Loaded) {
        self.entries.retain(|e| e.name != name);
        self.entries.push(Entry {
            name: name.clone(),
            origin: origin.into(),
            source: Source::Upload(loaded.clone()),
        });
        self.current = Some((name, loaded));
        self.motion_changed();
    }

    fn motion_changed(&mut self) {
        // Every tab's timeline starts again at 0 with the new motion, and its bands are of
        // the old one.
        for tab in self.tabs.values_mut() {
            tab.t = 0.0;
            tab.bands = None;
        }
        if let Some(frame) = self.motion_frame() {
            self.send_binary(None, frame);
        }
        self.send_all(&self.catalog());
        self.dirty = true;
    }

    /// The bench motion's header (name, channels, times, warnings) and its samples.
    fn motion_frame(&self) -> Option<Vec<u8>> {
        let (name, loaded) = self.current.as_ref()?;
        let m = &loaded.motion;
        let (numbers, layout) = signals(m, None);
        let header = ServerMessage::Motion {
            name: name.clone(),
            rate_hz: m.rate_hz,
            keyframes: m.durations.is_some(),
            bvh: loaded.skeleton.is_some(),
            warnings: loaded.warnings.clone(),
            layout,
        };
        Some(wire::frame(&header, &numbers))
    }

    /// The figure at time `t` of `motion`: each limb's points in the body frame, millimetres,
    /// planted on the stance foot as `adverb figure` draws it. Empty without kinematics.
    fn pose_points(&self, motion: &Motion, t: f64) -> Vec<f32> {
        let Some(body) = &self.robot.kinematics else {
            return Vec::new();
        };
        if motion.frames() == 0 {
            return Vec::new();
        }
        let starts = motion.start_times();
        let frame = starts.partition_point(|&s| s <= t).saturating_sub(1);
        let slot_of = |n: &str| self.robot.joint(n).map(|j| j.slot);
        let slots = slots_at(motion, &self.robot, frame);
        let (Ok(home), Ok(pose)) = (
            body.pose(&self.robot.home, &self.robot.home, slot_of),
            body.pose(&slots, &self.robot.home, slot_of),
        ) else {
            return Vec::new();
        };
        body.planted(&pose, &home)
            .iter()
            .flat_map(|limb| &limb.points)
            .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect()
    }

    /// The result's and the original's figures at the tab's cursor.
    fn poses(&self, tab: u64) -> (Vec<f32>, usize) {
        let t = self.tabs.get(&tab).map_or(0.0, |x| x.t);
        let mut points = self
            .result
            .as_ref()
            .map(|m| self.pose_points(m, t))
            .unwrap_or_default();
        let after = points.len();
        if let Some((_, loaded)) = &self.current {
            points.extend(self.pose_points(&loaded.motion, t));
        }
        (points, after)
    }

    fn send_pose(&self, tab: u64) {
        let (points, after) = self.poses(tab);
        let t = self.tabs.get(&tab).map_or(0.0, |x| x.t);
        self.send_binary(
            Some(tab),
            wire::frame(&ServerMessage::Pose { t, after }, &points),
        );
    }

    // ----- the chain -----

    /// A stage of `effect` with every parameter at its default.
    fn fresh_stage(&self, effect: &str) -> Result<EditStage, String> {
        let spec = self
            .effects
            .spec(effect)
            .ok_or_else(|| format!("no effect `{effect}` (loaded: {})", self.effects.ids()))?;
        let defaults: BTreeMap<String, Value> = spec
            .params
            .iter()
            .map(|p| (p.id.clone(), p.default.clone()))
            .collect();
        Ok(self.edit_stage(effect, defaults.iter().map(|(k, v)| (k.as_str(), v))))
    }

    fn edit_stage<'a>(
        &self,
        effect: &str,
        params: impl IntoIterator<Item = (&'a str, &'a Value)>,
    ) -> EditStage {
        let spec = self.effects.spec(effect);
        let params = params
            .into_iter()
            .filter_map(|(id, v)| {
                let p = spec?.param(id)?;
                Some((id.to_string(), wire::to_json(&p.kind, v)))
            })
            .collect();
        EditStage {
            effect: effect.into(),
            params,
            bypass: false,
        }
    }

    fn chain_changed(&mut self, by: Option<u64>) {
        self.edited_by = by;
        self.send_all(&self.chain_message(by));
        self.dirty = true;
    }

    fn chain_message(&self, by: Option<u64>) -> ServerMessage {
        ServerMessage::Chain {
            by,
            selected: self.selected,
            stages: self.chain.clone(),
        }
    }

    /// The editor's stage as a chain stage, checked against its spec.
    fn build(&self, stage: &EditStage) -> Result<adverb_core::chain::Stage, String> {
        let spec = self
            .effects
            .spec(&stage.effect)
            .ok_or_else(|| format!("effect `{}` is not loaded", stage.effect))?;
        let values = wire::values(spec, &stage.params)?;
        let chain = Chain::from_plan(
            [(stage.effect.as_str(), &values, None)],
            &pseudo_path("studio"),
            self.effects,
        )
        .map_err(|e| e.to_string())?;
        Ok(chain.stages.into_iter().next().expect("one stage"))
    }

    /// The chain as the stages that run (bypassed ones left out), each with its editor index;
    /// stages that cannot be built are errors at their index.
    fn runnable(&self, until: usize) -> (Chain, Vec<usize>, Vec<(usize, String)>) {
        let mut chain = Chain::default();
        let (mut index, mut errors) = (Vec::new(), Vec::new());
        for (i, s) in self.chain.iter().enumerate().take(until) {
            if s.bypass {
                continue;
            }
            match self.build(s) {
                Ok(stage) => {
                    chain.stages.push(stage);
                    index.push(i);
                }
                Err(e) => errors.push((i, e)),
            }
        }
        (chain, index, errors)
    }

    /// Runs the chain over the bench motion and sends the result to every tab: the signals,
    /// each stage's error, where the joint limits cut and where the velocity limit slows, the
    /// figure, and the chain's own time.
    fn rerun(&mut self) {
        let Some((_, loaded)) = &self.current else {
            return;
        };
        let started = Instant::now();
        let (chain, index, mut errors) = self.runnable(self.chain.len());
        let mut motion = loaded.motion.clone();
        for (k, &i) in index.iter().enumerate() {
            if let Err(e) = chain.run_stage(k, self.effects, &mut motion, Some(&self.robot)) {
                errors.push((i, e.to_string()));
            }
        }
        let unclamped = motion.clone();
        let report = self.robot.clamp(&mut motion);
        let chain_ms = started.elapsed().as_secs_f64() * 1e3;
        let mut clamps = BTreeMap::new();
        for (before, after) in unclamped.channels.iter().zip(&motion.channels) {
            let cut: Vec<usize> = (0..after.samples.len())
                .filter(|&i| before.samples[i] != after.samples[i])
                .collect();
            if !cut.is_empty() {
                clamps.insert(after.name.clone(), cut);
            }
        }
        // Where the player will slow the motion to the velocity limit, starting from home.
        let (slowed, play_error) = match Frames::new(
            &motion,
            &self.robot,
            Some(&self.robot.home_positions()),
            None,
            None,
        ) {
            Ok(frames) => (
                (0..motion.frames())
                    .filter(|&i| frames.durations[i] > motion.frame_s(i) + 1e-9)
                    .collect::<Vec<_>>(),
                None,
            ),
            Err(e) => (Vec::new(), Some(e.to_string())),
        };
        let server_ms = started.elapsed().as_secs_f64() * 1e3;
        errors.sort();
        self.run_seq += 1;
        let header = RunResult {
            seq: self.run_seq,
            by: self.edited_by.take(),
            rate_hz: motion.rate_hz,
            frames: motion.frames(),
            errors: errors
                .into_iter()
                .map(|(stage, message)| StageError { stage, message })
                .collect(),
            clamps,
            clamped: (report.total() > 0).then(|| report.to_string()),
            slowed,
            play_error,
            chain_ms,
            server_ms,
            after: 0,
            input_seq: 0,
            layout: Layout {
                channels: Vec::new(),
                frames: 0,
                duration_s: 0.0,
            },
        };
        self.result = Some(motion);
        // Each tab gets the channels it plots and its own figure: the poses at its cursor.
        let ids: Vec<u64> = self.tabs.keys().copied().collect();
        for id in ids {
            let picked = self.tabs.get(&id).and_then(|t| t.channels.clone());
            let Some(motion) = &self.result else { return };
            let (mut numbers, layout) = signals(motion, picked.as_deref());
            let (points, after) = self.poses(id);
            let header = RunResult {
                after,
                input_seq: self.tabs.get(&id).map_or(0, |t| t.input_seq),
                layout,
                ..header.clone()
            };
            numbers.extend(points);
            let header = ServerMessage::Result(Box::new(header));
            self.send_binary(Some(id), wire::frame(&header, &numbers));
            if let Some(tab) = self.tabs.get_mut(&id) {
                tab.unacked = Some((self.run_seq, Instant::now()));
            }
        }
    }

    /// The id of `effect`'s band gains, if its spec has a parameter of that role.
    fn band_gains(&self, effect: &str) -> Option<String> {
        let spec = self.effects.spec(effect)?;
        Some(spec.param_with(Role::BandGains)?.id.clone())
    }

    /// Everything the bands of stage `stage` for `channel` depend on within a motion: the
    /// stages before it, and its own parameters but the gains.
    fn bands_key(&self, stage: usize, channel: &str) -> String {
        let upstream = &self.chain[..stage.min(self.chain.len())];
        let own = self.chain.get(stage).map(|s| {
            let mut params = s.params.clone();
            if let Some(gains) = self.band_gains(&s.effect) {
                params.remove(&gains);
            }
            (&s.effect, params)
        });
        json!({"channel": channel, "stage": stage, "upstream": upstream, "own": own}).to_string()
    }

    /// The multires bands of stage `stage`'s input for one channel, from the plugin itself:
    /// with every gain 0 the stage gives the coarsest level G_fb, and with gain k alone 1 it
    /// gives G_fb + L_k, so L_k is the difference.
    fn bands(&self, stage: usize, channel: &str) -> Result<Vec<u8>, String> {
        let edit = self.chain.get(stage).ok_or("no such stage")?;
        let gains = self.band_gains(&edit.effect).ok_or_else(|| {
            format!(
                "`{}` has no bands (no parameter of role band-gains)",
                edit.effect
            )
        })?;
        let (_, loaded) = self.current.as_ref().ok_or("no motion")?;
        let (chain, _, _) = self.runnable(stage);
        let mut input = loaded.motion.clone();
        for k in 0..chain.stages.len() {
            let _ = chain.run_stage(k, self.effects, &mut input, Some(&self.robot));
        }
        let one = input
            .channels
            .iter()
            .find(|c| c.name == channel)
            .ok_or_else(|| format!("no channel `{channel}` at stage {stage}"))?;
        let single = Motion {
            channels: vec![one.clone()],
            ..input.clone()
        };
        let bands = (single.frames().max(1) as f64).log2().floor() as usize;
        let band_gains = gains;
        let run = |gains: Vec<f64>| -> Result<Vec<f32>, String> {
            let mut stage = self.build(edit)?;
            stage.params.set(&band_gains, Value::FloatList(gains));
            let mut m = single.clone();
            Chain {
                stages: vec![stage],
            }
            .run_stage(0, self.effects, &mut m, Some(&self.robot))
            .map_err(|e| e.to_string())?;
            Ok(m.channels[0].samples.clone())
        };
        let coarse = run(vec![0.0; bands])?;
        let mut numbers = coarse.clone();
        for k in 0..bands {
            let mut gains = vec![0.0; bands];
            gains[k] = 1.0;
            let with = run(gains)?;
            numbers.extend(with.iter().zip(&coarse).map(|(a, b)| a - b));
        }
        let times: Vec<f32> = single.start_times().iter().map(|&t| t as f32).collect();
        let frames = times.len();
        numbers.extend(times);
        let header = ServerMessage::Bands {
            stage,
            channel: channel.to_string(),
            bands,
            frames,
        };
        Ok(wire::frame(&header, &numbers))
    }

    /// The chain as a chain file (bypassed stages left out), as `adverb apply --chain` reads it.
    fn chain_toml(&self) -> Result<String, String> {
        #[derive(serde::Serialize)]
        struct File<'a> {
            stage: Vec<FileStage<'a>>,
        }
        #[derive(serde::Serialize)]
        struct FileStage<'a> {
            effect: &'a str,
            params: &'a serde_json::Map<String, Json>,
        }
        let file = File {
            stage: self
                .chain
                .iter()
                .filter(|s| !s.bypass)
                .map(|s| FileStage {
                    effect: &s.effect,
                    params: &s.params,
                })
                .collect(),
        };
        let text = toml::to_string(&file).map_err(|e| e.to_string())?;
        Ok(format!(
            "# Saved by adverb studio: `adverb apply --chain FILE` reads it.\n\n{text}"
        ))
    }

    fn export(&self, format: &str) -> Result<(String, String), String> {
        let motion = self.result.as_ref().ok_or("no result to export")?;
        let (name, loaded) = self.current.as_ref().ok_or("no motion")?;
        let format = Format::ALL
            .iter()
            .copied()
            .find(|f| f.name() == format)
            .ok_or_else(|| format!("unknown format `{format}`"))?;
        let stem = Path::new(name)
            .file_stem()
            .map_or_else(|| "motion".into(), |s| s.to_string_lossy().into_owned());
        let ext = match format {
            Format::H2h => "h2h.csv",
            f => f.name(),
        };
        let file = format!("{stem}-studio.{ext}");
        let path = Path::new(&file);
        let text = match format {
            Format::Csv => formats::csv::write(motion),
            Format::H2h => {
                formats::h2h::write(motion, &self.robot, path).map_err(|e| e.to_string())?
            }
            Format::Scr => {
                formats::scr::write(motion, &self.robot, formats::scr::ScrForm::Stream, path)
                    .map_err(|e| e.to_string())?
            }
            Format::Bvh => {
                let skeleton = loaded
                    .skeleton
                    .as_ref()
                    .ok_or("BVH export needs a BVH motion on the bench (its hierarchy)")?;
                formats::bvh::write(skeleton, motion, path).map_err(|e| e.to_string())?
            }
        };
        Ok((file, text))
    }

    // ----- the robot -----

    fn play(&mut self) -> Result<(), String> {
        let motion = self.result.clone().ok_or("nothing to play yet")?;
        self.next_cue += 1;
        self.playing = PlayStatus {
            id: self.next_cue,
            frames: motion.frames(),
            ..PlayStatus::default()
        };
        self.chat.performer().cue(Cue {
            id: self.next_cue,
            motion,
            interruptible: true,
            speed: None,
        });
        self.send_playing();
        Ok(())
    }

    fn poll_robot(&mut self) {
        let events = self.chat.performer().events();
        if events.is_empty() {
            return;
        }
        for e in &events {
            match e {
                Event::Started { id, frames, .. } => {
                    self.playing = PlayStatus {
                        id: *id,
                        frames: *frames,
                        ..PlayStatus::default()
                    };
                }
                Event::Sent {
                    id,
                    sent,
                    frames,
                    late,
                } => {
                    let late_ms = late.as_secs_f64() * 1e3;
                    let p = &mut self.playing;
                    if p.id != *id {
                        *p = PlayStatus {
                            id: *id,
                            ..PlayStatus::default()
                        };
                    }
                    p.sent = *sent;
                    p.frames = *frames;
                    p.late_ms = late_ms;
                    p.worst_late_ms = p.worst_late_ms.max(late_ms);
                }
                Event::Finished {
                    id,
                    sent,
                    interrupted,
                } if *id == self.playing.id => {
                    self.playing.sent = *sent;
                    self.playing.done = true;
                    if *interrupted && self.playing.note.is_empty() {
                        self.playing.note = "interrupted (pose held)".into();
                    }
                }
                _ => {}
            }
            if let Some(line) = describe(e) {
                self.playing.note = line;
            }
        }
        self.send_playing();
    }

    fn send_playing(&self) {
        let status = PlayStatus {
            studio: self.playing.id > STUDIO_CUES,
            ..self.playing.clone()
        };
        self.send_all(&ServerMessage::Play(status));
    }

    // ----- the conversation -----

    fn say(&mut self, text: &str) {
        let turn = self.chat.say(text);
        let mut line = ChatLine {
            you: text.to_string(),
            reply: turn.reply.clone(),
            notes: turn.notes.clone(),
            ..ChatLine::default()
        };
        if let Some(reply) = &turn.reply
            && let Some(speak) = &mut self.speak
        {
            speak(reply);
        }
        let mut opened = None;
        if let Some(r) = &turn.response {
            self.turns.push(TurnPoint {
                emotion: r.state.mood.emotion.clone(),
                intensity: r.state.mood.intensity,
            });
            line.fired = Some(r.fired.clone());
            line.chain_why = Some(r.chain_why.clone());
            if let Some(motion) = &r.motion {
                line.motion = Some(motion.clone());
                line.chain = Some(chain_text(&r.chain, " → "));
                opened = Some((motion.clone(), r.chain.clone()));
            }
        }
        self.chat_log.push(line.clone());
        self.send_all(&self.mood(Some(line)));
        // The chosen motion and chain open on the bench, as the robot plays them: with every
        // joint a posture stage names, as the conversation started it.
        if let Some((motion, chain)) = opened {
            match formats::basic_motion(&motion) {
                Ok(mut m) => {
                    if let Ok(built) = build_chain(&chain, &self.chat.rules().path, self.effects) {
                        built.widen_postures(&mut m, &self.robot);
                    }
                    let name = format!("chat: {motion}");
                    let loaded = Loaded {
                        motion: m,
                        skeleton: None,
                        warnings: Vec::new(),
                    };
                    self.put_on_bench(name, "conversation", loaded);
                    self.chain = chain
                        .iter()
                        .filter_map(|s| {
                            let mut stage = self.fresh_stage(&s.effect).ok()?;
                            let spec = self.effects.spec(&s.effect)?;
                            for (k, v) in &s.params {
                                let p = spec.param(k)?;
                                let v = spec.coerce(k, v).unwrap_or_else(|_| v.clone());
                                stage.params.insert(k.clone(), wire::to_json(&p.kind, &v));
                            }
                            Some(stage)
                        })
                        .collect();
                    self.selected = None;
                    self.chain_changed(None);
                }
                Err(e) => self.send_all(&ServerMessage::Error {
                    message: e.to_string(),
                }),
            }
        }
    }

    fn mood(&self, line: Option<ChatLine>) -> ServerMessage {
        let (state, region, bpm) = self.chat.state();
        let rules = self.chat.rules();
        // A new tab gets the whole conversation; a turn, only its own line.
        let log = line.is_none().then(|| self.chat_log.clone());
        ServerMessage::Mood(Box::new(Mood {
            emotion: state.mood.emotion.clone(),
            intensity: state.mood.intensity,
            region: region.to_string(),
            physical: state.physical.clone(),
            bpm,
            emotions: rules
                .wheel()
                .into_iter()
                .map(|e| EmotionInfo {
                    name: e.name.clone(),
                    regions: e.regions.clone(),
                    colour: e.colour.clone(),
                })
                .collect(),
            turns: self.turns.clone(),
            line,
            log,
        }))
    }

    // ----- rules -----

    fn rules_message(&self, saved: Option<String>) -> ServerMessage {
        ServerMessage::Rules {
            text: self.rules_text.clone(),
            path: self.folders.rules.as_ref().map(|p| p.display().to_string()),
            error: self.rules_error.as_ref().map(|(line, message)| RulesError {
                line: *line,
                message: message.clone(),
            }),
            saved,
        }
    }

    /// Checks `text` as the rules file; when it loads, the conversation takes it at once and,
    /// with `save`, it is written to the `--rules` file. When it does not, its error (with the
    /// line) is shown and the rules in use stay.
    fn apply_rules(&mut self, text: String, save: bool) {
        let path = self
            .folders
            .rules
            .clone()
            .unwrap_or_else(|| self.chat.rules().path.clone());
        let checked = Rules::parse(&text, &path).and_then(|rules| {
            rules.check_effects(self.effects)?;
            Ok(rules)
        });
        let saved = match checked {
            Err(e) => {
                self.rules_error = Some((e.line, e.to_string()));
                None
            }
            Ok(rules) => {
                self.rules_error = None;
                let warnings = rules.warnings.join("; ");
                self.chat.set_rules(rules);
                let mut said = match (&self.folders.rules, save) {
                    (Some(file), true) => match std::fs::write(file, &text) {
                        Ok(()) => format!("loaded and saved to {}", file.display()),
                        Err(e) => format!("loaded; saving {} failed: {e}", file.display()),
                    },
                    (Some(file), false) => format!("reloaded from {}", file.display()),
                    (None, _) => {
                        "loaded (bundled rules: in memory only; give --rules FILE to save)".into()
                    }
                };
                if !warnings.is_empty() {
                    said.push_str(&format!("; {warnings}"));
                }
                Some(said)
            }
        };
        self.rules_text = text;
        self.send_all(&self.rules_message(saved));
        self.send_all(&self.mood(None));
    }

    // ----- golden cases -----

    fn golden_list(&self) -> ServerMessage {
        let cases = self
            .folders
            .golden
            .as_ref()
            .and_then(|dir| golden::find_cases(dir).ok().map(|c| (dir, c)))
            .map(|(dir, cases)| {
                cases
                    .iter()
                    .map(|c| c.strip_prefix(dir).unwrap_or(c).display().to_string())
                    .collect::<Vec<_>>()
            })
            .unwrap_or_default();
        ServerMessage::GoldenList {
            dir: self
                .folders
                .golden
                .as_ref()
                .map(|d| d.display().to_string()),
            cases,
        }
    }

    /// Runs one case (or all of them) and sends each result; a mismatch carries expected and
    /// actual for the page to draw.
    fn golden(&self, case: Option<&str>) -> Result<(), String> {
        let dir = self
            .folders
            .golden
            .as_ref()
            .ok_or("no golden folder (start the studio with --golden DIR)")?;
        let cases = golden::find_cases(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for path in cases {
            let name = path
                .strip_prefix(dir)
                .unwrap_or(&path)
                .display()
                .to_string();
            if case.is_some_and(|c| c != name) {
                continue;
            }
            let result = golden::run_case(self.effects, &path);
            let mut numbers = Vec::new();
            let mut channels = Vec::new();
            if let Err(golden::CaseFailure::Differs(m)) = &result {
                for c in &m.channels {
                    let e = m
                        .expected
                        .channel(c)
                        .map(|x| x.samples.clone())
                        .unwrap_or_default();
                    let a = m
                        .actual
                        .channel(c)
                        .map(|x| x.samples.clone())
                        .unwrap_or_default();
                    channels.push(GoldenChannel {
                        name: c.clone(),
                        expected: e.len(),
                        actual: a.len(),
                    });
                    numbers.extend(e);
                    numbers.extend(a);
                }
            }
            let header = ServerMessage::GoldenResult {
                case: name,
                passed: result.is_ok(),
                message: result.as_ref().err().map(ToString::to_string),
                channels,
            };
            self.send_binary(None, wire::frame(&header, &numbers));
        }
        Ok(())
    }
}

/// A motion's samples, channel after channel (only `only`'s, when given), then its frame
/// start times; and the layout the page reads them by.
fn signals(m: &Motion, only: Option<&[String]>) -> (Vec<f32>, Layout) {
    let channels: Vec<&adverb_motion::Channel> = m
        .channels
        .iter()
        .filter(|c| only.is_none_or(|names| names.contains(&c.name)))
        .collect();
    let mut numbers = Vec::with_capacity((channels.len() + 1) * m.frames());
    for c in &channels {
        numbers.extend_from_slice(&c.samples);
    }
    let starts = m.start_times();
    numbers.extend(starts.iter().map(|&t| t as f32));
    let duration = starts.last().copied().unwrap_or(0.0)
        + m.frames().checked_sub(1).map_or(0.0, |i| m.frame_s(i));
    let layout = Layout {
        channels: channels.iter().map(|c| c.name.clone()).collect(),
        frames: m.frames(),
        duration_s: duration,
    };
    (numbers, layout)
}

#[cfg(test)]
mod tests {
    use super::*;
    use adverb_core::effects::LoadOptions;
    use adverb_robot::driver::DriverOptions;
    use adverb_robot::line::RobotPort;
    use adverb_robot::performer::Performer;
    use adverb_robot::sim::SimConfig;
    use tokio::sync::mpsc::UnboundedReceiver;

    fn session(effects: &Effects) -> Session<'_> {
        let robot = RobotProfile::khr1();
        let mut sim = SimConfig::khr1(&robot);
        sim.bytes_per_s = None;
        let performer =
            Performer::start(RobotPort::Sim(sim), &robot, DriverOptions::default()).unwrap();
        let (bot, _) = adverb_dialogue::bundled_bot(1, Default::default());
        let (chat, _) = Chat::new(
            effects,
            adverb_chat::Parts {
                robot: robot.clone(),
                bot,
                rules: Rules::default_rules(),
                performer,
                memory: None,
            },
            adverb_chat::ChatOptions::default(),
        );
        Session::new(
            effects,
            robot,
            chat,
            Folders::default(),
            String::new(),
            None,
        )
    }

    /// The headers of the messages waiting for a tab (binary frames decoded).
    fn drain(rx: &mut UnboundedReceiver<Out>) -> Vec<Json> {
        let mut out = Vec::new();
        while let Ok(m) = rx.try_recv() {
            out.push(match m {
                Out::Text(t) => serde_json::from_str(&t).unwrap(),
                Out::Binary(b) => {
                    let len = u32::from_le_bytes(b[..4].try_into().unwrap()) as usize;
                    serde_json::from_slice(&b[4..4 + len]).unwrap()
                }
            });
        }
        out
    }

    /// A tab's message, as the web side hands it over.
    fn message(m: Json) -> Request {
        Request::Message(1, Ok(serde_json::from_value(m).unwrap()))
    }

    fn say(s: &mut Session<'_>, m: Json) {
        s.handle(message(m));
        s.rerun();
    }

    #[test]
    fn a_refused_value_fails_its_stage_and_the_rest_of_the_chain_runs() {
        let (effects, errors) = Effects::load(&LoadOptions::default());
        assert!(errors.is_empty(), "{errors:?}");
        let mut s = session(&effects);
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
        s.handle(Request::Open(1, tx));
        say(&mut s, json!({"op": "open", "name": "wave-right-arm"}));
        say(&mut s, json!({"op": "add", "effect": "kb-interp"}));
        say(&mut s, json!({"op": "add", "effect": "resample"}));
        say(
            &mut s,
            json!({"op": "set", "stage": 1, "param": "rate", "value": 2.0}),
        );
        let frames = |msgs: &[Json]| {
            msgs.iter()
                .rev()
                .find(|m| m["type"] == "result")
                .map(|m| (m["frames"].as_u64().unwrap(), m["errors"].clone()))
                .unwrap()
        };
        let (both, errors) = frames(&drain(&mut rx));
        assert_eq!(errors, json!([]));
        // kb-interp's steps are 0..=100: 1000 is refused by the spec, on stage 0 only.
        say(
            &mut s,
            json!({"op": "set", "stage": 0, "param": "steps", "value": 1000}),
        );
        let (resampled, errors) = frames(&drain(&mut rx));
        assert_eq!(errors[0]["stage"], 0, "{errors}");
        assert!(
            errors[0]["message"].as_str().unwrap().contains("steps"),
            "{errors}"
        );
        // resample still ran: 11 keyframes at rate 2 are 6 frames.
        assert_eq!(resampled, 6);
        assert!(both > resampled);
        // Bypassed, it is left out without an error.
        say(&mut s, json!({"op": "bypass", "stage": 0, "bypass": true}));
        assert_eq!(frames(&drain(&mut rx)), (6, json!([])));
    }

    #[test]
    fn bands_are_sent_again_only_when_the_stage_input_changes() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
        s.handle(Request::Open(1, tx));
        for m in [
            json!({"op": "open", "name": "wave-right-arm"}),
            json!({"op": "add", "effect": "kb-interp"}),
            json!({"op": "add", "effect": "multires"}),
        ] {
            say(&mut s, m);
        }
        drain(&mut rx);
        let ask = json!({"op": "bands", "stage": 1, "channel": "neck"});
        let mut bands_after = |s: &mut Session<'_>, edit: Option<Json>| {
            if let Some(edit) = edit {
                say(s, edit);
            }
            s.handle(message(ask.clone()));
            let msgs = drain(&mut rx);
            msgs.iter().filter(|m| m["type"] == "bands").count()
        };
        assert_eq!(bands_after(&mut s, None), 1);
        // The page asks after every result: the stage's own gains leave its input alone.
        let gains = json!({"op": "set", "stage": 1, "param": "gains", "value": [1.0, 2.0]});
        assert_eq!(bands_after(&mut s, Some(gains)), 0);
        assert_eq!(bands_after(&mut s, None), 0);
        // A stage before it changes its input; so does another motion.
        let tension = json!({"op": "set", "stage": 0, "param": "tension", "value": 0.4});
        assert_eq!(bands_after(&mut s, Some(tension)), 1);
        let other = json!({"op": "open", "name": "greet"});
        assert_eq!(bands_after(&mut s, Some(other)), 1);
        // Another channel has bands of its own.
        s.handle(message(
            json!({"op": "bands", "stage": 1, "channel": "left_elbow"}),
        ));
        assert_eq!(
            drain(&mut rx)
                .iter()
                .filter(|m| m["type"] == "bands")
                .count(),
            1
        );
    }

    #[test]
    fn a_conversation_motion_with_a_posture_opens_on_the_whole_body() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, _rx) = tokio::sync::mpsc::unbounded_channel();
        s.handle(Request::Open(1, tx));
        say(&mut s, json!({"op": "say", "text": "SET MOOD TIRED"}));
        say(&mut s, json!({"op": "say", "text": "what is your name"}));
        let (name, loaded) = s.current.as_ref().unwrap();
        assert_eq!(name, "chat: flap-arms");
        let posture = s.chain.iter().find(|st| st.effect == "posture").unwrap();
        assert_eq!(posture.params["posture"], json!("tired"));
        assert_eq!(posture.params["weight"], json!(0.8));
        // flap-arms drives only the arms; the tired posture's legs join it, held at home.
        assert!(loaded.motion.channel("left_elbow").is_some());
        let result = s.result.as_ref().unwrap();
        // By hand: a joint held at home h through kb-interp stays h, and the posture stage gives
        // h + weight · (posture − h). left_knee: home 115 (khr1.toml), tired 133
        // (postures/tired.csv): 115 + 0.8 · 18 = 129.4. right_knee: 65 and 47: 50.6.
        for (joint, want) in [("left_knee", 129.4), ("right_knee", 50.6)] {
            let samples = &result.channel(joint).unwrap().samples;
            assert!(
                samples.iter().all(|&v| (f64::from(v) - want).abs() < 1e-3),
                "{joint}: {samples:?}"
            );
        }
    }

    #[test]
    fn a_saved_chain_is_the_chain_file_apply_reads() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
        s.handle(Request::Open(1, tx));
        for m in [
            json!({"op": "add", "effect": "waveshape"}),
            json!({"op": "set", "stage": 0, "param": "table", "value": [[-1, -0.5], [0, 0], [1, 0.8]]}),
            json!({"op": "add", "effect": "multires"}),
            json!({"op": "set", "stage": 1, "param": "gains", "value": [1, 1.5, 0.5]}),
            json!({"op": "add", "effect": "posture"}),
            json!({"op": "set", "stage": 2, "param": "posture", "value": "tired"}),
            json!({"op": "add", "effect": "resample"}),
            json!({"op": "bypass", "stage": 3, "bypass": true}),
            json!({"op": "save-chain"}),
        ] {
            s.handle(message(m));
        }
        let saved = drain(&mut rx)
            .into_iter()
            .find(|m| m["type"] == "download")
            .unwrap();
        let text = saved["text"].as_str().unwrap();
        let chain = Chain::parse(text, Path::new("saved.toml"), &effects).unwrap();
        let ids: Vec<&str> = chain.stages.iter().map(|s| s.effect.as_str()).collect();
        assert_eq!(ids, ["waveshape", "multires", "posture"], "{text}");
        assert_eq!(
            chain.stages[0].params.get("table"),
            Some(&Value::FloatList(vec![-1.0, -0.5, 0.0, 0.0, 1.0, 0.8]))
        );
        assert_eq!(
            chain.stages[1].params.get("gains"),
            Some(&Value::FloatList(vec![1.0, 1.5, 0.5]))
        );
        assert_eq!(chain.stages[2].postures.len(), 1);
        // And back: loading it gives the same stages.
        s.handle(message(json!({"op": "load-chain", "text": text})));
        assert_eq!(s.chain.len(), 3);
        assert_eq!(s.chain[1].params["gains"], json!([1.0, 1.5, 0.5]));
    }
}
