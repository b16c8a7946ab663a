//! Kondo Heart-to-Heart CSV, the editor the thesis's basic motions were made with.
//!
//! One header line, then one row per position (keyframe): columns 0 and 1 are the editor's
//! bookkeeping, column 2 the speed byte (0..7), columns 3.. one value per servo slot in degrees
//! **relative to the home position**; 225 means "unused, hold home". H2H has no time column (it
//! paces positions by the speed byte), so each row of a read motion lasts as long as the robot
//! profile's timing model says. Writing rounds to whole degrees, as the servos take them, and
//! keeps the speed bytes (the durations follow from them again).

use std::fmt::Write as _;
use std::path::Path;

use super::slots::{self, SlotRow};
use super::{FormatError, parse_finite};
use crate::Motion;
use crate::robot::RobotProfile;

/// The columns before the first slot value.
const LEAD: usize = 3;

/// Parses H2H CSV text; `path` is only used in errors. The second value is a warning about
/// angles clamped to the RCB-1's range, if there were any.
pub fn parse(
    text: &str,
    path: &Path,
    robot: &RobotProfile,
) -> Result<(Motion, Option<String>), FormatError> {
    let mut rows = Vec::new();
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    if lines.next().is_none() {
        return Err(FormatError::expected(
            path,
            1,
            "a header line",
            "an empty file",
        ));
    }
    let width = LEAD + robot.slots();
    for (index, line) in lines {
        let line_no = index + 1;
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() < width {
            return Err(FormatError::expected(
                path,
                line_no,
                format!(
                    "at least {width} columns (bookkeeping, bookkeeping, speed, {} slots)",
                    robot.slots()
                ),
                format!("{} columns", cells.len()),
            ));
        }
        let speed = slots::parse_speed(cells[2], path, line_no)?;
        let values = cells[LEAD..width]
            .iter()
            .enumerate()
            .map(|(slot, cell)| {
                parse_finite(
                    cell,
                    path,
                    line_no,
                    format!("slot {slot} (column {})", slot + LEAD),
                )
            })
            .collect::<Result<Vec<f32>, _>>()?;
        rows.push(SlotRow {
            line: line_no,
            speed,
            values,
            wait: None,
        });
    }
    slots::to_motion(&rows, robot, true, path)
}

/// Writes a motion as H2H CSV text (whole degrees relative to home, 225 for undriven slots).
pub fn write(motion: &Motion, robot: &RobotProfile, path: &Path) -> Result<String, FormatError> {
    let rows = slots::from_motion(motion, robot, true, path)?;
    let mut out = String::from("No,Flag,Speed");
    for slot in 1..=robot.slots() {
        write!(out, ",CH{slot}").unwrap();
    }
    out.push('\n');
    for (i, (speed, values)) in rows.iter().enumerate() {
        write!(out, "{i},0,{speed}").unwrap();
        for v in values {
            write!(out, ",{v}").unwrap();
        }
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(speed: u8, set: &[(usize, i32)]) -> String {
        let mut v = [225; 24];
        for &(slot, x) in set {
            v[slot] = x;
        }
        let cells: Vec<String> = v.iter().map(|x| x.to_string()).collect();
        format!("0,0,{speed},{}\n", cells.join(","))
    }

    #[test]
    fn relative_angles_become_absolute_and_225_holds_home() {
        let robot = RobotProfile::khr1();
        let text = format!(
            "header\n{}{}",
            row(3, &[(2, 10), (5, -20)]),
            row(7, &[(2, -5)])
        );
        let (m, _) = parse(&text, Path::new("w.csv"), &robot).unwrap();
        assert_eq!(
            m.channels.len(),
            2,
            "only slots used somewhere become channels"
        );
        assert_eq!(m.channel("left_elbow").unwrap().samples, vec![100.0, 85.0]);
        assert_eq!(m.channel("neck").unwrap().samples, vec![70.0, 90.0]);
        assert_eq!(m.speed, Some(vec![3, 7]));
        // By the RCB-1 model from home: 20° at speed 3, then 20° at speed 7.
        assert_eq!(m.durations, Some(vec![20.0 * 0.0034, 20.0 * 0.0178]));
    }

    #[test]
    fn round_trip() {
        let robot = RobotProfile::khr1();
        let text = format!(
            "h\n{}{}",
            row(1, &[(0, 3), (20, -40), (22, 90)]),
            row(0, &[(0, 4), (20, 1), (22, -4)])
        );
        let (m, warning) = parse(&text, Path::new("a"), &robot).unwrap();
        assert!(warning.is_none());
        let (again, _) = parse(
            &write(&m, &robot, Path::new("b")).unwrap(),
            Path::new("b"),
            &robot,
        )
        .unwrap();
        assert_eq!(again, m, "speed bytes and timing come back");
    }

    #[test]
    fn malformed_rows_are_errors() {
        let robot = RobotProfile::khr1();
        let e = parse("h\n1,2,3\n", Path::new("x.csv"), &robot)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("x.csv:2: expected at least 27 columns"),
            "{e}"
        );
        let bad_speed = row(4, &[]).replacen(",4,", ",9,", 1);
        let e = parse(&format!("h\n{bad_speed}"), Path::new("x.csv"), &robot)
            .unwrap_err()
            .to_string();
        assert!(e.contains("speed byte 0..7"), "{e}");
        let bad_value = row(4, &[]).replace(",225\n", ",abc\n");
        let e = parse(&format!("h\n{bad_value}"), Path::new("x.csv"), &robot)
            .unwrap_err()
            .to_string();
        assert!(e.contains("slot 23 (column 26)"), "{e}");
        assert!(parse("", Path::new("x.csv"), &robot).is_err());
    }
}
