//! RoadNarrows Fusion shell scripts (`.scr`), with which the thesis drove its KHR-1.
//!
//! A script is one of two forms (angles **absolute**, 225 for an unused slot):
//!
//! - **streaming**: `pos[ition] set sp[eed] S ch[annels] c1 … c24`, each followed by
//!   `wait T` (seconds before the next position). A row's duration is its `wait`; a row without
//!   one takes the robot profile's timing model. Kondo's sample walks ship in this form.
//! - **upload** (to board memory): `motion M set pos[ition] P sp[eed] S ch[annels] c1 … c24`,
//!   then `motion M set count N`. The board times playback itself, so every row takes the model.
//!
//! Lines starting with `#` are comments; `echo …` only prints. Two harmless commands are taken
//! for what they mean: `home goto` is a position at the home pose, and `motion M play` (how an
//! upload script ends) is the playing itself. Any other Fusion command (`trim`, `scenario`,
//! `attribute`, …) is an error naming it and its line: it would change the robot, not the motion.
//! Angles outside 0..180 (Kondo's files hold 185 and −4) are clamped as the board clamps them,
//! with a warning. Writing rounds to whole degrees.

use std::fmt::Write as _;
use std::path::Path;

use super::slots::{self, SlotRow, UNUSED};
use super::{FormatError, parse_finite, quote};
use crate::Motion;
use crate::robot::RobotProfile;

/// Which of the two forms a script is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScrForm {
    /// `pos set speed S channels …` + `wait T` per position: played from the host.
    Stream,
    /// `motion M set pos P speed S ch …` + `motion M set count N`: written to board memory.
    Upload {
        /// The board motion number (0..40).
        motion_no: u8,
    },
}

/// Parses `.scr` text; `path` is only used in errors. The second value is a warning about
/// clamped angles, if there were any.
pub fn parse(
    text: &str,
    path: &Path,
    robot: &RobotProfile,
) -> Result<(Motion, Option<String>), FormatError> {
    let mut script = Script::default();
    for (index, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        script.line(line, index + 1, path, robot)?;
    }
    let rows = script.finish(path)?;
    slots::to_motion(&rows, robot, false, path)
}

/// What a script has said so far.
#[derive(Default)]
struct Script {
    /// Streaming rows, in order.
    stream: Vec<SlotRow>,
    /// Upload rows by position, and the motion number.
    upload: Vec<Option<SlotRow>>,
    motion_no: Option<String>,
    /// `motion M set count N`, and its line.
    count: Option<(usize, usize)>,
    /// The line of the first command of each form, to report a script that mixes them.
    first_stream: Option<usize>,
    first_upload: Option<usize>,
}

const SHAPE_STREAM: &str = "`pos set speed S channels` followed by the slot values";
const SHAPE_UPLOAD: &str = "`motion M set pos P speed S ch` followed by the slot values";

impl Script {
    fn line(
        &mut self,
        line: &str,
        line_no: usize,
        path: &Path,
        robot: &RobotProfile,
    ) -> Result<(), FormatError> {
        let words: Vec<&str> = line.split_whitespace().collect();
        let is = |i: usize, short: &str, long: &str| {
            words
                .get(i)
                .is_some_and(|w| w.len() >= short.len() && long.starts_with(w))
        };
        match words[0] {
            "echo" => Ok(()),
            "wait" => self.wait(&words, line_no, path),
            "home" if words.get(1) == Some(&"goto") && words.len() == 2 => {
                self.form(true, line_no, path)?;
                self.stream.push(SlotRow {
                    line: line_no,
                    speed: slots::DEFAULT_SPEED,
                    values: vec![UNUSED; robot.slots()],
                    wait: None,
                });
                Ok(())
            }
            _ if is(0, "pos", "position") => {
                if !(is(1, "set", "set") && is(2, "sp", "speed") && is(4, "ch", "channels")) {
                    return Err(FormatError::expected(
                        path,
                        line_no,
                        SHAPE_STREAM,
                        quote(line),
                    ));
                }
                self.form(true, line_no, path)?;
                let row = row(&words, 3, 5, line_no, path, robot)?;
                self.stream.push(row);
                Ok(())
            }
            "motion" => self.motion(&words, line, line_no, path, robot),
            other => Err(FormatError::expected(
                path,
                line_no,
                "a motion-defining Fusion command (`pos set …`, `wait`, `motion M set …`, \
                 `motion M play`, `home goto`, `echo`)",
                format!(
                    "`{}`, which adverb does not take",
                    quote(other).trim_matches('`')
                ),
            )),
        }
    }

