//! The studio's one session: the motion on the bench, its chain, the conversation, the rules,
//! the golden cases and the robot. It lives on one thread and every browser tab talks to it
//! through [`Request`]s, so all tabs see one consistent state: each change is applied here and
//! its result sent to every tab.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use serde_json::{Value as Json, json};

use adverb_chat::{Chat, chain_text, describe};
use adverb_cognition::{Rules, build_chain};
use adverb_core::chain::Chain;
use adverb_core::effects::Effects;
use adverb_core::spec::{ParamType, Role};
use adverb_core::{Value, golden};
use adverb_motion::config::pseudo_path;
use adverb_motion::figure::slots_at;
use adverb_motion::formats::{self, Format, Loaded};
use adverb_motion::posture::{Posture, saved_postures_dir};
use adverb_motion::robot::RobotProfile;
use adverb_motion::robot::body::DH_VIEW;
use adverb_motion::{Motion, bundled};
use adverb_robot::performer::{Cue, Event};
use adverb_robot::player::Frames;

use crate::autosave::{self, Editor, Saved, SavedEntry, SavedMood};
use crate::history::History;
use crate::keys;
use crate::outbox::{Out, Outbox};
use crate::protocol::{
    BodyInfo, CatalogEntry, ChatLine, ClientMessage, EditStage, EmotionInfo, FormatInfo,
    GoldenChannel, Hello, JointInfo, Layout, LimbInfo, Mood, PlayState, PlayStatus, RulesError,
    RunResult, ServerMessage, StageError, TurnPoint, UploadAnswer,
};
use crate::wire;

mod verbs;

use verbs::Compared;

/// What the web side hands the session.
pub enum Request {
    /// A tab connected; this is where its messages go.
    Open(u64, Outbox),
    /// A tab's message, or why it could not be read.
    Message(u64, Result<ClientMessage, String>),
    /// A file posted to `/upload`.
    Upload(Upload),
    /// A tab's WebSocket closed.
    Close(u64),
}

/// A file posted to `/upload`: its name, the format the page chose (`auto` or none: by its
/// name), its text, and where the answer goes.
pub struct Upload {
    pub name: String,
    pub format: Option<String>,
    pub text: String,
    pub answer: tokio::sync::oneshot::Sender<UploadAnswer>,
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
    /// Where the session is saved as it changes and restored from at start
    /// ([`autosave::folder`] of the data folder); none: nothing is kept.
    pub autosave: Option<PathBuf>,
}

/// The autosave's folder, its writer, the session's own motions kept there, and when the next
/// save is due.
struct Autosave {
    dir: PathBuf,
    saver: autosave::Saver,
    entries: Vec<SavedEntry>,
    due: Option<Instant>,
}

/// How long after an edit the session is saved: a drag is saved once it pauses, not on every
/// step.
const SAVE_AFTER: Duration = Duration::from_millis(500);

