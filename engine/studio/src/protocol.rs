//! Every message between the page and the studio, typed: what a tab sends
//! ([`ClientMessage`], `{"op": "<name>", …}`) and what it is sent ([`ServerMessage`],
//! `{"type": "<name>", …}`, as text or as the JSON header of a binary frame of signals). One
//! variant per message; the session has one small handler per client variant. The page lists
//! the same names once on its side (`OPS` and `HANDLERS` in `assets/app.js`), and a test here
//! checks the two lists agree.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value as Json;

use crate::keys::ClipKey;

/// What a tab asks of the session.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "op", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ClientMessage {
    /// Put a motion of the list on the bench.
    Open {
        name: String,
    },
    /// Insert a fresh stage of `effect` at `at` (the end when none).
    Add {
        effect: String,
        #[serde(default)]
        at: Option<usize>,
    },
    /// Remove stage `stage`.
    Remove {
        stage: usize,
    },
    /// Move stage `stage` to position `to`.
    Move {
        stage: usize,
        to: usize,
    },
    /// Bypass stage `stage` (toggle it when `bypass` is not given).
    Bypass {
        stage: usize,
        #[serde(default)]
        bypass: Option<bool>,
    },
    /// Set one parameter (`null`: back to its default). `seq` numbers the tab's inputs, so
    /// its latency marks pair with the result that answers them; the sets of one `gesture` (a
    /// drag, a number typed) are one step of the history.
    Set {
        stage: usize,
        param: String,
        #[serde(default)]
        value: Json,
        #[serde(default)]
        seq: Option<u64>,
        #[serde(default)]
        gesture: Option<u64>,
    },
    /// Every parameter of stage `stage` back to its default.
    Reset {
        stage: usize,
    },
    /// Select a stage (none: clear the selection).
    Select {
        #[serde(default)]
        stage: Option<usize>,
    },
    /// Replace the chain by a chain file's stages.
    LoadChain {
        text: String,
    },
    /// Undo the newest edit (of any tab: the history is the session's).
    Undo,
    /// Redo the newest undone edit.
    Redo,
    /// Ask for the chain as a chain file (answered by a download).
    SaveChain,
    /// Ask for the result in `format` (answered by a download).
    Export {
        format: String,
    },
    /// Ask for the multires bands of stage `stage`'s input, for one channel.
    Bands {
        stage: usize,
        channel: String,
    },
    /// Move this tab's timeline cursor to `t` seconds (answered by a pose).
    Pose {
        t: f64,
    },
    /// The channels plotted for the motion on the bench (every tab's results carry these).
    Channels {
        names: Vec<String>,
    },
    /// This tab took result `seq` off its socket.
    Ack {
        #[serde(default)]
        seq: Option<u64>,
    },
    /// Play the result on the robot.
    Play,
    /// Stop the robot where it is.
    Stop,
    /// Send the robot home.
    Home,
    /// A line to the robot's conversation.
    Say {
        text: String,
    },
    /// The rules editor's text changed (not applied): kept, shown in the other tabs, undoable;
    /// the edits of one `gesture` (typing without a pause) are one step.
    RulesEdit {
        text: String,
        #[serde(default)]
        gesture: Option<u64>,
    },
    /// Load `text` as the rules, and save it to the `--rules` file.
    RulesApply {
        text: String,
    },
    /// Read the `--rules` file again.
    RulesReload,
    /// Run one golden case, or all of them.
    Golden {
        #[serde(default)]
        case: Option<String>,
    },
    /// Set joint values of key `frame` of the motion on the bench and, with `t`, move it to
    /// `t` seconds (a drag in a plot, a pose editor's slider): one step per `gesture`.
    Key {
        frame: usize,
        #[serde(default)]
        values: BTreeMap<String, f64>,
        #[serde(default)]
        t: Option<f64>,
        #[serde(default)]
        seq: Option<u64>,
        #[serde(default)]
        gesture: Option<u64>,
    },
    /// Add a key at `t` seconds holding the motion's pose there with `values` over it (or set
    /// the key that starts at `t`): a pose editor's "set key".
    KeyAdd {
        t: f64,
        #[serde(default)]
        values: BTreeMap<String, f64>,
    },
    /// Delete keys.
    KeyDelete {
        frames: Vec<usize>,
    },
    /// Paste copied keys from `t` on.
    KeyPaste {
        t: f64,
        keys: Vec<ClipKey>,
    },
    /// Scale the time from key `from` to key `to` by `factor`.
    KeyStretch {
        from: usize,
        to: usize,
        factor: f64,
    },
    /// Set key `frame`'s speed byte and/or its duration (seconds).
    KeyTiming {
        frame: usize,
        #[serde(default)]
        speed: Option<u8>,
        #[serde(default)]
        duration_s: Option<f64>,
    },
    /// Mirror the motion left ↔ right as the robot profile's pairs say (`side`: the mirror
    /// effect's `swap`, `left-to-right`, `right-to-left`): only keys `frames` when given; with
    /// `limb`, copy that limb onto the other side (and `side` is ignored).
    Mirror {
        #[serde(default)]
        frames: Option<Vec<usize>>,
        #[serde(default = "swap")]
        side: String,
        #[serde(default)]
        limb: Option<String>,
    },
    /// Read the robot's pose from the boards into a key at `t`.
    Capture {
        t: f64,
    },
    /// Drop the edits of the motion on the bench: back to it as it was read.
    Revert,
    /// Start a new motion of one key: the pose at `t` of the motion on the bench (home
    /// without one).
    NewMotion {
        #[serde(default)]
        t: Option<f64>,
    },
    /// Save the motion on the bench (the edited verb) by name in the data folder's motions,
    /// as adverb CSV (known by that name to the rules, `chat` and the CLI) and, when `format`
    /// says, also as `.scr` or Heart-to-Heart beside it.
    SaveMotion {
        name: String,
        #[serde(default)]
        format: Option<String>,
        #[serde(default)]
        force: bool,
    },
    /// Save the pose at `t` as a named posture (for the posture effect and the rules).
    SavePosture {
        t: f64,
        name: String,
        #[serde(default)]
        force: bool,
    },
    /// Save the chain as preset `name` (the data folder's `presets/`).
    PresetSave {
        name: String,
        #[serde(default)]
        force: bool,
    },
    /// Replace the chain by preset `name`.
    PresetLoad {
        name: String,
    },
    PresetRename {
        from: String,
        to: String,
        #[serde(default)]
        force: bool,
    },
    PresetDelete {
        name: String,
    },
    /// Compare the chain with preset `preset` on the same motion (none: stop comparing).
    Compare {
        #[serde(default)]
        preset: Option<String>,
    },
}