    /// `wait T`: the duration of the streaming row before it (two waits add up, to at most one
    /// frame's 100 s).
    fn wait(&mut self, words: &[&str], line_no: usize, path: &Path) -> Result<(), FormatError> {
        let range = adverb_limits::FRAME_S;
        let seconds = match words {
            [_, t] => t.parse::<f32>().ok(),
            _ => None,
        }
        .filter(|&t| (0.0..=*range.end() as f32).contains(&t))
        .ok_or_else(|| {
            FormatError::expected(
                path,
                line_no,
                format!("`wait T` with T seconds in 0..={}", range.end()),
                quote(&words.join(" ")),
            )
        })?;
        let Some(row) = self.stream.last_mut() else {
            return Err(FormatError::expected(
                path,
                line_no,
                "a `pos set …` line before `wait`",
                "`wait` first",
            ));
        };
        let total = row.wait.unwrap_or(0.0) + seconds;
        if f64::from(total) > *range.end() {
            return Err(FormatError::expected(
                path,
                line_no,
                format!(
                    "waits after one position adding up to at most {} s (the longest a frame may \
                     last; repeat the position to hold it longer)",
                    range.end()
                ),
                format!("{total} s"),
            ));
        }
        // A zero wait sends the next position at once: the frame lasts the shortest time.
        row.wait = Some(total.max(*range.start() as f32));
        Ok(())
    }

    fn motion(
        &mut self,
        words: &[&str],
        line: &str,
        line_no: usize,
        path: &Path,
        robot: &RobotProfile,
    ) -> Result<(), FormatError> {
        let is = |i: usize, short: &str, long: &str| {
            words
                .get(i)
                .is_some_and(|w| w.len() >= short.len() && long.starts_with(w))
        };
        let number = words.get(1).copied().unwrap_or("");
        if !number.parse::<u8>().is_ok_and(|m| m < 40) {
            return Err(FormatError::expected(
                path,
                line_no,
                "a motion number 0..39 after `motion`",
                quote(number),
            ));
        }
        match self.motion_no.as_deref() {
            None => self.motion_no = Some(number.to_string()),
            Some(m) if m != number => {
                return Err(FormatError::expected(
                    path,
                    line_no,
                    format!("motion {m} (one motion per file)"),
                    format!("motion {number}"),
                ));
            }
            Some(_) => {}
        }
        if words.len() == 3 && words[2] == "play" {
            return Ok(());
        }
        if is(2, "set", "set") && words.get(3) == Some(&"count") {
            let count = words
                .get(4)
                .and_then(|c| c.parse::<usize>().ok())
                .filter(|&c| (1..=100).contains(&c) && words.len() == 5)
                .ok_or_else(|| {
                    FormatError::expected(
                        path,
                        line_no,
                        "`motion M set count N` with N in 1..=100",
                        quote(line),
                    )
                })?;
            self.count = Some((count, line_no));
            return Ok(());
        }
        if !(is(2, "set", "set")
            && is(3, "pos", "position")
            && is(5, "sp", "speed")
            && is(7, "ch", "channels"))
        {
            return Err(FormatError::expected(
                path,
                line_no,
                SHAPE_UPLOAD,
                quote(line),
            ));
        }
        self.form(false, line_no, path)?;
        let position = words[4]
            .parse::<usize>()
            .ok()
            .filter(|&p| p < MAX_UPLOAD_POSITIONS)
            .ok_or_else(|| {
                FormatError::expected(path, line_no, "a position 0..99", quote(words[4]))
            })?;
        let row = row(words, 6, 8, line_no, path, robot)?;
        if self.upload.len() <= position {
            self.upload.resize_with(position + 1, || None);
        }
        self.upload[position] = Some(row);
        Ok(())
    }