/// Where a motion of the list comes from.
#[derive(Debug, Clone)]
enum Source {
    Bundled(&'static str),
    /// One of the robot's own motions (a robot file's `motions`), by the entry's name.
    Robot,
    File(PathBuf, Format),
    Upload(Loaded),
}

#[derive(Debug, Clone)]
struct Entry {
    name: String,
    /// Where it is from, for the list: `bundled`, the file's path under the folder, `upload`,
    /// `conversation`.
    origin: String,
    source: Source,
    /// The chain it opens with (a conversation's motion), if any.
    chain: Option<Vec<EditStage>>,
}

/// One open tab: where its messages go, where its timeline cursor is, and whether it has
/// taken the last result.
struct Tab {
    out: Outbox,
    /// The cursor's time, seconds: its figure is posed there.
    t: f64,
    /// The last result sent to it that it has not said it took (seq, when sent).
    unacked: Option<(u64, Instant)>,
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
    /// The rules text the conversation uses (the last applied; the editor may hold edits).
    applied_rules: String,
    /// The last rules load error (line, message).
    rules_error: Option<(Option<usize>, String)>,
    speak: Option<Speak<'e>>,
    tabs: BTreeMap<u64, Tab>,
    entries: Vec<Entry>,
    /// What the user edits: undo restores it, the autosave keeps it.
    editor: Editor,
    history: History<Editor>,
    /// Where the session is saved, and when it is next due to be.
    autosave: Option<Autosave>,
    /// The motion on the bench: its list name and what was read.
    current: Option<(String, Loaded)>,
    /// The last result, for export and play.
    result: Option<Motion>,
    /// Its balance as the robot plays it (on a robot with masses and soles).
    balance: Option<adverb_motion::robot::balance::BalanceReport>,
    run_seq: u64,
    /// The tab whose edit caused the next run (it keeps its controls as they are).
    edited_by: Option<u64>,
    dirty: bool,
    /// The play on the robot under way (or last), for the page's counters.
    playing: PlayStatus,
    /// When the robot reaches home, after a Home.
    homing: Option<Instant>,
    /// What was restored from the autosave at start, in words.
    restored: Option<String>,
    /// The chain's output before the stage being edited, kept for the next run.
    prefix: Option<Prefix>,
    /// The prefix keys of the last run: which stage an edit changed.
    last_keys: Vec<String>,
    /// How many times a motion was put on the bench (part of every prefix key).
    motion_loads: u64,
    /// The history's revision the tabs were last told.
    sent_history: Option<u64>,
    next_cue: u64,
    turns: Vec<TurnPoint>,
    /// The conversation's newest lines ([`adverb_limits::MAX_SHOWN_LINES`]), for a new tab.
    chat_log: VecDeque<ChatLine>,
    /// The compared preset's last result, and what it was computed from.
    compared: Option<Compared>,
    /// When each frame of the studio's play starts on the result's timeline (the page's
    /// cursor follows the frames sent).
    played: Vec<f64>,
    /// How many new motions were started (their names count up).
    new_motions: usize,
    /// The motion on the bench was edited since the tabs were sent it.
    motion_edited: bool,
}

/// The motion after the first `stages` stages of a run, with their errors, and the key of
/// what it was computed from ([`Session::prefix_key`]).
struct Prefix {
    key: String,
    stages: usize,
    motion: Motion,
    errors: Vec<(usize, String)>,
}

/// How many of the conversation's motions the list keeps.
const CONVERSATION_ENTRIES: usize = 20;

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
            applied_rules: rules_text.clone(),
            rules_error: None,
            speak,
            tabs: BTreeMap::new(),
            entries: Vec::new(),
            editor: Editor {
                rules: rules_text,
                ..Editor::default()
            },
            history: History::default(),
            autosave: None,
            current: None,
            result: None,
            balance: None,
            run_seq: 0,
            edited_by: None,
            dirty: false,
            playing: PlayStatus::default(),
            homing: None,
            restored: None,
            prefix: None,
            last_keys: Vec::new(),
            motion_loads: 0,
            sent_history: None,
            next_cue: STUDIO_CUES,
            turns: Vec::new(),
            chat_log: VecDeque::new(),
            compared: None,
            played: Vec::new(),
            new_motions: 0,
            motion_edited: false,
        };
        session.scan_motions();
        session.autosave = session.folders.autosave.clone().map(|dir| Autosave {
            saver: autosave::Saver::start(dir.clone()),
            dir,
            entries: Vec::new(),
            due: None,
        });
        session.restored = session.restore_saved();
        if session.current.is_none()
            && let Some(first) = session.entries.first().map(|e| e.name.clone())
        {
            // Nothing is open yet, so there is no one to tell of an error.
            let _ = session.open_entry(&first);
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
            if self
                .autosave
                .as_ref()
                .and_then(|a| a.due)
                .is_some_and(|due| Instant::now() >= due)
            {
                self.save();
            }
        }
    }

    /// Ends the session: it is saved, the robot goes home, the conversation is saved.
    pub fn close(mut self) -> (Vec<String>, Option<String>) {
        self.save();
        let errors = self.autosave.take().map(|a| a.saver.finish());
        let (mut notes, summary) = self.chat.close();
        notes.extend(errors.into_iter().flatten());
        (notes, summary)
    }

    // ----- the autosave -----

    /// Saves the session soon ([`SAVE_AFTER`]).
    fn save_soon(&mut self) {
        if let Some(a) = &mut self.autosave
            && a.due.is_none()
        {
            a.due = Some(Instant::now() + SAVE_AFTER);
        }
    }

    /// Hands the session to the autosave's writer now, and tells every tab of a save that
    /// failed.
    fn save(&mut self) {
        let state = self.chat.state().0.clone();
        let Some(a) = self.autosave.as_mut() else {
            return;
        };
        a.due = None;
        let saved = Saved {
            version: autosave::VERSION,
            saved_at: autosave::now(),
            editor: self.editor.clone(),
            history: self.history.clone(),
            entries: a.entries.clone(),
            log: self.chat_log.iter().cloned().collect(),
            turns: self.turns.clone(),
            mood: Some(SavedMood {
                emotion: state.mood.emotion.clone(),
                intensity: state.mood.intensity,
                physical: state.physical.clone(),
            }),
        };
        a.saver.save(saved);
        for message in a.saver.errors() {
            self.send_all(&ServerMessage::Error { message });
        }
    }

    /// Keeps an upload's text with the session, so a restart lists it again.
    fn keep_upload(&mut self, name: &str, format: Format, text: &str) {
        self.keep_entry(name, "upload", format, text, None);
    }

    /// Keeps a conversation's motion (as adverb CSV) with the session.
    fn keep_conversation_motion(&mut self, name: &str, motion: &Motion, chain: &[EditStage]) {
        let text = formats::csv::write(motion);
        self.keep_entry(
            name,
            "conversation",
            Format::Csv,
            &text,
            Some(chain.to_vec()),
        );
    }

    fn keep_entry(
        &mut self,
        name: &str,
        origin: &str,
        format: Format,
        text: &str,
        chain: Option<Vec<EditStage>>,
    ) {
        let Some(a) = &mut self.autosave else { return };
        match autosave::keep(&a.dir, name, text) {
            Ok(file) => {
                a.entries.retain(|e| e.name != name);
                a.entries.push(SavedEntry {
                    name: name.into(),
                    origin: origin.into(),
                    format: format.name().into(),
                    file,
                    chain,
                });
            }
            Err(e) => {
                let message = format!("{name} is not kept for a restart: {e}");
                self.send_all(&ServerMessage::Error { message });
            }
        }
    }

    /// Restores the saved session, if there is one; what it restored, in words.
    fn restore_saved(&mut self) -> Option<String> {
        let dir = self.autosave.as_ref()?.dir.clone();
        let saved = match autosave::read(&dir) {
            Ok(Some(s)) => s,
            Ok(None) => return None,
            Err(e) => return Some(format!("the last session was not restored: {e}")),
        };
        let mut lost = Vec::new();
        for entry in &saved.entries {
            let format = Format::ALL
                .iter()
                .copied()
                .find(|f| f.name() == entry.format);
            let read = autosave::kept(&dir, &entry.file).and_then(|text| {
                let format = format.ok_or_else(|| format!("unknown format {}", entry.format))?;
                formats::parse(&text, Path::new(&entry.name), format, &self.robot)
                    .map_err(|e| e.to_string())
            });
            match read {
                Ok(loaded) => {
                    self.entries.retain(|e| e.name != entry.name);
                    self.entries.push(Entry {
                        name: entry.name.clone(),
                        origin: entry.origin.clone(),
                        source: Source::Upload(loaded),
                        chain: entry.chain.clone(),
                    });
                    if let Some(a) = &mut self.autosave {
                        a.entries.push(entry.clone());
                    }
                }
                Err(e) => lost.push(format!("{}: {e}", entry.name)),
            }
        }
        self.editor = saved.editor;
        self.history = saved.history;
        self.chat_log = saved.log.into_iter().collect();
        self.turns = saved.turns;
        if let Some(m) = saved.mood {
            self.chat.set_state(adverb_cognition::State {
                mood: adverb_cognition::Mood {
                    emotion: m.emotion,
                    intensity: m.intensity,
                },
                physical: m.physical,
            });
        }
        if let Err(e) = self.load_current() {
            lost.push(e);
        }
        let (undo, _) = self.history.labels();
        let mut said = format!(
            "restored the session saved {} s ago: {}, {} stages, {} steps to undo, {} lines of \
             conversation",
            autosave::now().saturating_sub(saved.saved_at),
            self.editor.motion.as_deref().unwrap_or("no motion"),
            self.editor.chain.len(),
            undo.len(),
            self.chat_log.len()
        );
        if self.editor.rules != self.applied_rules {
            said.push_str("; the rules editor holds edits not applied");
        }
        if !lost.is_empty() {
            said.push_str(&format!("; not restored: {}", lost.join("; ")));
        }
        Some(said)
    }

    fn handle(&mut self, request: Request) {
        match request {
            Request::Open(tab, out) => {
                self.tabs.insert(
                    tab,
                    Tab {
                        out,
                        t: 0.0,
                        unacked: None,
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
                    self.playing.state = PlayState::Stopped;
                    self.playing.note = "stopped: the last page closed (pose held)".into();
                }
            }
            Request::Message(tab, message) => {
                if let Err(message) = message.and_then(|m| self.message(tab, m)) {
                    self.send_to(tab, &ServerMessage::Error { message });
                }
            }
            Request::Upload(upload) => {
                let mut answer = None;
                let label = format!("upload {}", upload.name);
                let _ = self.edit(0, label, None, |s| {
                    answer = Some(s.upload(&upload.name, &upload.text, upload.format.as_deref()));
                    Ok(())
                });
                let _ = upload.answer.send(answer.expect("the edit ran"));
            }
        }
    }

    /// One handler per message. Every edit goes through [`Session::edit`], so it can be
    /// undone and is saved.
    fn message(&mut self, tab: u64, message: ClientMessage) -> Result<(), String> {
        use ClientMessage as M;
        match message {
            M::Open { name } => {
                let label = format!("open {name}");
                self.edit(tab, label, None, |s| s.open_entry(&name))
            }
            M::Add { effect, at } => {
                let label = format!("add {effect}");
                self.edit(tab, label, None, |s| s.add_stage(&effect, at))
            }
            M::Remove { stage } => {
                let label = format!("remove {}", self.stage_name(stage));
                self.edit(tab, label, None, |s| s.remove_stage(stage))
            }
            M::Move { stage, to } => {
                let label = format!("move {} to {}", self.stage_name(stage), to + 1);
                self.edit(tab, label, None, |s| s.move_stage(stage, to))
            }
            M::Bypass { stage, bypass } => {
                let label = format!("bypass {}", self.stage_name(stage));
                self.edit(tab, label, None, |s| s.bypass_stage(stage, bypass))
            }
            M::Set {
                stage,
                param,
                value,
                seq,
                gesture,
            } => {
                let label = format!("{param} of {}", self.stage_name(stage));
                let gesture = gesture.map(|g| format!("{tab}/{g}/{stage}/{param}"));
                self.edit(tab, label, gesture, |s| {
                    s.set_param(tab, stage, param, value, seq)
                })
            }
            M::Reset { stage } => {
                let label = format!("reset {}", self.stage_name(stage));
                self.edit(tab, label, None, |s| s.reset_stage(stage))
            }
            M::Select { stage } => {
                // Not an edit: what is selected is kept with the editor, but undo skips it.
                self.editor.selected = stage.filter(|&i| i < self.editor.chain.len());
                self.chain_changed(Some(tab));
                self.save_soon();
                Ok(())
            }
            M::LoadChain { text } => {
                self.edit(tab, "load a chain".into(), None, |s| s.load_chain(&text))
            }
            M::Undo => self.step(true),
            M::Redo => self.step(false),
            M::SaveChain => {
                let text = self.chain_toml()?;
                let name = "chain.toml".into();
                self.send_to(
                    tab,
                    &ServerMessage::Download {
                        name,
                        text,
                        lost: None,
                    },
                );
                Ok(())
            }
            M::Export { format } => {
                let (name, text, lost) = self.export(&format)?;
                self.send_to(tab, &ServerMessage::Download { name, text, lost });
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
                let label = format!("plot {}", names.join(", "));
                self.edit(tab, label, None, |s| {
                    let motion = s.editor.motion.clone().ok_or("no motion")?;
                    s.editor.picks.insert(motion, names);
                    s.chain_changed(Some(tab));
                    Ok(())
                })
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
                self.playing.state = PlayState::Stopped;
                self.playing.note = "stopped where it was (pose held)".into();
                self.send_playing();
                Ok(())
            }
            M::Home => self.home(),
            M::Say { text } => self.say(&text),
            M::RulesEdit { text, gesture } => {
                let gesture = gesture.map(|g| format!("{tab}/{g}/rules"));
                self.edit(tab, "edit the rules".into(), gesture, |s| {
                    s.editor.rules = text;
                    s.send_all(&s.rules_message(None, Some(tab)));
                    Ok(())
                })
            }
            M::RulesApply { text } => self.edit(tab, "apply the rules".into(), None, |s| {
                s.apply_rules(text, true);
                Ok(())
            }),
            M::RulesReload => self.edit(tab, "reload the rules".into(), None, Self::reload_rules),
            M::Golden { case } => self.golden(case.as_deref()),
            M::Key {
                frame,
                values,
                t,
                seq,
                gesture,
            } => {
                let what = match t {
                    Some(_) => "move",
                    None => "set",
                };
                let label = format!("{what} key {}", frame + 1);
                let gesture = gesture.map(|g| format!("{tab}/{g}/key/{frame}"));
                self.edit(tab, label, gesture, |s| {
                    s.key_set(tab, frame, &values, t, seq)
                })
            }
            M::KeyAdd { t, values } => {
                let label = format!("add a key at {t:.2} s");
                self.edit(tab, label, None, |s| s.key_add(tab, t, &values))
            }
            M::KeyDelete { frames } => {
                let label = format!("delete {}", keys_label(&frames));
                self.edit(tab, label, None, |s| s.key_delete(tab, &frames))
            }
            M::KeyPaste { t, keys } => {
                let label = format!("paste {} keys at {t:.2} s", keys.len());
                self.edit(tab, label, None, |s| s.key_paste(tab, t, &keys))
            }
            M::KeyStretch { from, to, factor } => {
                let label = format!("stretch keys {}–{} ×{factor}", from + 1, to + 1);
                self.edit(tab, label, None, |s| s.key_stretch(tab, from, to, factor))
            }
            M::KeyTiming {
                frame,
                speed,
                duration_s,
            } => {
                let label = format!("timing of key {}", frame + 1);
                self.edit(tab, label, None, |s| {
                    s.key_timing(tab, frame, speed, duration_s)
                })
            }
            M::Mirror { frames, side, limb } => {
                let what = frames.as_deref().map_or("the motion".into(), keys_label);
                let label = match &limb {
                    Some(l) => format!("copy {l} to the other side in {what}"),
                    None => format!("mirror {what} ({side})"),
                };
                self.edit(tab, label, None, |s| {
                    s.mirror(tab, frames.as_deref(), &side, limb.as_deref())
                })
            }
            M::Capture { t } => {
                let label = format!("capture the robot's pose at {t:.2} s");
                self.edit(tab, label, None, |s| s.capture(tab, t))
            }
            M::Revert => {
                let label = format!(
                    "drop the edits of {}",
                    self.editor.motion.as_deref().unwrap_or("the motion")
                );
                self.edit(tab, label, None, Self::revert)
            }
            M::NewMotion { t } => self.edit(tab, "new motion".into(), None, |s| s.new_motion(t)),
            M::SaveMotion {
                name,
                format,
                force,
            } => self.save_motion(&name, format.as_deref(), force),
            M::SavePosture { t, name, force } => self.save_posture(t, &name, force),
            M::PresetSave { name, force } => self.preset_save(&name, force),
            M::PresetLoad { name } => {
                let label = format!("load preset {name}");
                self.edit(tab, label, None, |s| s.preset_load(&name))
            }
            M::PresetRename { from, to, force } => self.preset_rename(&from, &to, force),
            M::PresetDelete { name } => self.preset_delete(&name),
            M::Compare { preset } => self.set_compare(preset),
        }
    }

    /// Carries out an edit of the editor: notes the state before it in the history (one step
    /// per gesture), tells every tab the history, and saves the session soon.
    fn edit(
        &mut self,
        tab: u64,
        label: String,
        gesture: Option<String>,
        change: impl FnOnce(&mut Self) -> Result<(), String>,
    ) -> Result<(), String> {
        let editor = &self.editor;
        let added = self.history.record(label, gesture, || editor.clone());
        let done = change(self);
        if added {
            self.history.drop_if_unchanged(&self.editor);
        }
        self.send_history(Some(tab), None);
        self.save_soon();
        done
    }

    /// Undoes (`back`) or redoes the newest step.
    fn step(&mut self, back: bool) -> Result<(), String> {
        let step = if back {
            self.history.undo(&self.editor)
        } else {
            self.history.redo(&self.editor)
        };
        let verb = if back { "undo" } else { "redo" };
        let step = step.ok_or_else(|| format!("nothing to {verb}"))?;
        let done = self.restore(step.state);
        let did = if back { "undid" } else { "redid" };
        self.send_history(None, Some(format!("{did}: {}", step.label)));
        self.save_soon();
        done
    }

    /// Puts `editor` in place: the motion it names opened again when it is another one.
    fn restore(&mut self, editor: Editor) -> Result<(), String> {
        let motion_changed = editor.motion != self.editor.motion;
        let keys_changed = editor
            .motion
            .as_ref()
            .is_some_and(|m| editor.edits.get(m) != self.editor.edits.get(m));
        let rules_changed = editor.rules != self.editor.rules;
        self.editor = editor;
        let opened = if motion_changed {
            self.load_current()
        } else if keys_changed {
            self.reload_keys()
        } else {
            Ok(())
        };
        self.chain_changed(None);
        if rules_changed {
            self.send_all(&self.rules_message(None, None));
        }
        opened
    }

    /// Tells every tab the history, when it changed since they were last told (a drag step
    /// adds no step, so it sends nothing) or an undo or redo `did` something.
    fn send_history(&mut self, by: Option<u64>, did: Option<String>) {
        let revision = self.history.revision();
        if did.is_none() && self.sent_history == Some(revision) {
            return;
        }
        let (undo, redo) = self.history.labels();
        self.send_all(&ServerMessage::History {
            undo,
            redo,
            by,
            did,
        });
        self.sent_history = Some(revision);
    }

    /// `1. kb-interp`, for history labels.
    fn stage_name(&self, stage: usize) -> String {
        match self.editor.chain.get(stage) {
            Some(s) => format!("{}. {}", stage + 1, s.effect),
            None => format!("stage {}", stage + 1),
        }
    }

    fn add_stage(&mut self, effect: &str, at: Option<usize>) -> Result<(), String> {
        let stage = self.fresh_stage(effect)?;
        let at = at
            .unwrap_or(self.editor.chain.len())
            .min(self.editor.chain.len());
        self.editor.chain.insert(at, stage);
        self.editor.selected = Some(at);
        self.chain_changed(None);
        Ok(())
    }

    fn remove_stage(&mut self, stage: usize) -> Result<(), String> {
        let i = self.stage_index(stage)?;
        self.editor.chain.remove(i);
        // The selection stays on its stage, wherever it now is.
        self.editor.selected = match self.editor.selected {
            Some(k) if k == i => None,
            Some(k) if k > i => Some(k - 1),
            other => other,
        };
        self.chain_changed(None);
        Ok(())
    }

    fn move_stage(&mut self, stage: usize, to: usize) -> Result<(), String> {
        let from = self.stage_index(stage)?;
        let to = to.min(self.editor.chain.len() - 1);
        let moved = self.editor.chain.remove(from);
        self.editor.chain.insert(to, moved);
        // The selection follows the stage it was on.
        self.editor.selected = self.editor.selected.map(|k| {
            let mut order: Vec<usize> = (0..self.editor.chain.len()).collect();
            let m = order.remove(from);
            order.insert(to, m);
            order.iter().position(|&x| x == k).unwrap_or(k)
        });
        self.chain_changed(None);
        Ok(())
    }

    fn bypass_stage(&mut self, stage: usize, bypass: Option<bool>) -> Result<(), String> {
        let i = self.stage_index(stage)?;
        self.editor.chain[i].bypass = bypass.unwrap_or(!self.editor.chain[i].bypass);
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
            .spec(&self.editor.chain[i].effect)
            .ok_or("no such effect")?;
        let p = spec
            .param(&param)
            .ok_or_else(|| format!("`{}` has no parameter `{param}`", spec.id))?;
        let value = match value {
            Json::Null => wire::to_json(&p.kind, &p.default),
            v => v,
        };
        self.editor.chain[i].params.insert(param, value);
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
        let fresh = self.fresh_stage(&self.editor.chain[i].effect.clone())?;
        self.editor.chain[i].params = fresh.params;
        self.chain_changed(None);
        Ok(())
    }

    fn load_chain(&mut self, text: &str) -> Result<(), String> {
        let chain = Chain::parse(text, &pseudo_path("chain file"), self.effects)
            .map_err(|e| e.to_string())?;
        self.editor.chain = chain
            .stages
            .iter()
            .map(|s| self.edit_stage(&s.effect, s.params.iter()))
            .collect();
        self.editor.selected = None;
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
        if i < self.editor.chain.len() {
            Ok(i)
        } else {
            Err(format!(
                "no stage {i} (the chain has {})",
                self.editor.chain.len()
            ))
        }
    }

    // ----- sending -----

    fn send_to(&self, tab: u64, message: &ServerMessage) {
        if let Some(t) = self.tabs.get(&tab) {
            t.out.push(Out::Text(message.to_text()));
        }
    }

    fn send_all(&self, message: &ServerMessage) {
        let text = message.to_text();
        for t in self.tabs.values() {
            t.out.push(Out::Text(text.clone()));
        }
    }

    fn send_binary(&self, tab: Option<u64>, frame: Vec<u8>) {
        match tab {
            Some(tab) => {
                if let Some(t) = self.tabs.get(&tab) {
                    t.out.push(Out::Binary(frame));
                }
            }
            None => {
                for t in self.tabs.values() {
                    t.out.push(Out::Binary(frame.clone()));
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
        let partners = robot.mirror_partners();
        let figure = robot.figure();
        let limbs = figure.map(|f| f.limbs(robot)).unwrap_or_default();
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
                .map(|j| {
                    let limb = limbs
                        .iter()
                        .find(|l| l.joints.contains(&j.name))
                        .map(|l| l.name.clone());
                    let partner = partners.iter().find(|p| p.0 == j.name);
                    JointInfo {
                        name: j.name.clone(),
                        min: j.min,
                        max: j.max,
                        home: robot.home[j.slot],
                        limb,
                        mirror: partner.map(|p| p.1.clone()),
                        side: partner.map(|p| verbs::side_name(p.4).into()),
                    }
                })
                .collect(),
            body: figure.map(|f| BodyInfo {
                head_radius: f.head_radius(),
                torso: f.torso().to_vec(),
                limbs: limbs
                    .iter()
                    .map(|l| LimbInfo {
                        name: l.name.clone(),
                        points: l.points,
                    })
                    .collect(),
                scale: f
                    .pose(&robot.home, robot)
                    .map_or(1.0, |home| f.view(&home).0 / DH_VIEW.0),
            }),
            postures: verbs::posture_names(robot),
            formats: Format::ALL
                .iter()
                .map(|f| FormatInfo {
                    name: f.name().into(),
                    summary: f.summary().into(),
                })
                .collect(),
            param_types: ParamType::ALL.iter().map(|t| t.name().into()).collect(),
            upload_limit: adverb_limits::MAX_UPLOAD_BYTES,
            line_limit: adverb_limits::MAX_CHAT_LINE_BYTES,
            restored: self.restored.clone(),
            snap_deg: Some(adverb_robot::rcb1::DEGREES_PER_STEP),
        };
        self.send_to(tab, &ServerMessage::Hello(hello));
        self.send_to(tab, &self.presets_message());
        self.send_to(tab, &self.catalog());
        self.send_to(tab, &self.rules_message(None, None));
        self.send_to(tab, &self.mood(None));
        self.send_to(tab, &self.golden_list());
        if let Some(frame) = self.motion_frame() {
            self.send_binary(Some(tab), frame);
        }
        self.send_to(tab, &self.chain_message(None));
        let (undo, redo) = self.history.labels();
        let history = ServerMessage::History {
            undo,
            redo,
            by: None,
            did: None,
        };
        self.send_to(tab, &history);
        let status = PlayStatus {
            studio: self.playing.id > STUDIO_CUES,
            ..self.playing.clone()
        };
        self.send_to(tab, &ServerMessage::Play(status));
        self.dirty = true;
    }

    // ----- motions -----

    fn scan_motions(&mut self) {
        // A robot with motions of its own lists those: the bundled ones are the KHR-1's.
        let own = &self.robot.verbs.motions;
        let mut entries: Vec<Entry> = if own.is_empty() {
            bundled::MOTIONS
                .iter()
                .map(|(file, _)| Entry {
                    name: file.trim_end_matches(".csv").to_string(),
                    origin: "bundled".into(),
                    source: Source::Bundled(file),
                    chain: None,
                })
                .collect()
        } else {
            own.keys()
                .map(|name| Entry {
                    name: name.clone(),
                    origin: format!("bundled, the {}'s", self.robot.name),
                    source: Source::Robot,
                    chain: None,
                })
                .collect()
        };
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
                    chain: None,
                });
            }
        }
        entries.extend(verbs::saved_entries());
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

    /// Opens a motion of the list in the editor; one the conversation chose brings its
    /// chain along (an edit like any other: undo brings back what was there).
    fn open_entry(&mut self, name: &str) -> Result<(), String> {
        let entry = self
            .entries
            .iter()
            .find(|e| e.name == name)
            .ok_or_else(|| format!("no motion `{name}` in the list"))?;
        if let Some(chain) = entry.chain.clone() {
            self.editor.chain = chain;
            self.editor.selected = None;
            self.chain_changed(None);
        }
        let previous = self.editor.motion.replace(name.to_string());
        if let Err(e) = self.load_current() {
            self.editor.motion = previous;
            return Err(e);
        }
        Ok(())
    }

    /// Reads the motion the editor names onto the bench.
    fn load_current(&mut self) -> Result<(), String> {
        let name = self.editor.motion.clone().ok_or("no motion")?;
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
            Source::Robot => Ok(Loaded {
                motion: self.robot.basic_motion(&name).map_err(|e| e.to_string())?,
                skeleton: None,
                warnings: Vec::new(),
            }),
            Source::File(path, format) => formats::read(path, *format, &self.robot),
            Source::Upload(loaded) => Ok(loaded.clone()),
        }
        .map_err(|e| e.to_string())?;
        let mut loaded = loaded;
        if let Some(keys) = self.editor.edits.get(&name) {
            loaded.motion = keys.motion();
        }
        // Each motion has its own channel picks: the ones that move most, to begin with.
        if !self.editor.picks.contains_key(&name) {
            self.editor
                .picks
                .insert(name.clone(), moving(&loaded.motion, 4));
        }
        self.current = Some((name, loaded));
        self.motion_changed(true);
        Ok(())
    }

    /// The channels plotted for the motion on the bench.
    fn picks(&self) -> Vec<String> {
        self.editor
            .motion
            .as_ref()
            .and_then(|m| self.editor.picks.get(m))
            .cloned()
            .unwrap_or_default()
    }

    /// An uploaded file, read by the same readers as `adverb apply`'s input. `format` is the
    /// page's choice; by default the extension says, and a `.csv` whose header is
    /// Heart-to-Heart's is read as that.
    fn upload(&mut self, name: &str, text: &str, format: Option<&str>) -> UploadAnswer {
        let path = PathBuf::from(
            Path::new(name)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "upload".into()),
        );
        let file = path.display().to_string();
        let refused = |line: Option<usize>, message: String| UploadAnswer {
            file: file.clone(),
            line,
            message: Some(message),
        };
        let format = match format.filter(|f| *f != "auto") {
            Some(f) => match Format::ALL.iter().copied().find(|x| x.name() == f) {
                Some(f) => f,
                None => return refused(None, format!("unknown format `{f}`")),
            },
            None => match Format::detect(&path, text) {
                Some(f) => f,
                None => {
                    return refused(
                        None,
                        "say its format (csv, h2h, scr, bvh): neither its name nor its first \
                         line does"
                            .into(),
                    );
                }
            },
        };
        match formats::parse(text, &path, format, &self.robot) {
            Ok(loaded) => {
                self.keep_upload(&file, format, text);
                self.add_entry(file.clone(), "upload", loaded, None);
                if let Err(e) = self.open_entry(&file) {
                    return refused(None, e);
                }
                UploadAnswer {
                    file,
                    line: None,
                    message: None,
                }
            }
            Err(e) => refused(e.line, e.to_string()),
        }
    }

    /// A motion read here (an upload, the conversation's) joins the list, replacing one of
    /// its name; `chain` is the one it comes with (the conversation's).
    fn add_entry(
        &mut self,
        name: String,
        origin: &str,
        loaded: Loaded,
        chain: Option<Vec<EditStage>>,
    ) {
        self.entries.retain(|e| e.name != name);
        self.entries.push(Entry {
            name: name.clone(),
            origin: origin.into(),
            source: Source::Upload(loaded),
            chain,
        });
        self.send_all(&self.catalog());
    }

    /// The motion on the bench is another one (`another`: every tab's timeline starts again
    /// at 0), or the same one edited.
    fn motion_changed(&mut self, another: bool) {
        self.motion_loads += 1;
        // The tabs' bands are of the old motion.
        for tab in self.tabs.values_mut() {
            if another {
                tab.t = 0.0;
            }
            tab.bands = None;
        }
        self.dirty = true;
        if !another {
            // An edit's motion goes with its result: a key dragged faster than results travel
            // is sent once per result, with its latest place.
            self.motion_edited = true;
            return;
        }
        if let Some(frame) = self.motion_frame() {
            self.send_binary(None, frame);
        }
        self.send_all(&self.catalog());
        // The chain message carries the new motion's channel picks.
        self.send_all(&self.chain_message(None));
    }

    /// The bench motion's header (name, channels, times, warnings) and its samples.
    fn motion_frame(&self) -> Option<Vec<u8>> {
        let (name, loaded) = self.current.as_ref()?;
        let m = &loaded.motion;
        let (numbers, layout) = signals(m, None);
        let not_editable = keys::editable(m).err();
        let header = ServerMessage::Motion {
            name: name.clone(),
            rate_hz: m.rate_hz,
            keyframes: m.durations.is_some(),
            bvh: loaded.skeleton.is_some(),
            warnings: loaded.warnings.clone(),
            layout,
            edited: self.editor.edits.contains_key(name),
            speed: not_editable.is_none().then(|| m.speed.clone()).flatten(),
            not_editable: not_editable.map(|e| e.to_string()),
        };
        Some(wire::frame(&header, &numbers))
    }

    /// The figure at time `t` of `motion`: each limb's points in the body frame, millimetres,
    /// planted on the stance foot as `adverb figure` draws it. Empty without kinematics.
    fn pose_points(&self, motion: &Motion, t: f64) -> Vec<f32> {
        let Some(body) = self.robot.figure() else {
            return Vec::new();
        };
        if motion.frames() == 0 {
            return Vec::new();
        }
        let frame = frame_at(motion, t);
        let slots = slots_at(motion, &self.robot, frame);
        let (Ok(home), Ok(pose)) = (
            body.pose(&self.robot.home, &self.robot),
            body.pose(&slots, &self.robot),
        ) else {
            return Vec::new();
        };
        body.planted(&pose, &home)
            .iter()
            .flat_map(|limb| &limb.points)
            .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect()
    }

    /// The result's, the original's and the compared preset's figures at the tab's cursor,
    /// and where the second and the third start.
    fn poses(&self, tab: u64) -> (Vec<f32>, usize, Option<usize>) {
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
        let compare = self.compared.as_ref().map(|c| {
            let at = points.len();
            points.extend(self.pose_points(&c.motion, t));
            at
        });
        (points, after, compare)
    }

    /// The result's balance at the tab's cursor.
    fn pose_balance(&self, tab: u64) -> Option<crate::protocol::PoseBalance> {
        let t = self.tabs.get(&tab).map_or(0.0, |x| x.t);
        let (motion, report) = self.result.as_ref().zip(self.balance.as_ref())?;
        crate::balance::at(report, frame_at(motion, t))
    }

    fn send_pose(&self, tab: u64) {
        let (points, after, compare) = self.poses(tab);
        let t = self.tabs.get(&tab).map_or(0.0, |x| x.t);
        let balance = self.pose_balance(tab);
        self.send_binary(
            Some(tab),
            wire::frame(
                &ServerMessage::Pose {
                    t,
                    after,
                    compare,
                    balance,
                },
                &points,
            ),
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
            selected: self.editor.selected,
            stages: self.editor.chain.clone(),
            picks: self.picks(),
        }
    }

    /// The editor's stage as a chain stage, checked against its spec.
    fn build(&self, stage: &EditStage) -> Result<adverb_core::chain::Stage, String> {
        let spec = self
            .effects
            .spec(&stage.effect)
            .ok_or_else(|| format!("effect `{}` is not loaded", stage.effect))?;
        let mut values = wire::values(spec, &stage.params)?;
        // A posture is named, never a path: the page can reach no file of the machine.
        let mut postures = Vec::new();
        for p in &spec.params {
            let (Some(target), Some(Value::Text(name))) = (&p.host_fills, values.get(&p.id)) else {
                continue;
            };
            if !name.is_empty() {
                postures.push((target.clone(), self.posture(&p.id, name)?));
                values.insert(p.id.clone(), Value::Text(String::new()));
            }
        }
        let chain = Chain::from_plan(
            [(stage.effect.as_str(), &values, None)],
            &pseudo_path("studio"),
            self.effects,
        )
        .map_err(|e| e.to_string())?;
        let mut built = chain.stages.into_iter().next().expect("one stage");
        built.postures = postures;
        Ok(built)
    }

    /// The posture `name` for parameter `param`: a bundled one, or an uploaded one-frame
    /// motion of the list.
    fn posture(&self, param: &str, name: &str) -> Result<Posture, String> {
        if let Some(p) = self.robot.verbs.postures.get(name) {
            return Ok(p.clone());
        }
        if let Some(p) = Posture::bundled(name) {
            return Ok(p);
        }
        // One saved by name in the data folder (a plain name: never a path).
        if adverb_limits::plain_name(name).is_ok()
            && saved_postures_dir().join(format!("{name}.csv")).is_file()
        {
            return Posture::resolve(name).map_err(|e| format!("{param}: {e}"));
        }
        let uploaded = self.entries.iter().find_map(|e| match &e.source {
            Source::Upload(loaded) if e.name == name => Some(&loaded.motion),
            _ => None,
        });
        match uploaded {
            Some(motion) => Posture::of_frame(name, motion).map_err(|e| format!("{param}: {e}")),
            None => Err(format!(
                "{param}: no posture `{name}`: the studio takes a bundled posture ({}) or an \
                 uploaded one-frame motion, never a path",
                bundled::POSTURES
                    .iter()
                    .map(|(f, _)| f.trim_end_matches(".csv"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }

    /// The chain as the stages that run (bypassed ones left out), each with its editor index;
    /// stages that cannot be built are errors at their index.
    fn runnable(&self, until: usize) -> (Chain, Vec<usize>, Vec<(usize, String)>) {
        let mut chain = Chain::default();
        let (mut index, mut errors) = (Vec::new(), Vec::new());
        for (i, s) in self.editor.chain.iter().enumerate().take(until) {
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
        if self.current.is_none() {
            return;
        }
        let started = Instant::now();
        let (chain, index, build_errors) = self.runnable(self.editor.chain.len());
        // A drag on stage k leaves the stages before it as they were: their output is kept
        // from the last run, and the chain starts at k (a filter over a million frames is not
        // run again for every move of a later slider).
        let keys: Vec<String> = (0..=self.editor.chain.len())
            .map(|n| self.prefix_key(n))
            .collect();
        let edited = (0..self.editor.chain.len())
            .find(|&n| self.last_keys.get(n + 1) != Some(&keys[n + 1]))
            .unwrap_or(self.editor.chain.len());
        let (mut motion, from, mut errors) = match &self.prefix {
            Some(p) if keys.get(p.stages) == Some(&p.key) => {
                (p.motion.clone(), p.stages, p.errors.clone())
            }
            _ => {
                let (_, loaded) = self.current.as_ref().expect("checked above");
                (loaded.motion.clone(), 0, Vec::new())
            }
        };
        // Kept: the input of the first stage that runs at or after the edited one, unless that
        // is where this run started (the kept output is already that) or the motion itself.
        let keep_at = index
            .iter()
            .copied()
            .find(|&i| i >= edited)
            .filter(|&i| i != from);
        for (k, &i) in index.iter().enumerate() {
            if i < from {
                continue;
            }
            if Some(i) == keep_at {
                self.prefix = Some(Prefix {
                    key: keys[i].clone(),
                    stages: i,
                    motion: motion.clone(),
                    errors: errors.clone(),
                });
            }
            if let Err(e) = chain.run_stage(k, self.effects, &mut motion, Some(&self.robot)) {
                errors.push((i, e.to_string()));
            }
        }
        self.last_keys = keys;
        errors.extend(build_errors);
        let chain_ms = started.elapsed().as_secs_f64() * 1e3;
        // Where the joint limits cut (the samples outside them, found before they are clamped)
        // and where the player will slow the motion to the velocity limit, starting from home
        // (the player clamps as it goes, so it reads the motion before the clamp): the two
        // passes run side by side, each over every sample of a long motion.
        let home = self.robot.home_pose();
        let (slowed, clamps, (balance, balance_marks)) = std::thread::scope(|scope| {
            let balance = scope.spawn(|| crate::balance::judge(&motion, &self.robot));
            let timing = scope.spawn(|| {
                let n = motion.frames();
                Frames::slowed(&motion, &self.robot, &home).map(|frames| {
                    let mut sent: Vec<usize> =
                        frames.into_iter().map(|i| wire::sent_index(i, n)).collect();
                    sent.dedup();
                    sent
                })
            });
            let clamps = self.cuts(&motion);
            (
                timing.join().expect("the timing pass does not panic"),
                clamps,
                balance.join().expect("the balance pass does not panic"),
            )
        });
        let report = self.robot.clamp(&mut motion);
        let (slowed, play_error) = match slowed {
            Ok(slowed) => (slowed, None),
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
            balance: balance_marks,
            pose_balance: None,
            chain_ms,
            server_ms,
            after: 0,
            compare: None,
            input_seq: 0,
            layout: Layout {
                channels: Vec::new(),
                frames: 0,
                source_frames: 0,
                duration_s: 0.0,
            },
        };
        self.result = Some(motion);
        self.balance = balance;
        if std::mem::take(&mut self.motion_edited)
            && let Some(frame) = self.motion_frame()
        {
            self.send_binary(None, frame);
        }
        self.run_compare();
        // Each tab gets the channels plotted and its own figure: the poses at its cursor.
        let picks = self.picks();
        let ids: Vec<u64> = self.tabs.keys().copied().collect();
        for id in ids {
            let Some(motion) = &self.result else { return };
            let (mut numbers, layout) = signals(motion, Some(&picks));
            let (points, after, compare) = self.poses(id);
            let header = RunResult {
                after,
                compare,
                pose_balance: self.pose_balance(id),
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

    /// Per joint channel of `motion`, where its samples are outside the joint's limits (as
    /// indices among what is sent of it: a long signal's plot columns holding such a sample).
    fn cuts(&self, motion: &Motion) -> BTreeMap<String, Vec<usize>> {
        let n = motion.frames();
        let columns = wire::columns(n);
        let mut clamps = BTreeMap::new();
        for c in &motion.channels {
            let Some(joint) = self.robot.joint(&c.name) else {
                continue;
            };
            let outside = |part: &[f32]| {
                let (lo, hi) = adverb_motion::extent(part);
                lo < joint.min || hi > joint.max
            };
            if !outside(&c.samples) {
                continue;
            }
            let cut: Vec<usize> = match &columns {
                Some(cols) => (0..cols.len())
                    .filter(|&k| outside(&c.samples[cols[k].clone()]))
                    .map(|k| 2 * k)
                    .collect(),
                None => (0..n).filter(|&i| outside(&c.samples[i..=i])).collect(),
            };
            clamps.insert(c.name.clone(), cut);
        }
        clamps
    }

    /// What the motion after the first `n` stages depends on: the motion on the bench (which
    /// load of it) and those stages as the editor holds them.
    fn prefix_key(&self, n: usize) -> String {
        let upstream = &self.editor.chain[..n.min(self.editor.chain.len())];
        json!({"motion": self.motion_loads, "stages": upstream}).to_string()
    }

    /// The id of `effect`'s band gains, if its spec has a parameter of that role.
    fn band_gains(&self, effect: &str) -> Option<String> {
        let spec = self.effects.spec(effect)?;
        Some(spec.param_with(Role::BandGains)?.id.clone())
    }

    /// Everything the bands of stage `stage` for `channel` depend on within a motion: the
    /// stages before it, and its own parameters but the gains.
    fn bands_key(&self, stage: usize, channel: &str) -> String {
        let upstream = &self.editor.chain[..stage.min(self.editor.chain.len())];
        let own = self.editor.chain.get(stage).map(|s| {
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
        let edit = self.editor.chain.get(stage).ok_or("no such stage")?;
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
        // A long signal's bands are sent as its plot columns' extremes, as its signals are.
        let columns = wire::columns(single.frames());
        let sent = |series: &[f32]| match &columns {
            Some(cols) => wire::extremes(series, cols),
            None => series.to_vec(),
        };
        let coarse = run(vec![0.0; bands])?;
        let mut numbers = sent(&coarse);
        for k in 0..bands {
            let mut gains = vec![0.0; bands];
            gains[k] = 1.0;
            let with = run(gains)?;
            let band: Vec<f32> = with.iter().zip(&coarse).map(|(a, b)| a - b).collect();
            numbers.extend(sent(&band));
        }
        let times: Vec<f32> = single.start_times().iter().map(|&t| t as f32).collect();
        let times = match &columns {
            Some(cols) => wire::column_times(&times, cols),
            None => times,
        };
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

    /// The result as a file of `format`: its name, its text, and what the format lost of its
    /// timing, if anything.
    fn export(&self, format: &str) -> Result<(String, String, Option<String>), String> {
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
            Format::Bvh => {
                let skeleton = loaded
                    .skeleton
                    .as_ref()
                    .ok_or("BVH export needs a BVH motion on the bench (its hierarchy)")?;
                formats::bvh::write(skeleton, motion, path).map_err(|e| e.to_string())?
            }
            f => self.motion_text(motion, f, path)?,
        };
        let lost = formats::timing_lost(motion, &text, format, &self.robot);
        Ok((file, text, lost))
    }

    /// `motion` as a file of `format` (not BVH, which needs a hierarchy); `path` names it in
    /// errors.
    fn motion_text(&self, motion: &Motion, format: Format, path: &Path) -> Result<String, String> {
        match format {
            Format::Csv => Ok(formats::csv::write(motion)),
            Format::H2h => formats::h2h::write(motion, &self.robot, path),
            Format::Scr => {
                formats::scr::write(motion, &self.robot, formats::scr::ScrForm::Stream, path)
            }
            Format::Bvh => return Err("a BVH file needs a hierarchy".into()),
        }
        .map_err(|e| e.to_string())
    }

    // ----- the robot -----

    fn play(&mut self) -> Result<(), String> {
        let motion = self.result.clone().ok_or("nothing to play yet")?;
        self.played = motion.start_times();
        self.next_cue += 1;
        self.playing = PlayStatus {
            id: self.next_cue,
            state: PlayState::Waiting,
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

    fn home(&mut self) -> Result<(), String> {
        self.chat.performer().home(4);
        self.playing.state = PlayState::Homing;
        self.playing.note = "going home".into();
        self.homing = None;
        self.send_playing();
        Ok(())
    }

    /// The performer's events, as one play status: what the page shows is never two states.
    fn poll_robot(&mut self) {
        if let Some(at) = self.homing
            && Instant::now() >= at
        {
            self.homing = None;
            self.playing.state = PlayState::Home;
            self.playing.note = "home reached".into();
            self.send_playing();
        }
        let events = self.chat.performer().events();
        if events.is_empty() {
            return;
        }
        for e in &events {
            let p = &mut self.playing;
            match e {
                Event::Started { id, frames, .. } => {
                    *p = PlayStatus {
                        id: *id,
                        state: PlayState::Playing,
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
                    if p.id != *id {
                        *p = PlayStatus {
                            id: *id,
                            ..PlayStatus::default()
                        };
                    }
                    p.state = PlayState::Playing;
                    p.sent = *sent;
                    p.frames = *frames;
                    p.late_ms = late_ms;
                    p.worst_late_ms = p.worst_late_ms.max(late_ms);
                }
                Event::Finished {
                    id,
                    sent,
                    interrupted,
                } if *id == p.id => {
                    p.sent = *sent;
                    if *interrupted {
                        if p.state != PlayState::Stopped {
                            p.note = "interrupted (pose held)".into();
                        }
                        p.state = PlayState::Stopped;
                    } else {
                        p.state = PlayState::Done;
                    }
                }
                Event::Skipped { id, .. } if *id == p.id => p.state = PlayState::Refused,
                Event::Homing { arrives_in } => {
                    self.homing = Some(Instant::now() + *arrives_in);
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
        let studio = self.playing.id > STUDIO_CUES;
        let status = PlayStatus {
            studio,
            t: studio
                .then(|| self.playing.sent.checked_sub(1))
                .flatten()
                .and_then(|k| self.played.get(k).copied()),
            ..self.playing.clone()
        };
        self.send_all(&ServerMessage::Play(status));
    }

    // ----- the conversation -----

    fn say(&mut self, text: &str) -> Result<(), String> {
        adverb_chat::check_line(text)?;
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
                line.chain = Some(chain_text(&r.chain, " → ", self.effects));
                opened = Some((motion.clone(), r.chain.clone()));
            }
        }
        // The chosen motion and chain join the list beside the user's work, never over it,
        // as the robot plays them: with every joint a posture stage names, as the conversation
        // started it. The line says its name; opening it is the user's choice.
        if let Some((motion, chain)) = opened {
            match self.robot.basic_motion(&motion) {
                Ok(mut m) => {
                    if let Ok(built) = build_chain(&chain, &self.chat.rules().path, self.effects) {
                        built.widen_postures(&mut m, &self.robot);
                    }
                    // Each turn's own entry, so every line's button opens what that turn chose.
                    let name = format!("chat {}: {motion}", self.turns.len());
                    let stages: Vec<EditStage> = chain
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
                    let loaded = Loaded {
                        motion: m,
                        skeleton: None,
                        warnings: Vec::new(),
                    };
                    self.keep_conversation_motion(&name, &loaded.motion, &stages);
                    self.add_entry(name.clone(), "conversation", loaded, Some(stages));
                    self.forget_old_conversation_entries();
                    line.opened = Some(name);
                }
                Err(e) => line.notes.push(e.to_string()),
            }
        }
        if self.chat_log.len() == adverb_limits::MAX_SHOWN_LINES {
            self.chat_log.pop_front();
        }
        self.chat_log.push_back(line.clone());
        self.send_all(&self.mood(Some(line)));
        self.save_soon();
        Ok(())
    }

    /// Keeps the newest [`CONVERSATION_ENTRIES`] of the conversation's motions in the list
    /// (and the autosave); one on the bench stays.
    fn forget_old_conversation_entries(&mut self) {
        let current = self.editor.motion.clone();
        let names: Vec<String> = self
            .entries
            .iter()
            .filter(|e| e.origin == "conversation" && Some(&e.name) != current.as_ref())
            .map(|e| e.name.clone())
            .collect();
        let old = names.len().saturating_sub(CONVERSATION_ENTRIES);
        let gone = &names[..old];
        if gone.is_empty() {
            return;
        }
        self.entries.retain(|e| !gone.contains(&e.name));
        if let Some(a) = &mut self.autosave {
            a.entries.retain(|e| !gone.contains(&e.name));
        }
        self.send_all(&self.catalog());
    }

    fn mood(&self, line: Option<ChatLine>) -> ServerMessage {
        let (state, region, bpm) = self.chat.state();
        let rules = self.chat.rules();
        // A new tab gets the whole conversation; a turn, only its own line.
        let log = line
            .is_none()
            .then(|| self.chat_log.iter().cloned().collect());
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

    fn rules_message(&self, saved: Option<String>, by: Option<u64>) -> ServerMessage {
        ServerMessage::Rules {
            text: self.editor.rules.clone(),
            path: self.folders.rules.as_ref().map(|p| p.display().to_string()),
            error: self.rules_error.as_ref().map(|(line, message)| RulesError {
                line: *line,
                message: message.clone(),
            }),
            saved,
            applied: self.applied_rules.clone(),
            by,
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
            rules.check_robot(self.effects, &self.robot)?;
            Ok(rules)
        });
        let saved = match checked {
            Err(e) => {
                self.rules_error = Some((e.line, e.to_string()));
                None
            }
            Ok(rules) => {
                self.rules_error = None;
                self.applied_rules = text.clone();
                let warnings = rules.warnings.join("; ");
                self.chat.set_rules(rules);
                let mut said = match (&self.folders.rules, save) {
                    (Some(file), true) => {
                        match adverb_limits::write_atomic(file, text.as_bytes(), true) {
                            Ok(()) => format!(
                                "loaded and saved to {} (the previous file is {}.bak)",
                                file.display(),
                                file.display()
                            ),
                            Err(e) => format!(
                                "loaded, but NOT saved: {}: {e} (the file is as it was)",
                                file.display()
                            ),
                        }
                    }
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
        self.editor.rules = text;
        self.send_all(&self.rules_message(saved, None));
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

/// The frame of `m` under time `t`: arithmetic at an even rate, a search among keyframes.
/// `key 3` or `3 keys`, for history labels.
fn keys_label(frames: &[usize]) -> String {
    match frames {
        [one] => format!("key {}", one + 1),
        many => format!("{} keys", many.len()),
    }
}

fn frame_at(m: &Motion, t: f64) -> usize {
    let last = m.frames().saturating_sub(1);
    match m.durations {
        None => ((t.max(0.0) * m.rate_hz).floor() as usize).min(last),
        Some(_) => m
            .start_times()
            .partition_point(|&s| s <= t)
            .saturating_sub(1),
    }
}

/// The start time of each frame of `m` in `frames`, as `f32`: arithmetic at an even rate.
fn times_of(m: &Motion, frames: impl Iterator<Item = usize>) -> Vec<f32> {
    match m.durations {
        None => frames.map(|i| (i as f64 / m.rate_hz) as f32).collect(),
        Some(_) => {
            let starts = m.start_times();
            frames.map(|i| starts[i] as f32).collect()
        }
    }
}

/// The `n` channels of `m` that move the most (largest range first).
fn moving(m: &Motion, n: usize) -> Vec<String> {
    let range = |c: &adverb_motion::Channel| {
        let (lo, hi) = c.extent();
        hi - lo
    };
    let mut by_range: Vec<&adverb_motion::Channel> = m.channels.iter().collect();
    by_range.sort_by(|a, b| range(b).total_cmp(&range(a)));
    let mut picked: Vec<String> = by_range.iter().take(n).map(|c| c.name.clone()).collect();
    // In the motion's own order, as the plots list them.
    picked.sort_by_key(|name| m.channels.iter().position(|c| &c.name == name));
    picked
}

/// A motion's samples, channel after channel (only `only`'s, when given), then its frame
/// start times; and the layout the page reads them by.
fn signals(m: &Motion, only: Option<&[String]>) -> (Vec<f32>, Layout) {
    let channels: Vec<&adverb_motion::Channel> = m
        .channels
        .iter()
        .filter(|c| only.is_none_or(|names| names.contains(&c.name)))
        .collect();
    let columns = wire::columns(m.frames());
    let mut numbers = Vec::new();
    for c in &channels {
        match &columns {
            Some(cols) => numbers.extend(wire::extremes(&c.samples, cols)),
            None => numbers.extend_from_slice(&c.samples),
        }
    }
    match &columns {
        Some(cols) => numbers.extend(times_of(m, cols.iter().flat_map(|r| [r.start, r.end - 1]))),
        None => numbers.extend(times_of(m, 0..m.frames())),
    }
    let layout = Layout {
        channels: channels.iter().map(|c| c.name.clone()).collect(),
        frames: columns.as_ref().map_or(m.frames(), |c| 2 * c.len()),
        source_frames: m.frames(),
        duration_s: formats::duration_s(m),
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

    fn session(effects: &Effects) -> Session<'_> {
        session_in(effects, Folders::default())
    }

    fn session_in(effects: &Effects, folders: Folders) -> Session<'_> {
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
        Session::new(effects, robot, chat, folders, String::new(), None)
    }

    /// The headers of the messages waiting for a tab (binary frames decoded).
    fn drain(rx: &mut crate::outbox::Inbox) -> Vec<Json> {
        let mut out = Vec::new();
        while let Some(m) = rx.try_recv() {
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
        let (tx, mut rx) = crate::outbox::queue();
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
    fn cuts_mark_the_sent_values_whose_frames_are_outside_the_limits() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let s = session(&effects);
        let elbow = s.robot.joint("right_elbow").unwrap().clone();
        for n in [50, 10_001] {
            let mut samples = vec![90.0f32; n];
            for &i in &[3, n / 2, n / 2 + 1, n - 1] {
                samples[i] = elbow.max + 5.0;
            }
            samples[7] = elbow.min - 1.0;
            let motion = Motion::new(
                20.0,
                vec![
                    adverb_motion::Channel::new("right_elbow", samples.clone()),
                    adverb_motion::Channel::new("left_elbow", vec![90.0; n]),
                ],
            );
            // Frame by frame, as the page indexes what it is sent.
            let mut want: Vec<usize> = (0..n)
                .filter(|&i| !(elbow.min..=elbow.max).contains(&samples[i]))
                .map(|i| wire::sent_index(i, n))
                .collect();
            want.dedup();
            let cuts = s.cuts(&motion);
            assert_eq!(
                cuts.keys().collect::<Vec<_>>(),
                ["right_elbow"],
                "{n} frames"
            );
            assert_eq!(cuts["right_elbow"], want, "{n} frames");
        }
    }

    #[test]
    fn bands_are_sent_again_only_when_the_stage_input_changes() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, mut rx) = crate::outbox::queue();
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
        let (tx, _rx) = crate::outbox::queue();
        s.handle(Request::Open(1, tx));
        say(&mut s, json!({"op": "open", "name": "greet"}));
        say(&mut s, json!({"op": "add", "effect": "resample"}));
        say(&mut s, json!({"op": "say", "text": "SET MOOD TIRED"}));
        say(&mut s, json!({"op": "say", "text": "what is your name"}));
        // The user's work stays on the bench; the conversation's motion waits in the list.
        assert_eq!(s.editor.motion.as_deref(), Some("greet"));
        assert_eq!(s.editor.chain.len(), 1);
        assert_eq!(
            s.chat_log.back().unwrap().opened.as_deref(),
            Some("chat 2: flap-arms")
        );
        say(&mut s, json!({"op": "open", "name": "chat 2: flap-arms"}));
        let (name, loaded) = s.current.as_ref().unwrap();
        assert_eq!(name, "chat 2: flap-arms");
        let posture = s
            .editor
            .chain
            .iter()
            .find(|st| st.effect == "posture")
            .unwrap();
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
        // Every turn's motion has its own entry, and the list keeps the newest 20 of them.
        for _ in 0..25 {
            say(&mut s, json!({"op": "say", "text": "what is your name"}));
        }
        let kept = s
            .entries
            .iter()
            .filter(|e| e.origin == "conversation")
            .count();
        assert_eq!(
            kept,
            CONVERSATION_ENTRIES + 1,
            "20, and the one on the bench"
        );
        // One undo brings the user's work back.
        say(&mut s, json!({"op": "undo"}));
        assert_eq!(s.editor.motion.as_deref(), Some("greet"));
        assert_eq!(s.editor.chain[0].effect, "resample");
    }

    #[test]
    fn every_edit_can_be_undone_and_redone_and_a_drag_is_one_step() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, mut rx) = crate::outbox::queue();
        s.handle(Request::Open(1, tx));
        let start = s.editor.clone();
        let edits = [
            json!({"op": "open", "name": "wave-right-arm"}),
            json!({"op": "add", "effect": "kb-interp"}),
            json!({"op": "add", "effect": "resample"}),
            json!({"op": "move", "stage": 1, "to": 0}),
            json!({"op": "bypass", "stage": 0}),
            json!({"op": "channels", "names": ["neck"]}),
            json!({"op": "rules-edit", "text": "# mine", "gesture": 1}),
        ];
        let mut states = vec![start.clone()];
        for e in &edits {
            say(&mut s, e.clone());
            states.push(s.editor.clone());
        }
        // A drag of 30 steps is one step.
        for k in 0..30 {
            let v = 0.01 * f64::from(k);
            say(
                &mut s,
                json!({"op": "set", "stage": 1, "param": "tension", "value": v, "gesture": 7}),
            );
        }
        states.push(s.editor.clone());
        assert_eq!(s.history.labels().0.len(), edits.len() + 1);
        for want in states.iter().rev().skip(1) {
            say(&mut s, json!({"op": "undo"}));
            assert_eq!(&s.editor, want);
        }
        let e = s.message(1, ClientMessage::Undo).unwrap_err();
        assert_eq!(e, "nothing to undo");
        for want in states.iter().skip(1) {
            say(&mut s, json!({"op": "redo"}));
            assert_eq!(&s.editor, want);
        }
        // Every tab is told the history, and what an undo did.
        say(&mut s, json!({"op": "undo"}));
        let history = drain(&mut rx)
            .into_iter()
            .rfind(|m| m["type"] == "history")
            .unwrap();
        assert_eq!(history["did"], json!("undid: tension of 2. kb-interp"));
    }

    #[test]
    fn a_restarted_session_has_its_motion_chain_uploads_history_and_log() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let tmp = tempfile::tempdir().unwrap();
        let folders = Folders {
            autosave: Some(tmp.path().join("studio")),
            ..Folders::default()
        };
        let mut s = session_in(&effects, folders.clone());
        let (tx, _rx) = crate::outbox::queue();
        s.handle(Request::Open(1, tx));
        let (answer, _) = tokio::sync::oneshot::channel();
        s.handle(Request::Upload(Upload {
            name: "mine.csv".into(),
            format: None,
            text: "# rate_hz: 10\nneck,left_elbow\n90,90\n100,80\n95,85\n".into(),
            answer,
        }));
        say(&mut s, json!({"op": "add", "effect": "kb-interp"}));
        say(
            &mut s,
            json!({"op": "set", "stage": 0, "param": "tension", "value": 0.5}),
        );
        say(&mut s, json!({"op": "select", "stage": 0}));
        say(&mut s, json!({"op": "say", "text": "hello"}));
        say(&mut s, json!({"op": "say", "text": "SET MOOD TIRED"}));
        let mood = s.chat.state().0.clone();
        let editor = s.editor.clone();
        let labels = s.history.labels();
        drop(s.close());

        let mut again = session_in(&effects, folders);
        assert_eq!(again.editor, editor);
        assert_eq!(again.history.labels(), labels);
        assert_eq!(again.chat_log.len(), 2);
        assert_eq!(
            again.chat.state().0,
            &mood,
            "the robot's mood and physical state"
        );
        assert_eq!(again.current.as_ref().unwrap().0, "mine.csv");
        let restored = again.restored.clone().unwrap();
        assert!(
            restored.contains("mine.csv, 1 stages, 3 steps to undo"),
            "{restored}"
        );
        // The history goes on where it was: undo the tension, then the stage.
        again.message(1, ClientMessage::Undo).unwrap();
        assert_eq!(again.editor.chain[0].params["tension"], json!(0.0));
    }

    #[test]
    fn a_drag_on_a_later_stage_starts_from_the_kept_output_and_gets_the_same_result() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, _rx) = crate::outbox::queue();
        s.handle(Request::Open(1, tx));
        for m in [
            json!({"op": "open", "name": "wave-right-arm"}),
            json!({"op": "add", "effect": "kb-interp"}),
            json!({"op": "add", "effect": "multires"}),
            json!({"op": "add", "effect": "posture"}),
            json!({"op": "set", "stage": 2, "param": "posture", "value": "tired"}),
        ] {
            say(&mut s, m);
        }
        let fresh = |s: &mut Session<'_>| {
            let kept = s.prefix.take();
            let keys = std::mem::take(&mut s.last_keys);
            s.rerun();
            let result = s.result.clone().unwrap();
            s.prefix = kept;
            s.last_keys = keys;
            result
        };
        for (stage, param, value) in [
            (2, "weight", json!(0.3)),
            (2, "weight", json!(0.6)),
            (1, "gains", json!([1.0, 2.0, 0.5])),
            (2, "weight", json!(0.9)),
            (0, "tension", json!(0.5)),
            (2, "weight", json!(0.1)),
        ] {
            say(
                &mut s,
                json!({"op": "set", "stage": stage, "param": param, "value": value}),
            );
            let kept = s.result.clone().unwrap();
            assert!(s.prefix.is_some());
            assert_eq!(kept, fresh(&mut s), "after {param} of stage {stage}");
        }
        // The drag on the posture started after the multires: the kept output is stage 2's input.
        assert_eq!(s.prefix.as_ref().unwrap().stages, 2);
    }

    #[test]
    fn the_posture_parameter_takes_no_path() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (out, _inbox) = crate::outbox::queue();
        s.handle(Request::Open(1, out));
        say(&mut s, json!({"op": "add", "effect": "posture"}));
        let secret = tempfile::NamedTempFile::with_suffix(".csv").unwrap();
        std::fs::write(secret.path(), "password\nhunter2\n").unwrap();
        let path = secret.path().display().to_string();
        say(
            &mut s,
            json!({"op": "set", "stage": 0, "param": "posture", "value": path}),
        );
        let e = s.build(&s.editor.chain[0]).unwrap_err();
        assert!(e.contains("never a path"), "{e}");
        assert!(!e.contains("hunter2") && !e.contains("password"), "{e}");
        // A bundled name works, and so does an uploaded one-frame motion.
        say(
            &mut s,
            json!({"op": "set", "stage": 0, "param": "posture", "value": "tired"}),
        );
        assert_eq!(s.build(&s.editor.chain[0]).unwrap().postures.len(), 1);
        let (tx, _rx) = tokio::sync::oneshot::channel();
        s.handle(Request::Upload(Upload {
            name: "slouch.csv".into(),
            format: None,
            text: "neck,left_knee\n70,133\n".into(),
            answer: tx,
        }));
        say(
            &mut s,
            json!({"op": "set", "stage": 0, "param": "posture", "value": "slouch.csv"}),
        );
        let built = s.build(&s.editor.chain[0]).unwrap();
        assert_eq!(built.postures[0].1.angles.len(), 2);
    }

    #[test]
    fn a_saved_chain_is_the_chain_file_apply_reads() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, mut rx) = crate::outbox::queue();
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
        assert_eq!(s.editor.chain.len(), 3);
        assert_eq!(s.editor.chain[1].params["gains"], json!([1.0, 1.5, 0.5]));
    }

    /// One data folder for the saves of this test binary (`adverb_limits::data_dir` is the
    /// process's).
    fn test_data() -> PathBuf {
        static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
        let dir = DIR
            .get_or_init(|| tempfile::tempdir().unwrap())
            .path()
            .to_path_buf();
        adverb_limits::set_data_dir(dir.clone());
        dir
    }

    fn samples(s: &Session<'_>, channel: &str) -> Vec<f32> {
        let (_, loaded) = s.current.as_ref().unwrap();
        loaded.motion.channel(channel).unwrap().samples.clone()
    }

    #[test]
    fn a_key_dragged_in_value_and_time_is_one_step_and_undo_brings_back_the_verb() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, mut rx) = crate::outbox::queue();
        s.handle(Request::Open(1, tx));
        say(&mut s, json!({"op": "open", "name": "wave-right-arm"}));
        say(&mut s, json!({"op": "add", "effect": "kb-interp"}));
        let before = samples(&s, "right_elbow");
        let steps = s.history.labels().0.len();
        // A drag of key 3 (index 2): its value and its time, 20 moves of one gesture.
        for k in 0..20 {
            let v = 60.0 - f64::from(k);
            let t = 0.5 + 0.005 * f64::from(k);
            say(
                &mut s,
                json!({"op": "key", "frame": 2, "values": {"right_elbow": v}, "t": t,
                       "seq": k, "gesture": 3}),
            );
        }
        assert_eq!(s.history.labels().0.len(), steps + 1);
        let after = samples(&s, "right_elbow");
        assert_eq!(after[2], 41.0);
        let (_, loaded) = s.current.as_ref().unwrap();
        let starts = loaded.motion.start_times();
        assert!((starts[2] - 0.595).abs() < 1e-6, "{starts:?}");
        assert!(
            (starts[3] - 0.75).abs() < 1e-6,
            "the next key stays: {starts:?}"
        );
        // The edited motion was sent once with its result, and the result runs on it.
        let sent = drain(&mut rx);
        assert!(
            sent.iter()
                .any(|m| m["type"] == "motion" && m["edited"] == json!(true))
        );
        assert!(sent.iter().any(|m| m["type"] == "result"));
        say(&mut s, json!({"op": "undo"}));
        assert_eq!(samples(&s, "right_elbow"), before);
        say(&mut s, json!({"op": "redo"}));
        assert_eq!(samples(&s, "right_elbow"), after);
        // Add, delete and mirror are steps of their own too.
        say(&mut s, json!({"op": "key-add", "t": 0.1}));
        assert_eq!(samples(&s, "right_elbow").len(), 12);
        say(&mut s, json!({"op": "key-delete", "frames": [1]}));
        assert_eq!(samples(&s, "right_elbow"), after);
        assert_eq!(s.history.labels().0.len(), steps + 3);
        say(&mut s, json!({"op": "revert"}));
        assert_eq!(samples(&s, "right_elbow"), before);
        assert!(!s.editor.edits.contains_key("wave-right-arm"));
    }

    #[test]
    fn a_key_held_at_its_joints_limit_is_still_answered_with_a_result() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, mut rx) = crate::outbox::queue();
        s.handle(Request::Open(1, tx));
        say(&mut s, json!({"op": "open", "name": "wave-right-arm"}));
        let max = f64::from(s.robot.joint("right_elbow").unwrap().max);
        let past = json!({"right_elbow": max + 40.0});
        say(
            &mut s,
            json!({"op": "key", "frame": 2, "values": past, "seq": 1, "gesture": 1}),
        );
        assert_eq!(samples(&s, "right_elbow")[2], max as f32);
        drain(&mut rx);
        s.dirty = false; // as the serving loop leaves it once it ran the chain
        // Further past the limit the key stays where it is, and the move still gets its
        // answer: the page's input waits for one.
        s.handle(message(
            json!({"op": "key", "frame": 2, "values": {"right_elbow": max + 60.0}, "seq": 2, "gesture": 1}),
        ));
        assert!(s.dirty, "a move that changes nothing is answered");
        s.rerun();
        let sent = drain(&mut rx);
        let result = sent.iter().find(|m| m["type"] == "result").unwrap();
        assert_eq!(result["input_seq"], json!(2));
        assert_eq!(result["by"], json!(1));
        assert!(
            !sent.iter().any(|m| m["type"] == "motion"),
            "the motion did not change: {sent:?}"
        );
    }

    #[test]
    fn the_wave_mirrored_is_a_wave_of_the_left_arm_and_twice_is_the_wave() {
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, _rx) = crate::outbox::queue();
        s.handle(Request::Open(1, tx));
        say(&mut s, json!({"op": "open", "name": "wave-right-arm"}));
        let elbow = samples(&s, "right_elbow");
        say(&mut s, json!({"op": "mirror", "side": "swap"}));
        // The KHR-1 mirrors each pair about 90: left = 180 - right; the right arm takes the
        // left's home (left shoulder rotation home 5 → right 175, …).
        let left: Vec<f32> = elbow.iter().map(|v| 180.0 - v).collect();
        assert_eq!(samples(&s, "left_elbow"), left);
        assert_eq!(samples(&s, "right_elbow"), vec![90.0; elbow.len()]);
        say(&mut s, json!({"op": "mirror", "side": "swap"}));
        assert_eq!(samples(&s, "right_elbow"), elbow);
        // Copying the right arm to the left keeps the right as it is.
        say(&mut s, json!({"op": "mirror", "limb": "right_arm"}));
        assert_eq!(samples(&s, "right_elbow"), elbow);
        assert_eq!(samples(&s, "left_elbow"), left);
    }

    #[test]
    fn a_verb_a_posture_and_a_preset_are_saved_by_name_and_a_preset_is_compared() {
        let data = test_data();
        let (effects, _) = Effects::load(&LoadOptions::default());
        let mut s = session(&effects);
        let (tx, mut rx) = crate::outbox::queue();
        s.handle(Request::Open(1, tx));
        say(&mut s, json!({"op": "open", "name": "greet"}));
        say(
            &mut s,
            json!({"op": "key", "frame": 1, "values": {"neck": 70.0}}),
        );
        say(
            &mut s,
            json!({"op": "save-motion", "name": "my-greet", "format": "scr"}),
        );
        let csv = data.join("motions/my-greet.csv");
        let read = formats::basic_motion("my-greet").unwrap();
        assert_eq!(
            read.channel("neck").unwrap().samples[1],
            70.0,
            "{}",
            csv.display()
        );
        assert!(data.join("motions/my-greet.scr").is_file());
        assert!(s.entries.iter().any(|e| e.name == "my-greet"));
        // Not over a bundled name, nor over a save without force.
        let e = s.message(
            1,
            ClientMessage::SaveMotion {
                name: "greet".into(),
                format: None,
                force: false,
            },
        );
        assert!(e.unwrap_err().contains("bundled"));
        let e = s.message(
            1,
            ClientMessage::SaveMotion {
                name: "my-greet".into(),
                format: None,
                force: false,
            },
        );
        assert!(e.unwrap_err().contains("saved already"));
        // The pose at 0 s as a posture the posture effect finds by name.
        say(
            &mut s,
            json!({"op": "save-posture", "t": 0.0, "name": "my-start"}),
        );
        let p = Posture::resolve("my-start").unwrap();
        assert_eq!(p.angles.len(), s.robot.joints.len());
        // A preset of a chain, then compared: its result comes to every tab.
        say(&mut s, json!({"op": "add", "effect": "kb-interp"}));
        say(&mut s, json!({"op": "preset-save", "name": "take-1"}));
        assert!(data.join("presets/take-1.toml").is_file());
        say(
            &mut s,
            json!({"op": "set", "stage": 0, "param": "tension", "value": 0.5}),
        );
        say(&mut s, json!({"op": "compare", "preset": "take-1"}));
        let sent = drain(&mut rx);
        let compare = sent.iter().rfind(|m| m["type"] == "compare").unwrap();
        assert_eq!(compare["name"], json!("take-1"));
        assert!(compare["layout"]["frames"].as_u64().unwrap() > 0);
        let result = sent.iter().rfind(|m| m["type"] == "result").unwrap();
        assert!(result["compare"].as_u64().is_some());
        // Loading the preset is an edit: the tension back to take 1's.
        say(&mut s, json!({"op": "preset-load", "name": "take-1"}));
        assert_eq!(s.editor.chain[0].params["tension"], json!(0.0));
        say(
            &mut s,
            json!({"op": "preset-rename", "from": "take-1", "to": "take-2"}),
        );
        assert_eq!(s.editor.compare.as_deref(), Some("take-2"));
        say(&mut s, json!({"op": "preset-delete", "name": "take-2"}));
        assert_eq!(s.editor.compare, None);
    }
}
