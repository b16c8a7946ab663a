//! RoadNarrows Fusion shell scripts (`.scr`), with which the thesis drove its KHR-1.
//!
//! One line per position: `motion M set pos P speed S ch c1 … c24`, angles **absolute**, 225 for
//! an unused slot; lines starting with `#` are comments. A file holds one motion (one `M`). Like
//! H2H it has no time column, so a read motion gets the default 20 Hz. Writing rounds to whole
//! degrees.

use std::fmt::Write as _;
use std::path::Path;

use super::slots::{self, SlotRow};
use super::{FormatError, csv::DEFAULT_RATE_HZ, parse_finite, quote};
use crate::Motion;
use crate::robot::RobotProfile;

/// Parses `.scr` text; `path` is only used in errors.
pub fn parse(text: &str, path: &Path, robot: &RobotProfile) -> Result<Motion, FormatError> {
    let mut rows = Vec::new();
    let mut motion_no: Option<&str> = None;
    for (index, raw) in text.lines().enumerate() {
        let line_no = index + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        let shape = "`motion M set pos P speed S ch` followed by the slot values";
        let keywords_ok = words.len() >= 8
            && words[0] == "motion"
            && words[2] == "set"
            && words[3] == "pos"
            && words[5] == "speed"
            && words[7] == "ch";
        if !keywords_ok {
            return Err(FormatError::expected(path, line_no, shape, quote(line)));
        }
        match motion_no {
            None => motion_no = Some(words[1]),
            Some(m) if m != words[1] => {
                return Err(FormatError::expected(
                    path,
                    line_no,
                    format!("motion {m} (one motion per file)"),
                    format!("motion {}", words[1]),
                ));
            }
            Some(_) => {}
        }
        let speed = slots::parse_speed(words[6], path, line_no)?;
        let values = &words[8..];
        if values.len() != robot.slots() {
            return Err(FormatError::expected(
                path,
                line_no,
                format!("{} slot values after `ch`", robot.slots()),
                format!("{}", values.len()),
            ));
        }
        let values = values
            .iter()
            .enumerate()
            .map(|(slot, w)| parse_finite(w, path, line_no, format!("slot {slot}")))
            .collect::<Result<Vec<f32>, _>>()?;
        rows.push(SlotRow { speed, values });
    }
    slots::to_motion(&rows, robot, false, DEFAULT_RATE_HZ, path)
}

/// Writes a motion as a `.scr` script for board motion number `motion_no`.
pub fn write(
    motion: &Motion,
    robot: &RobotProfile,
    motion_no: u8,
    path: &Path,
) -> Result<String, FormatError> {
    let rows = slots::from_motion(motion, robot, false, path)?;
    let mut out = format!("# {} positions, written by adverb\n", rows.len());
    for (pos, (speed, values)) in rows.iter().enumerate() {
        write!(out, "motion {motion_no} set pos {pos} speed {speed} ch").unwrap();
        for v in values {
            write!(out, " {v}").unwrap();
        }
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = "# greet\n\
        motion 3 set pos 0 speed 4 ch 5 0 90 225 225 90 175 180 90 225 225 225 88 115 115 90 92 225 92 65 65 90 88 225\n\
        motion 3 set pos 1 speed 2 ch 5 185 90 225 225 -4 175 180 90 225 225 225 88 115 115 90 92 225 92 65 65 90 88 225\n";

    #[test]
    fn reads_absolute_angles_and_keeps_out_of_range_values() {
        let robot = RobotProfile::khr1();
        let m = parse(TWO, Path::new("g.scr"), &robot).unwrap();
        assert_eq!(m.channels.len(), 17);
        assert_eq!(
            m.channel("left_shoulder_flexion").unwrap().samples,
            vec![0.0, 185.0]
        );
        assert_eq!(m.channel("neck").unwrap().samples, vec![90.0, -4.0]);
        assert_eq!(m.speed, Some(vec![4, 2]));
    }

    #[test]
    fn round_trip() {
        let robot = RobotProfile::khr1();
        let m = parse(TWO, Path::new("g.scr"), &robot).unwrap();
        let text = write(&m, &robot, 3, Path::new("o.scr")).unwrap();
        assert_eq!(parse(&text, Path::new("o.scr"), &robot).unwrap(), m);
        let lines: Vec<&str> = TWO.lines().skip(1).collect();
        let written: Vec<&str> = text.lines().skip(1).collect();
        assert_eq!(written, lines, "the script text itself comes back");
    }

    #[test]
    fn malformed_lines_are_errors() {
        let robot = RobotProfile::khr1();
        let e = |t: &str| {
            parse(t, Path::new("x.scr"), &robot)
                .unwrap_err()
                .to_string()
        };
        assert!(e("motion 1 pos 0\n").starts_with("x.scr:1: expected `motion M set pos P"));
        assert!(e("motion 1 set pos 0 speed 4 ch 1 2 3\n").contains("24 slot values"));
        assert!(e("motion 1 set pos 0 speed 12 ch 1\n").contains("speed byte"));
        let two_motions = TWO.replacen("motion 3 set pos 1", "motion 4 set pos 1", 1);
        assert!(e(&two_motions).contains("x.scr:3: expected motion 3 (one motion per file)"));
        let bad = TWO.replace(" 88 225\n", " 88 x\n");
        assert!(e(&bad).contains("slot 23"));
    }
}
