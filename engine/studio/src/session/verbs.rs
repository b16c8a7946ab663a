//! The session's verb editing: the keys of the motion on the bench ([`crate::keys`]), mirror,
//! capture from the robot, new motions and postures, saving the verb by name, chain presets
//! and the A/B comparison with one. Every edit of the motion is an edit of the editor (its
//! `edits`), so it is one step of the history and autosaved like a parameter.

use std::collections::BTreeMap;

use adverb_core::Value;
use adverb_core::chain::Chain;
use adverb_core::presets::{self, Presets};
use adverb_motion::config::{saved_path, write_saved};
use adverb_motion::formats::{self, Format};
use adverb_motion::posture::saved_postures_dir;
use adverb_motion::robot::RobotProfile;
use adverb_motion::robot::mirror::Side;
use adverb_motion::{Channel, Motion, bundled};

use super::{Entry, Session, Source, signals};
use crate::keys::{self, ClipKey, KeyError, Keys};
use crate::protocol::{EditStage, Layout, ServerMessage, StageError};
use crate::wire;

/// The compared preset's result, and the key of what it was computed from.
pub struct Compared {
    key: String,
    pub motion: Motion,
    errors: Vec<(usize, String)>,
}

/// `left`, `centre`, `right`.
pub fn side_name(side: Side) -> &'static str {
    match side {
        Side::Left => "left",
        Side::Centre => "centre",
        Side::Right => "right",
    }
}

/// The postures known by name: the robot's own (a robot file's), else the bundled ones, then
/// those saved in the data folder.
pub fn posture_names(robot: &RobotProfile) -> Vec<String> {
    let mut names: Vec<String> = match robot.verbs.postures.is_empty() {
        true => bundled::POSTURES
            .iter()
            .map(|(f, _)| f.trim_end_matches(".csv").to_string())
            .collect(),
        false => robot.verbs.postures.keys().cloned().collect(),
    };
    names.extend(adverb_motion::config::saved_names(&saved_postures_dir()));
    names
}