    /// Notes which form a line belongs to; a script of both forms is an error.
    fn form(&mut self, stream: bool, line_no: usize, path: &Path) -> Result<(), FormatError> {
        let (mine, other) = if stream {
            (&mut self.first_stream, self.first_upload)
        } else {
            (&mut self.first_upload, self.first_stream)
        };
        mine.get_or_insert(line_no);
        match other {
            Some(first) => Err(FormatError::expected(
                path,
                line_no,
                format!(
                    "one form per script (line {first} began the {} form)",
                    if stream { "upload" } else { "streaming" }
                ),
                if stream {
                    "a streaming position"
                } else {
                    "an upload position"
                },
            )),
            None => Ok(()),
        }
    }

    fn finish(self, path: &Path) -> Result<Vec<SlotRow>, FormatError> {
        if self.first_upload.is_none() {
            if self.stream.is_empty() {
                return Err(FormatError::unrepresentable(
                    path,
                    "the script defines no position (`pos set …` or `motion M set pos …`)",
                ));
            }
            return Ok(self.stream);
        }
        let given = self.upload.len();
        let (count, count_line) = self.count.unwrap_or((given, 0));
        let mut rows = Vec::with_capacity(count);
        for (position, row) in self.upload.into_iter().take(count).enumerate() {
            match row {
                Some(row) => rows.push(row),
                None => {
                    return Err(FormatError::unrepresentable(
                        path,
                        format!("position {position} of the motion is never set"),
                    ));
                }
            }
        }
        if rows.len() < count {
            return Err(FormatError::expected(
                path,
                count_line,
                format!("at most {given} positions (the ones the script sets)"),
                format!("`set count {count}`"),
            ));
        }
        Ok(rows)
    }
}

/// A position's speed (word `speed_at`) and slot values (from word `values_at`).
fn row(
    words: &[&str],
    speed_at: usize,
    values_at: usize,
    line: usize,
    path: &Path,
    robot: &RobotProfile,
) -> Result<SlotRow, FormatError> {
    let speed = slots::parse_speed(words[speed_at], path, line)?;
    let values = &words[values_at..];
    if values.len() != robot.slots() {
        return Err(FormatError::expected(
            path,
            line,
            format!("{} slot values after the channels keyword", robot.slots()),
            format!("{}", values.len()),
        ));
    }
    let values = values
        .iter()
        .enumerate()
        .map(|(slot, w)| parse_finite(w, path, line, format!("slot {slot}")))
        .collect::<Result<Vec<f32>, _>>()?;
    Ok(SlotRow {
        line,
        speed,
        values,
        wait: None,
    })
}

/// The most positions one board motion holds (the RCB-1's memory): the upload form's limit.
pub const MAX_UPLOAD_POSITIONS: usize = 100;