fn swap() -> String {
    "swap".into()
}

/// What the session tells a tab.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum ServerMessage {
    /// Everything a new tab needs first.
    Hello(Hello),
    /// The motions to pick from, and the one on the bench.
    Catalog {
        motions: Vec<CatalogEntry>,
        current: Option<String>,
    },
    /// The bench's motion (a binary frame: its signals, then its frame times).
    Motion {
        name: String,
        rate_hz: f64,
        keyframes: bool,
        bvh: bool,
        warnings: Vec<String>,
        layout: Layout,
        /// Why its keys cannot be edited (too many frames), if they cannot.
        not_editable: Option<String>,
        /// Whether it differs from the motion as it was read.
        edited: bool,
        /// Each key's speed byte, when it has them.
        speed: Option<Vec<u8>>,
    },
    /// The chain as the editor holds it, and the channels plotted; `by` is the tab whose edit
    /// it answers.
    Chain {
        by: Option<u64>,
        selected: Option<usize>,
        stages: Vec<EditStage>,
        picks: Vec<String>,
    },
    /// The session's history: the steps that can be undone and redone (oldest first), `by`
    /// the tab whose edit added one, `did` what an undo or redo just did.
    History {
        undo: Vec<String>,
        redo: Vec<String>,
        by: Option<u64>,
        did: Option<String>,
    },
    /// The chain's result (a binary frame: the tab's channels, frame times, then its figure).
    Result(Box<RunResult>),
    /// A stage input's bands for one channel (a binary frame: the coarsest level, each band,
    /// the frame times).
    Bands {
        stage: usize,
        channel: String,
        bands: usize,
        frames: usize,
    },
    /// The figure at the tab's cursor (a binary frame: the result's points, then the
    /// original's from index `after`, then the compared preset's from index `compare`).
    Pose {
        t: f64,
        after: usize,
        compare: Option<usize>,
        /// The result's balance at that frame, on a robot with masses and soles.
        balance: Option<PoseBalance>,
    },
    /// The robot's play, as far as it has gone.
    Play(PlayStatus),
    /// The conversation's state, and its newest line (or, for a new tab, its whole log).
    Mood(Box<Mood>),
    /// The rules in the editor, their load error and what saving did; `by` the tab whose
    /// typing it echoes (that tab keeps its own text).
    Rules {
        text: String,
        path: Option<String>,
        error: Option<RulesError>,
        saved: Option<String>,
        /// The text the conversation uses (the last applied).
        applied: String,
        by: Option<u64>,
    },
    /// The golden cases there are.
    GoldenList {
        dir: Option<String>,
        cases: Vec<String>,
    },
    /// One golden case's outcome (a binary frame: for a mismatch, each channel's expected
    /// then actual samples).
    GoldenResult {
        case: String,
        passed: bool,
        message: Option<String>,
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        channels: Vec<GoldenChannel>,
    },
    /// A file for the browser to save, and what its format could not keep, if anything.
    Download {
        name: String,
        text: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lost: Option<String>,
    },
    /// A message that could not be carried out.
    Error { message: String },
    /// The saved chain presets, and the one compared with (if any).
    Presets {
        names: Vec<String>,
        dir: String,
        compare: Option<String>,
    },
    /// The compared preset's result (a binary frame: the tab's channels, then frame times);
    /// none: not comparing.
    Compare {
        name: Option<String>,
        errors: Vec<StageError>,
        layout: Layout,
    },
    /// Something the studio did that the user should hear of (a file saved, a pose captured).
    Done { message: String },
}