/// The motions saved by name in the data folder, for the motion list: an adverb CSV by its
/// name (as the rules and `chat` know it), a `.scr` or Heart-to-Heart file by its file name.
pub fn saved_entries() -> Vec<Entry> {
    let dir = formats::saved_motions_dir();
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .map(|e| e.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.sort();
    files
        .into_iter()
        .filter(|p| p.is_file())
        .filter_map(|path| {
            let file = path.file_name()?.to_string_lossy().into_owned();
            let format = Format::from_path(&path)?;
            let name = match format {
                Format::Csv => file.strip_suffix(".csv")?.to_string(),
                _ => file,
            };
            adverb_limits::plain_name(&name).ok()?;
            Some(Entry {
                name,
                origin: format!("saved in {}", dir.display()),
                source: Source::File(path, format),
                chain: None,
            })
        })
        .collect()
}

/// A pose of every joint of the robot: `pose`'s value where it has one, home elsewhere.
fn whole_pose(robot: &RobotProfile, pose: &BTreeMap<String, f64>) -> Vec<(String, f32)> {
    robot
        .joints
        .iter()
        .map(|j| {
            let v = pose.get(&j.name).map_or(robot.home[j.slot], |&v| v as f32);
            (j.name.clone(), v)
        })
        .collect()
}

/// A one-frame motion of a whole pose (a posture, a new motion's first key).
fn pose_motion(pose: &[(String, f32)]) -> Motion {
    Motion::new(
        4.0,
        pose.iter()
            .map(|(n, v)| Channel::new(n.clone(), vec![*v]))
            .collect(),
    )
}

impl Session<'_> {
    /// The keys' snap: the servo's step.
    fn snap(&self) -> Option<f64> {
        Some(adverb_robot::rcb1::DEGREES_PER_STEP)
    }

    /// Changes the keys of the motion on the bench with `change`; the editor keeps the edited
    /// motion (undo, the autosave), and every tab gets it and the chain's new result.
    fn edit_keys<T>(
        &mut self,
        tab: u64,
        change: impl FnOnce(&mut Motion, &RobotProfile, Option<f64>) -> Result<T, KeyError>,
    ) -> Result<T, String> {
        let snap = self.snap();
        let (name, loaded) = self.current.as_mut().ok_or("no motion on the bench")?;
        keys::editable(&loaded.motion).map_err(|e| format!("{name}: {e}"))?;
        let mut motion = loaded.motion.clone();
        let done = change(&mut motion, &self.robot, snap).map_err(|e| e.to_string())?;
        if motion != loaded.motion {
            self.editor.edits.insert(name.clone(), Keys::of(&motion));
            loaded.motion = motion;
            self.motion_changed(false);
        } else {
            // An edit that changes nothing (a key dragged past its joint's limit) is answered
            // all the same: the tab's input waits for a result, and shows the key held there.
            self.dirty = true;
        }
        self.edited_by = Some(tab);
        Ok(done)
    }

    /// The bench's motion again as the editor has it (after an undo of a key edit), the
    /// tabs' cursors where they were.
    pub(super) fn reload_keys(&mut self) -> Result<(), String> {
        let cursors: Vec<(u64, f64)> = self.tabs.iter().map(|(&id, t)| (id, t.t)).collect();
        let loaded = self.load_current();
        for (id, t) in cursors {
            if let Some(tab) = self.tabs.get_mut(&id) {
                tab.t = t;
            }
        }
        loaded
    }

    pub(super) fn key_set(
        &mut self,
        tab: u64,
        frame: usize,
        values: &BTreeMap<String, f64>,
        t: Option<f64>,
        seq: Option<u64>,
    ) -> Result<(), String> {
        if let (Some(seq), Some(tab)) = (seq, self.tabs.get_mut(&tab)) {
            tab.input_seq = tab.input_seq.max(seq);
        }
        self.edit_keys(tab, |m, robot, snap| {
            keys::set_values(m, frame, values, robot, snap)?;
            if let Some(t) = t {
                keys::move_key(m, frame, t)?;
            }
            Ok(())
        })
    }

    pub(super) fn key_add(
        &mut self,
        tab: u64,
        t: f64,
        values: &BTreeMap<String, f64>,
    ) -> Result<(), String> {
        self.edit_keys(tab, |m, robot, snap| {
            keys::add_key(m, t, values, robot, snap)
        })
        .map(drop)
    }

    pub(super) fn key_delete(&mut self, tab: u64, frames: &[usize]) -> Result<(), String> {
        self.edit_keys(tab, |m, _, _| keys::delete_keys(m, frames))
    }

    pub(super) fn key_paste(&mut self, tab: u64, t: f64, clip: &[ClipKey]) -> Result<(), String> {
        self.edit_keys(tab, |m, robot, snap| keys::paste(m, t, clip, robot, snap))
            .map(drop)
    }

    pub(super) fn key_stretch(
        &mut self,
        tab: u64,
        from: usize,
        to: usize,
        factor: f64,
    ) -> Result<(), String> {
        self.edit_keys(tab, |m, _, _| keys::stretch(m, from, to, factor))
    }

    pub(super) fn key_timing(
        &mut self,
        tab: u64,
        frame: usize,
        speed: Option<u8>,
        duration_s: Option<f64>,
    ) -> Result<(), String> {
        self.edit_keys(tab, |m, _, _| keys::set_timing(m, frame, speed, duration_s))
    }

    /// The motion as the `mirror` effect gives it with `side` (the plugin itself, through the
    /// host, which adds each channel's partner at home and fills the map from the profile).
    fn mirrored(&self, motion: &Motion, side: &str) -> Result<Motion, String> {
        let stage = self.edit_stage("mirror", [("side", &Value::Text(side.into()))]);
        let built = self
            .build(&stage)
            .map_err(|e| format!("mirroring needs the mirror effect: {e}"))?;
        let chain = Chain {
            stages: vec![built],
        };
        let mut out = motion.clone();
        chain
            .run_stage(0, self.effects, &mut out, Some(&self.robot))
            .map_err(|e| e.to_string())?;
        Ok(out)
    }

    /// Mirrors keys `frames` (all when none) as `side` says, or copies `limb` onto the other
    /// side.
    pub(super) fn mirror(
        &mut self,
        tab: u64,
        frames: Option<&[usize]>,
        side: &str,
        limb: Option<&str>,
    ) -> Result<(), String> {
        let partners = self.robot.mirror_partners();
        if partners.is_empty() {
            return Err(format!(
                "the {} profile declares no mirror pairs",
                self.robot.name
            ));
        }
        // Copying a limb: its joints' side onto the other, only onto its partners.
        let (side, only) = match limb {
            None => (side.to_string(), None),
            Some(limb) => {
                let joints: Vec<String> = self
                    .robot
                    .figure()
                    .and_then(|f| f.limbs(&self.robot).into_iter().find(|l| l.name == limb))
                    .map(|l| l.joints)
                    .ok_or_else(|| format!("the {} has no limb `{limb}`", self.robot.name))?;
                let mine: Vec<_> = partners
                    .iter()
                    .filter(|p| joints.contains(&p.0) && p.4 != Side::Centre)
                    .collect();
                let Some(first) = mine.first() else {
                    return Err(format!(
                        "`{limb}` is on the middle line: it has no other side"
                    ));
                };
                let side = match first.4 {
                    Side::Left => "left-to-right",
                    _ => "right-to-left",
                };
                (
                    side.to_string(),
                    Some(mine.iter().map(|p| p.1.clone()).collect::<Vec<_>>()),
                )
            }
        };
        let (_, loaded) = self.current.as_ref().ok_or("no motion on the bench")?;
        let mirrored = self.mirrored(&loaded.motion, &side)?;
        self.edit_keys(tab, |m, robot, _| {
            let n = m.frames();
            let frames: Vec<usize> = match frames {
                Some(f) => f.to_vec(),
                None => (0..n).collect(),
            };
            for c in &mirrored.channels {
                if only.as_ref().is_some_and(|o| !o.contains(&c.name)) {
                    continue;
                }
                for &f in &frames {
                    let v = BTreeMap::from([(c.name.clone(), f64::from(c.samples[f]))]);
                    // The mirror of a servo value is one already (and within its limits).
                    keys::set_values(m, f, &v, robot, None)?;
                }
            }
            Ok(())
        })
    }

    /// Reads the robot's pose into a key at `t`.
    pub(super) fn capture(&mut self, tab: u64, t: f64) -> Result<(), String> {
        let captured = self.chat.performer().capture()?;
        let on_boards = self.robot.servos.is_none();
        let values: BTreeMap<String, f64> = self
            .robot
            .joints
            .iter()
            .filter_map(|j| {
                let p = *captured.positions.get(j.slot)?;
                // On the RCB-1, a special code (a red servo's free or preset position) is no
                // angle.
                (!on_boards || p <= f32::from(adverb_robot::rcb1::MAX_ANGLE))
                    .then(|| (j.name.clone(), f64::from(p)))
            })
            .collect();
        self.edit_keys(tab, |m, robot, snap| {
            keys::add_key(m, t, &values, robot, snap)
        })?;
        let still = if captured.settled {
            ""
        } else {
            " (the servos were still moving after 3 s: this is where they were)"
        };
        let port = self.chat.performer().port().to_string();
        let how = if on_boards {
            "; the KHR-1's servos (KRS-784) cannot be switched off to be posed by hand, so pose it \
             by commands (Play on the robot) before capturing"
        } else {
            ""
        };
        self.send_all(&ServerMessage::Done {
            message: format!("captured the pose on {port} into the key at {t:.2} s{still}{how}"),
        });
        Ok(())
    }

    /// Drops the edits of the motion on the bench.
    pub(super) fn revert(&mut self) -> Result<(), String> {
        let name = self.editor.motion.clone().ok_or("no motion on the bench")?;
        if self.editor.edits.remove(&name).is_none() {
            return Err(format!("{name} has no edits to drop"));
        }
        self.reload_keys()
    }

    /// The pose at `t` of the motion on the bench, every joint (home where it has none).
    fn pose_at(&self, t: f64) -> Vec<(String, f32)> {
        let pose = self
            .current
            .as_ref()
            .map(|(_, l)| keys::pose_at(&l.motion, t))
            .unwrap_or_default();
        whole_pose(&self.robot, &pose)
    }

    /// Starts a new motion of one key (the pose at `t`, or home), kept with the session.
    pub(super) fn new_motion(&mut self, t: Option<f64>) -> Result<(), String> {
        let pose = match t {
            Some(t) => self.pose_at(t),
            None => whole_pose(&self.robot, &BTreeMap::new()),
        };
        let name = loop {
            self.new_motions += 1;
            let name = format!("new-{}.csv", self.new_motions);
            if self.entries.iter().all(|e| e.name != name) {
                break name;
            }
        };
        let motion = pose_motion(&pose);
        let text = formats::csv::write(&motion);
        self.keep_entry(&name, "new", Format::Csv, &text, None);
        let loaded = formats::Loaded {
            motion,
            skeleton: None,
            warnings: Vec::new(),
        };
        self.add_entry(name.clone(), "new", loaded, None);
        self.open_entry(&name)
    }

    /// Saves the motion on the bench by name in the data folder (CSV, and `.scr` or H2H
    /// beside it when asked).
    pub(super) fn save_motion(
        &mut self,
        name: &str,
        format: Option<&str>,
        force: bool,
    ) -> Result<(), String> {
        let (_, loaded) = self.current.as_ref().ok_or("no motion on the bench")?;
        let dir = formats::saved_motions_dir();
        let also = match format.filter(|f| *f != "csv") {
            None => None,
            Some(f) => Some(
                [Format::Scr, Format::H2h]
                    .into_iter()
                    .find(|x| x.name() == f)
                    .ok_or_else(|| format!("a verb is saved as csv, scr or h2h, not `{f}`"))?,
            ),
        };
        let what = "motion";
        let csv = saved_path(name, "csv", force, &dir, bundled::MOTIONS, what)
            .map_err(|e| e.to_string())?;
        let mut written = vec![csv.clone()];
        let mut files = vec![(csv, formats::csv::write(&loaded.motion))];
        if let Some(f) = also {
            let ext = match f {
                Format::Scr => "scr",
                _ => "h2h.csv",
            };
            let path = saved_path(name, ext, force, &dir, bundled::MOTIONS, what)
                .map_err(|e| e.to_string())?;
            let text = self.motion_text(&loaded.motion, f, &path)?;
            written.push(path.clone());
            files.push((path, text));
        }
        for (path, text) in &files {
            write_saved(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        self.scan_motions();
        self.send_all(&self.catalog());
        let files: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        self.send_all(&ServerMessage::Done {
            message: format!(
                "saved the verb as `{name}` ({}): the rules, `adverb chat` and the CLI know it by \
                 that name",
                files.join(", ")
            ),
        });
        Ok(())
    }

    /// Saves the pose at `t` as posture `name` in the data folder.
    pub(super) fn save_posture(&mut self, t: f64, name: &str, force: bool) -> Result<(), String> {
        let dir = saved_postures_dir();
        let path = saved_path(name, "csv", force, &dir, bundled::POSTURES, "posture")
            .map_err(|e| e.to_string())?;
        let pose = self.pose_at(t);
        let motion = pose_motion(&pose);
        let text = format!(
            "# Posture `{name}`, saved by adverb studio from {} at {t:.3} s: absolute servo \
             degrees.\n{}",
            self.editor.motion.as_deref().unwrap_or("home"),
            formats::csv::write(&motion)
        );
        write_saved(&path, &text).map_err(|e| format!("{}: {e}", path.display()))?;
        self.send_all(&ServerMessage::Done {
            message: format!(
                "saved the pose at {t:.2} s as posture `{name}` ({}): the posture effect and the \
                 rules know it by that name",
                path.display()
            ),
        });
        self.dirty = true;
        Ok(())
    }

    // ----- presets -----

    fn presets(&self) -> Presets {
        Presets::in_data(&adverb_limits::data_dir())
    }

    pub(super) fn presets_message(&self) -> ServerMessage {
        let presets = self.presets();
        ServerMessage::Presets {
            names: presets.list().unwrap_or_default(),
            dir: presets.dir().display().to_string(),
            compare: self.editor.compare.clone(),
        }
    }

    /// The editor's chain as a chain (bypassed stages left out), each stage checked as a run
    /// would check it; an error names the stage.
    pub(super) fn file_chain(&self) -> Result<Chain, String> {
        let mut plan = Vec::new();
        for (i, stage) in self.editor.chain.iter().enumerate() {
            if stage.bypass {
                continue;
            }
            self.build(stage)
                .map_err(|e| format!("stage {}: {e}", i + 1))?;
            let spec = self.effects.spec(&stage.effect).ok_or("not loaded")?;
            plan.push((stage.effect.clone(), wire::values(spec, &stage.params)?));
        }
        Chain::from_plan(
            plan.iter().map(|(e, v)| (e.as_str(), v, None)),
            &adverb_motion::config::pseudo_path("studio"),
            self.effects,
        )
        .map_err(|e| e.to_string())
    }

    /// The chain as a chain file ([`presets::chain_toml`], as `adverb apply --chain` reads it).
    pub(super) fn chain_toml(&self) -> Result<String, String> {
        Ok(format!(
            "# Saved by adverb studio: `adverb apply --chain FILE` reads it.\n\n{}",
            presets::chain_toml(&self.file_chain()?, self.effects)
        ))
    }

    pub(super) fn preset_save(&mut self, name: &str, force: bool) -> Result<(), String> {
        let chain = self.file_chain()?;
        let path = self
            .presets()
            .save(name, &chain, self.effects, force)
            .map_err(|e| e.to_string())?;
        if self.editor.compare.as_deref() == Some(name) {
            self.compared = None;
            self.dirty = true;
        }
        self.send_all(&self.presets_message());
        self.send_all(&ServerMessage::Done {
            message: format!(
                "saved the chain as preset `{name}` ({}): `adverb apply --chain {name}` runs it",
                path.display()
            ),
        });
        Ok(())
    }

    pub(super) fn preset_load(&mut self, name: &str) -> Result<(), String> {
        let path = self.presets().existing(name).map_err(|e| e.to_string())?;
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let chain = Chain::parse(&text, &path, self.effects).map_err(|e| e.to_string())?;
        self.editor.chain = chain
            .stages
            .iter()
            .map(|s| self.edit_stage(&s.effect, s.params.iter()))
            .collect::<Vec<EditStage>>();
        self.editor.selected = None;
        self.chain_changed(None);
        Ok(())
    }

    pub(super) fn preset_rename(
        &mut self,
        from: &str,
        to: &str,
        force: bool,
    ) -> Result<(), String> {
        self.presets()
            .rename(from, to, force)
            .map_err(|e| e.to_string())?;
        if self.editor.compare.as_deref() == Some(from) {
            self.editor.compare = Some(to.into());
            self.compared = None;
            self.dirty = true;
        }
        self.send_all(&self.presets_message());
        Ok(())
    }

    pub(super) fn preset_delete(&mut self, name: &str) -> Result<(), String> {
        self.presets().delete(name).map_err(|e| e.to_string())?;
        if self.editor.compare.as_deref() == Some(name) {
            self.set_compare(None)?;
        }
        self.send_all(&self.presets_message());
        Ok(())
    }

    /// Compares the chain with preset `preset` (none: stops comparing).
    pub(super) fn set_compare(&mut self, preset: Option<String>) -> Result<(), String> {
        if let Some(name) = &preset {
            self.presets().existing(name).map_err(|e| e.to_string())?;
        }
        self.editor.compare = preset;
        self.compared = None;
        self.dirty = true;
        self.save_soon();
        self.send_all(&self.presets_message());
        Ok(())
    }

    /// Runs the compared preset over the bench motion when what it depends on changed (the
    /// motion, the preset, the channels plotted), and sends every tab its result.
    pub(super) fn run_compare(&mut self) {
        let picks = self.picks();
        let Some(name) = self.editor.compare.clone() else {
            if self.compared.take().is_some() {
                self.send_compare(&picks);
            }
            return;
        };
        let key = format!("{}|{name}|{}", self.motion_loads, picks.join(","));
        if self.compared.as_ref().is_some_and(|c| c.key == key) {
            return;
        }
        let Some((_, loaded)) = &self.current else {
            return;
        };
        let mut motion = loaded.motion.clone();
        let mut errors = Vec::new();
        match self.presets().load(&name, self.effects) {
            Ok(chain) => {
                for k in 0..chain.stages.len() {
                    if let Err(e) = chain.run_stage(k, self.effects, &mut motion, Some(&self.robot))
                    {
                        errors.push((k, e.to_string()));
                    }
                }
            }
            Err(e) => errors.push((0, e.to_string())),
        }
        self.robot.clamp(&mut motion);
        self.compared = Some(Compared {
            key,
            motion,
            errors,
        });
        self.send_compare(&picks);
    }

    fn send_compare(&self, picks: &[String]) {
        let (numbers, layout, errors) = match &self.compared {
            Some(c) => {
                let (numbers, layout) = signals(&c.motion, Some(picks));
                let errors = c
                    .errors
                    .iter()
                    .map(|(stage, message)| StageError {
                        stage: *stage,
                        message: message.clone(),
                    })
                    .collect();
                (numbers, layout, errors)
            }
            None => (
                Vec::new(),
                Layout {
                    channels: Vec::new(),
                    frames: 0,
                    source_frames: 0,
                    duration_s: 0.0,
                },
                Vec::new(),
            ),
        };
        let header = ServerMessage::Compare {
            name: self.editor.compare.clone(),
            errors,
            layout,
        };
        self.send_binary(None, wire::frame(&header, &numbers));
    }
}