/// Writes a motion as a `.scr` script of the given form. A streaming script's waits are the
/// motion's durations (its frames' `1 / rate_hz` when it has none). The upload form holds at
/// most [`MAX_UPLOAD_POSITIONS`] positions.
pub fn write(
    motion: &Motion,
    robot: &RobotProfile,
    form: ScrForm,
    path: &Path,
) -> Result<String, FormatError> {
    if matches!(form, ScrForm::Upload { .. }) && motion.frames() > MAX_UPLOAD_POSITIONS {
        return Err(FormatError::unrepresentable(
            path,
            format!(
                "the upload form holds at most {MAX_UPLOAD_POSITIONS} positions (a board motion's \
                 memory) and this motion has {}: write the streaming form",
                motion.frames()
            ),
        ));
    }
    let rows = slots::from_motion(motion, robot, false, path)?;
    let mut out = format!("# {} positions, written by adverb\n", rows.len());
    for (pos, (speed, values)) in rows.iter().enumerate() {
        match form {
            ScrForm::Stream => write!(out, "pos set speed {speed} channels"),
            ScrForm::Upload { motion_no } => {
                write!(out, "motion {motion_no} set pos {pos} speed {speed} ch")
            }
        }
        .unwrap();
        for v in values {
            write!(out, " {v}").unwrap();
        }
        out.push('\n');
        if form == ScrForm::Stream {
            writeln!(out, "wait {}", motion.frame_s(pos) as f32).unwrap();
        }
    }
    if let ScrForm::Upload { motion_no } = form {
        writeln!(out, "motion {motion_no} set count {}", rows.len()).unwrap();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = "# greet\n\
        motion 3 set pos 0 speed 4 ch 5 0 90 225 225 90 175 180 90 225 225 225 88 115 115 90 92 225 92 65 65 90 88 225\n\
        motion 3 set pos 1 speed 2 ch 5 185 90 225 225 -4 175 180 90 225 225 225 88 115 115 90 92 225 92 65 65 90 88 225\n\
        motion 3 set count 2\n";

    const STREAM: &str = "# a walk\necho walking\n\
        pos set speed 6 channels 9 11 90 225 225 30 175 169 90 225 225 225 73 80 63 111 106 225 75 102 118 69 102 225\n\
        wait 0.52\n\
        position set sp 3 ch 9 11 90 225 225 0 175 169 90 225 225 225 73 72 15 150 104 225 79 88 111 64 102 225\n";

    fn p(text: &str) -> Result<(Motion, Option<String>), FormatError> {
        parse(text, Path::new("g.scr"), &RobotProfile::khr1())
    }

    #[test]
    fn upload_form_clamps_like_the_board_and_says_where() {
        let (m, warning) = p(TWO).unwrap();
        assert_eq!(m.channels.len(), 17);
        let flexion = &m.channel("left_shoulder_flexion").unwrap().samples;
        assert_eq!(flexion, &[0.0, 180.0]);
        assert_eq!(m.channel("neck").unwrap().samples, vec![90.0, 0.0]);
        assert_eq!(m.speed, Some(vec![4, 2]));
        let warning = warning.unwrap();
        assert!(
            warning.contains("2 angles outside the RCB-1's 0..180")
                && warning.contains("line 3 slot 1 (185)")
                && warning.contains("line 3 slot 5 (-4)"),
            "{warning}"
        );
        // No waits: the model times both rows. Row 1: 185 -> 180 and 90 -> -4 -> 0: 180° of
        // flexion at speed 2 (0.0032 s/°) = 0.576 s.
        assert!((m.durations.as_ref().unwrap()[1] - 0.576).abs() < 1e-6);
    }

    #[test]
    fn streaming_form_takes_waits_and_abbreviations() {
        let (m, warning) = p(STREAM).unwrap();
        assert!(warning.is_none());
        assert_eq!(m.speed, Some(vec![6, 3]));
        let d = m.durations.clone().unwrap();
        assert_eq!(d[0], 0.52);
        // Row 2 has no wait: the model, 48° (left_hip_flexion 63 -> 15) at speed 3 = 0.1632 s.
        assert!((d[1] - 0.1632).abs() < 1e-6, "{d:?}");
        assert_eq!(m.channel("neck").unwrap().samples, vec![30.0, 0.0]);
    }

    #[test]
    fn both_forms_round_trip() {
        let robot = RobotProfile::khr1();
        for (text, form) in [
            (STREAM, ScrForm::Stream),
            (TWO, ScrForm::Upload { motion_no: 3 }),
        ] {
            let (m, _) = p(text).unwrap();
            let written = write(&m, &robot, form, Path::new("o.scr")).unwrap();
            let (again, _) = parse(&written, Path::new("o.scr"), &robot).unwrap();
            assert_eq!(again.channels, m.channels, "{written}");
            assert_eq!(again.speed, m.speed);
            assert_eq!(again.durations, m.durations, "{written}");
        }
    }

    #[test]
    fn harmless_commands_are_taken_and_others_named() {
        let (m, _) = p(&format!("home goto\nwait 0.3\n{STREAM}")).unwrap();
        assert_eq!(m.frames(), 3);
        assert_eq!(m.channel("neck").unwrap().samples[0], 90.0, "home");
        assert!(p(&format!("{TWO}motion 3 play\n")).is_ok());
        let e = |t: &str| p(t).unwrap_err().to_string();
        assert!(
            e("trim set 1 2\n").starts_with("g.scr:1: expected a motion-defining Fusion command"),
            "{}",
            e("trim set 1 2\n")
        );
        assert!(e("scenario 1 play\n").contains("`scenario`"));
        assert!(e("wait 0.3\n").contains("before `wait`"));
        assert!(e(&format!("{STREAM}wait soon\n")).contains("`wait T`"));
        assert!(e(&format!("{STREAM}{TWO}")).contains("one form per script"));
        assert!(e("# nothing\necho hi\n").contains("defines no position"));
    }

    #[test]
    fn summed_waits_stay_within_one_frame() {
        // 100,000 × `wait 100` made one frame of 10^7 s, which adverb then refused to read.
        let mut text = STREAM.lines().take(3).collect::<Vec<_>>().join("\n");
        text.push('\n');
        text.push_str(&"wait 60\n".repeat(3));
        let e = p(&text).unwrap_err().to_string();
        assert!(e.starts_with("g.scr:5: "), "{e}");
        assert!(e.contains("adding up to at most 100 s"), "{e}");
        assert!(e.contains("found 120 s"), "{e}");
        let mut held = text.lines().take(4).collect::<Vec<_>>().join("\n");
        held.push_str("\nwait 40\n");
        let (m, _) = p(&held).unwrap();
        assert_eq!(m.durations.unwrap().last(), Some(&100.0));
    }

    #[test]
    fn malformed_lines_are_errors() {
        let e = |t: &str| p(t).unwrap_err().to_string();
        assert!(e("motion 1 pos 0\n").starts_with("g.scr:1: expected `motion M set pos P"));
        assert!(e("motion 1 set pos 0 speed 4 ch 1 2 3\n").contains("24 slot values"));
        assert!(e("motion 1 set pos 0 speed 12 ch 1\n").contains("speed byte"));
        assert!(e("motion 77 set count 2\n").contains("motion number 0..39"));
        let two_motions = TWO.replacen("motion 3 set pos 1", "motion 4 set pos 1", 1);
        assert!(e(&two_motions).contains("g.scr:3: expected motion 3 (one motion per file)"));
        let bad = TWO.replace(" 88 225\n", " 88 x\n");
        assert!(e(&bad).contains("slot 23"));
        let gap = TWO
            .replace("set pos 1", "set pos 2")
            .replace("count 2", "count 3");
        assert!(e(&gap).contains("position 1 of the motion is never set"));
        assert!(e(&TWO.replace("count 2", "count 5")).contains("`set count 5`"));
    }

    /// Found by the `scr` fuzz target: a streaming script of more than 100 rows was written in
    /// the upload form with positions past 99, which board memory (and the reader) refuse.
    #[test]
    fn the_upload_form_holds_100_positions() {
        let robot = RobotProfile::khr1();
        let mut long = String::new();
        for _ in 0..101 {
            long.push_str(STREAM.lines().nth(2).unwrap());
            long.push('\n');
        }
        let (m, _) = p(&long).unwrap();
        assert_eq!(m.frames(), 101);
        let upload = ScrForm::Upload { motion_no: 0 };
        let e = write(&m, &robot, upload, Path::new("o.scr"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("at most 100 positions"), "{e}");
        assert!(write(&m, &robot, ScrForm::Stream, Path::new("o.scr")).is_ok());
    }
}