/// What the studio made of an upload (`POST /upload`): the file, and why it was not read
/// (with the line), or nothing when it went on the bench.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UploadAnswer {
    pub file: String,
    pub line: Option<usize>,
    pub message: Option<String>,
}

/// The first message a tab gets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    /// This tab's number.
    pub you: u64,
    pub robot: String,
    pub port: String,
    /// Every loaded effect's spec, as the page builds controls from it.
    pub effects: Vec<EffectInfo>,
    pub joints: Vec<JointInfo>,
    pub body: Option<BodyInfo>,
    /// The bundled postures' names.
    pub postures: Vec<String>,
    pub formats: Vec<FormatInfo>,
    /// The parameter types the page must have a control for.
    pub param_types: Vec<String>,
    /// The largest upload, bytes, and the longest line to the robot, bytes: the page checks
    /// both before it sends.
    pub upload_limit: usize,
    pub line_limit: usize,
    /// What the studio restored from its autosave when it started, in words.
    pub restored: Option<String>,
    /// The servo's step, degrees, that key values snap to (the RCB-1 takes whole degrees).
    pub snap_deg: Option<f64>,
}

/// An effect's spec, for the page.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffectInfo {
    pub id: String,
    pub name: String,
    pub description: String,
    pub qualities: Vec<String>,
    pub params: Vec<ParamInfo>,
}

/// A parameter's spec, for the page: `kind` has `type` (the spec's type name) and the type's
/// bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamInfo {
    pub id: String,
    pub kind: Json,
    pub default: Json,
    pub unit: String,
    pub doc: String,
    pub range: String,
    /// The parameter the host fills from this one, if any.
    pub fills: Option<String>,
    /// What the parameter is for, when its spec says (`band-gains`, `posture`, …).
    pub role: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointInfo {
    pub name: String,
    pub min: f32,
    pub max: f32,
    pub home: f32,
    /// The limb of the figure it moves (its kinematics), if any.
    pub limb: Option<String>,
    /// Its mirror partner and side (`left`, `centre`, `right`), from the profile's pairs.
    pub mirror: Option<String>,
    pub side: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyInfo {
    pub head_radius: f64,
    pub torso: Vec<String>,
    pub limbs: Vec<LimbInfo>,
    /// The figure's size against the KHR-1's (1), for the 3D view's camera distance.
    pub scale: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LimbInfo {
    pub name: String,
    /// How many points the limb's polyline has in a pose frame.
    pub points: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FormatInfo {
    pub name: String,
    pub summary: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CatalogEntry {
    pub name: String,
    /// `bundled`, the file's path, `upload` or `conversation`.
    pub origin: String,
}

/// How a binary frame's signals are laid out: `frames` samples per channel, channel after
/// channel, then their times. A motion of more frames than a plot can show comes as each
/// plot column's extremes ([`crate::wire::columns`]): then `frames` is what was sent and
/// `source_frames` how many the motion has.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    pub channels: Vec<String>,
    pub frames: usize,
    pub source_frames: usize,
    pub duration_s: f64,
}

/// A stage as the editor holds it: every parameter's value (defaults filled in), bypassed or
/// not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EditStage {
    pub effect: String,
    pub params: serde_json::Map<String, Json>,
    pub bypass: bool,
}

/// The header of a result frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub seq: u64,
    /// The tab whose edit caused the run.
    pub by: Option<u64>,
    pub rate_hz: f64,
    pub frames: usize,
    pub errors: Vec<StageError>,
    /// Per channel, the frames the joint limits cut.
    pub clamps: BTreeMap<String, Vec<usize>>,
    /// What the joint limits did, in words.
    pub clamped: Option<String>,
    /// The frames the player will slow to the velocity limit.
    pub slowed: Vec<usize>,
    /// Why the result could not be played, if it cannot.
    pub play_error: Option<String>,
    /// Its balance as the robot plays it: the frames under the margin and the worst margins.
    pub balance: BalanceMarks,
    /// Its balance at the tab's cursor (the figure's frame), on a robot with masses and soles.
    pub pose_balance: Option<PoseBalance>,
    pub chain_ms: f64,
    pub server_ms: f64,
    /// Where the original's figure starts among the pose points.
    pub after: usize,
    /// Where the compared preset's figure starts among them, when comparing.
    pub compare: Option<usize>,
    /// The tab's last input this result answers.
    pub input_seq: u64,
    pub layout: Layout,
}

/// A result's balance for the timeline ([`crate::balance`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BalanceMarks {
    /// The frames (as sent) whose centre of mass or zero-moment point is under the robot's
    /// `min_margin_m`.
    pub below: Vec<usize>,
    /// The worst margins in words, or why balance is not checked.
    pub summary: String,
}

/// Balance at one frame, for the 3D view: on the floor, in the figure's frame (x forward, y
/// left), millimetres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseBalance {
    /// The support polygon's corners.
    pub polygon: Vec<[f64; 2]>,
    /// The centre of mass's projection.
    pub com: [f64; 2],
    /// The zero-moment point.
    pub zmp: [f64; 2],
    /// Each one's margin, millimetres (negative: outside, the robot falls).
    pub com_margin_mm: f64,
    pub zmp_margin_mm: f64,
    /// Under this margin the frame is marked, millimetres.
    pub min_margin_mm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageError {
    pub stage: usize,
    pub message: String,
}

/// Where a play on the robot is: one state, so the page never says two things at once.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlayState {
    /// Nothing played yet.
    #[default]
    Idle,
    /// Cued, not started (the robot is finishing something else).
    Waiting,
    Playing,
    /// Every frame sent.
    Done,
    /// Stopped or interrupted before the end (the pose held).
    Stopped,
    /// It could not be played (the note says why).
    Refused,
    /// Going home.
    Homing,
    /// Home reached.
    Home,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PlayStatus {
    pub id: u64,
    pub state: PlayState,
    pub sent: usize,
    pub frames: usize,
    pub late_ms: f64,
    pub worst_late_ms: f64,
    pub note: String,
    /// Whether the studio cued it (rather than the conversation).
    pub studio: bool,
    /// Where the last frame sent is on the result's timeline, seconds (the studio's plays):
    /// the page's cursor and figure follow it.
    pub t: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mood {
    pub emotion: String,
    pub intensity: f64,
    pub region: String,
    pub physical: String,
    pub bpm: f64,
    /// The rules' emotions, each with its regions and its colour.
    pub emotions: Vec<EmotionInfo>,
    pub turns: Vec<TurnPoint>,
    /// The turn this message answers.
    pub line: Option<ChatLine>,
    /// The whole conversation (to a new tab only).
    pub log: Option<Vec<ChatLine>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmotionInfo {
    pub name: String,
    pub regions: Vec<String>,
    /// `#rrggbb`, from the rules (or the one palette).
    pub colour: String,
}

/// One turn of the conversation, for the mood chart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TurnPoint {
    pub emotion: String,
    pub intensity: f64,
}

/// One line of the conversation as the page shows it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ChatLine {
    pub you: String,
    pub reply: Option<String>,
    pub notes: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fired: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain_why: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<String>,
    /// The motion list's entry that holds the motion and chain (`chat: flap-arms`): it opens
    /// beside the user's work, never over it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opened: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RulesError {
    pub line: Option<usize>,
    pub message: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoldenChannel {
    pub name: String,
    pub expected: usize,
    pub actual: usize,
}

impl ServerMessage {
    /// The message as the text a WebSocket carries.
    pub fn to_text(&self) -> String {
        serde_json::to_string(self).expect("a server message always serialises")
    }
}

impl ClientMessage {
    /// Reads one message of the page; the error says what is wrong with it.
    pub fn parse(text: &str) -> Result<ClientMessage, String> {
        serde_json::from_str(text).map_err(|e| format!("a message the studio cannot read: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names serde knows for a tagged enum, from the error it gives for an unknown one
    /// ("unknown variant `?`, expected one of `a`, `b`, …"): the Rust side's list, derived
    /// from the enum itself.
    fn names<T: serde::de::DeserializeOwned + std::fmt::Debug>(tag: &str) -> Vec<String> {
        let error = serde_json::from_str::<T>(&format!(r#"{{"{tag}": "?"}}"#))
            .unwrap_err()
            .to_string();
        let list = error
            .split("expected one of ")
            .nth(1)
            .unwrap_or_else(|| panic!("serde's message changed: {error}"));
        let mut names: Vec<String> = list
            .split(',')
            .filter_map(|n| n.split('`').nth(1).map(str::to_string))
            .collect();
        names.sort();
        names
    }

    /// The names in the page's `const NAME = [ 'a', 'b', … ];` (every quoted string) or
    /// `const NAME = Object.freeze({ a: …, 'b-c': …, … });` (each line's key).
    pub(crate) fn page_list(name: &str) -> Vec<String> {
        let page = include_str!("../assets/app.js");
        let start = page
            .find(&format!("const {name} = "))
            .unwrap_or_else(|| panic!("app.js has no `const {name}`"));
        let body = &page[start..];
        let is_list = body.starts_with(&format!("const {name} = ["));
        let body = &body[..body
            .find(if is_list { "];" } else { "});" })
            .expect("the list ends")];
        let mut names: Vec<String> = if is_list {
            body.split('\'')
                .skip(1)
                .step_by(2)
                .map(str::to_string)
                .collect()
        } else {
            body.lines()
                .skip(1)
                .filter_map(|line| {
                    let key = line.trim().split(':').next()?.trim().trim_matches('\'');
                    let ok = !key.is_empty()
                        && key
                            .chars()
                            .all(|c| c.is_alphanumeric() || c == '-' || c == '_');
                    ok.then(|| key.to_string())
                })
                .collect()
        };
        names.sort();
        names
    }

    #[test]
    fn the_page_and_the_server_list_the_same_messages() {
        let ops = names::<ClientMessage>("op");
        assert_eq!(ops.len(), 42, "{ops:?}");
        assert_eq!(page_list("OPS"), ops, "app.js OPS against ClientMessage");
        let kinds = names::<ServerMessage>("type");
        assert_eq!(kinds.len(), 18, "{kinds:?}");
        assert_eq!(
            page_list("HANDLERS"),
            kinds,
            "app.js HANDLERS against ServerMessage"
        );
    }

    #[test]
    fn the_page_has_a_control_for_every_parameter_type() {
        let mut types: Vec<String> = adverb_core::spec::ParamType::ALL
            .iter()
            .map(|t| t.name().to_string())
            .collect();
        types.sort();
        assert_eq!(page_list("CONTROLS"), types);
    }

    #[test]
    fn a_message_is_read_by_its_op_and_a_bad_one_says_why() {
        assert_eq!(
            ClientMessage::parse(r#"{"op": "set", "stage": 1, "param": "rate", "value": 2}"#),
            Ok(ClientMessage::Set {
                stage: 1,
                param: "rate".into(),
                value: serde_json::json!(2),
                seq: None,
                gesture: None,
            })
        );
        assert_eq!(
            ClientMessage::parse(r#"{"op": "play"}"#),
            Ok(ClientMessage::Play)
        );
        let missing = ClientMessage::parse(r#"{"op": "remove"}"#).unwrap_err();
        assert!(missing.contains("missing field `stage`"), "{missing}");
        let unknown = ClientMessage::parse(r#"{"op": "explode"}"#).unwrap_err();
        assert!(unknown.contains("unknown variant `explode`"), "{unknown}");
        let typo = ClientMessage::parse(r#"{"op": "open", "nmae": "x"}"#).unwrap_err();
        assert!(typo.contains("unknown field `nmae`"), "{typo}");
        let wrong = ClientMessage::parse(r#"{"op": "remove", "stage": "one"}"#).unwrap_err();
        assert!(wrong.contains("invalid type"), "{wrong}");
    }

    #[test]
    fn a_server_message_is_tagged_by_its_type() {
        let m = ServerMessage::Download {
            name: "chain.toml".into(),
            text: "x".into(),
            lost: None,
        };
        assert_eq!(
            m.to_text(),
            r#"{"type":"download","name":"chain.toml","text":"x"}"#
        );
        let back: ServerMessage = serde_json::from_str(&m.to_text()).unwrap();
        assert_eq!(back, m);
    }
}
