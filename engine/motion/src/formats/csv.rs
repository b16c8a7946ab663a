//! adverb CSV, the canonical motion format. Other tools read it, so the contract is exact:
//!
//! - lines starting with `#` are comments; a comment `# rate_hz: <number>` sets the frame rate
//!   (20 Hz when absent);
//! - the first other line is the header: one channel name per column;
//! - every following line is one frame, one number per column (blank lines are skipped);
//! - an optional column named `speed` holds the RCB-1 speed byte (whole number 0..7) and is not a
//!   channel;
//! - an optional column named `duration_s` holds how long each frame lasts in seconds (a keyframe
//!   motion's timing, see [`Motion::durations`]) and is not a channel; without it every frame
//!   lasts `1 / rate_hz`.
//!
//! [`write`] then [`parse`] gives back the same motion, bit for bit (samples are written in
//! Rust's shortest round-trip form).

use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::Path;

use super::{FormatError, check_rate, parse_finite, quote};
use crate::{Channel, Motion};

/// The frame rate of a CSV without a `# rate_hz:` comment.
pub const DEFAULT_RATE_HZ: f64 = 20.0;

/// The name of the speed-byte column.
pub const SPEED_COLUMN: &str = "speed";

/// The name of the per-frame duration column.
pub const DURATION_COLUMN: &str = "duration_s";

/// What a header column holds.
#[derive(Clone, Copy)]
enum Column {
    Channel(usize),
    Speed,
    Duration,
}

/// Parses adverb CSV text; `path` is only used in errors.
pub fn parse(text: &str, path: &Path) -> Result<Motion, FormatError> {
    let mut rate_hz = DEFAULT_RATE_HZ;
    let mut header: Option<(Vec<String>, Vec<Column>)> = None;
    let mut channels: Vec<Vec<f32>> = Vec::new();
    let mut speed: Vec<u8> = Vec::new();
    let mut durations: Vec<f32> = Vec::new();

    for (index, raw) in text.lines().enumerate() {
        let line_no = index + 1;
        let line = raw.trim();
        if let Some(comment) = line.strip_prefix('#') {
            if let Some(value) = comment.trim().strip_prefix("rate_hz:") {
                rate_hz = match value.trim().parse::<f64>() {
                    Ok(r) if r.is_finite() && r > 0.0 => {
                        check_rate(r, path, line_no, format!("`# rate_hz: {}`", value.trim()))?
                    }
                    _ => {
                        return Err(FormatError::expected(
                            path,
                            line_no,
                            "a positive frame rate after `# rate_hz:`",
                            quote(value),
                        ));
                    }
                };
            }
            continue;
        }
        if line.is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let Some((names, columns)) = &header else {
            let parsed = parse_header(&cells, path, line_no)?;
            channels = vec![Vec::new(); parsed.0.len()];
            header = Some(parsed);
            continue;
        };
        if cells.len() != columns.len() {
            return Err(FormatError::expected(
                path,
                line_no,
                format!(
                    "{} comma-separated values (one per header column)",
                    columns.len()
                ),
                format!("{} values", cells.len()),
            ));
        }
        for (column, cell) in columns.iter().zip(&cells) {
            match *column {
                Column::Speed => speed.push(super::slots::parse_speed(cell, path, line_no)?),
                Column::Duration => durations.push(parse_duration(cell, path, line_no)?),
                Column::Channel(c) => {
                    let what = format!("channel `{}`", names[c]);
                    channels[c].push(parse_finite(cell, path, line_no, what)?);
                }
            }
        }
    }

    let Some((names, columns)) = header else {
        return Err(FormatError::expected(
            path,
            text.lines().count().max(1),
            "a header line of channel names",
            "none",
        ));
    };
    let has = |kind: fn(&Column) -> bool| columns.iter().any(kind);
    Ok(Motion {
        rate_hz,
        channels: names
            .into_iter()
            .zip(channels)
            .map(|(name, samples)| Channel { name, samples })
            .collect(),
        speed: has(|c| matches!(c, Column::Speed)).then_some(speed),
        durations: has(|c| matches!(c, Column::Duration)).then_some(durations),
    })
}

fn parse_header(
    cells: &[&str],
    path: &Path,
    line: usize,
) -> Result<(Vec<String>, Vec<Column>), FormatError> {
    let mut seen = HashSet::new();
    let mut names = Vec::new();
    let mut columns = Vec::new();
    for (col, cell) in cells.iter().enumerate() {
        if cell.is_empty() {
            return Err(FormatError::expected(
                path,
                line,
                format!("a channel name in header column {}", col + 1),
                "an empty cell",
            ));
        }
        if cell.starts_with('#') {
            // Written back first on its line, it would read as a comment.
            return Err(FormatError::expected(
                path,
                line,
                format!(
                    "a channel name in header column {} (`#` starts a comment)",
                    col + 1
                ),
                quote(cell),
            ));
        }
        if !seen.insert(*cell) {
            return Err(FormatError::expected(
                path,
                line,
                "distinct channel names",
                format!("`{cell}` twice"),
            ));
        }
        columns.push(match *cell {
            SPEED_COLUMN => Column::Speed,
            DURATION_COLUMN => Column::Duration,
            _ => {
                names.push(cell.to_string());
                Column::Channel(names.len() - 1)
            }
        });
    }
    Ok((names, columns))
}

fn parse_duration(cell: &str, path: &Path, line: usize) -> Result<f32, FormatError> {
    let range = adverb_limits::FRAME_S;
    match cell.parse::<f32>() {
        Ok(d) if range.contains(&f64::from(d)) => Ok(d),
        _ => Err(FormatError::expected(
            path,
            line,
            format!(
                "seconds within {}..={} in column `{DURATION_COLUMN}`",
                range.start(),
                range.end()
            ),
            quote(cell),
        )),
    }
}

/// Writes a motion as adverb CSV text.
pub fn write(motion: &Motion) -> String {
    let mut out = String::new();
    writeln!(out, "# rate_hz: {}", motion.rate_hz).unwrap();
    let mut header: Vec<&str> = motion.channels.iter().map(|c| c.name.as_str()).collect();
    if motion.speed.is_some() {
        header.push(SPEED_COLUMN);
    }
    if motion.durations.is_some() {
        header.push(DURATION_COLUMN);
    }
    writeln!(out, "{}", header.join(",")).unwrap();
    for frame in 0..motion.frames() {
        let speed = motion.speed.as_ref().map(|s| s[frame].to_string());
        let duration = motion.durations.as_ref().map(|d| d[frame].to_string());
        let cells: Vec<String> = motion
            .channels
            .iter()
            .map(|c| c.samples[frame].to_string())
            .chain(speed)
            .chain(duration)
            .collect();
        writeln!(out, "{}", cells.join(",")).unwrap();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::FormatErrorKind;

    fn p(text: &str) -> Result<Motion, FormatError> {
        parse(text, Path::new("m.csv"))
    }

    #[test]
    fn reads_rate_header_frames_and_speed() {
        let m = p("# a comment\n# rate_hz: 50\na,speed,b\n1,4,2\n3,7,4.5\n").unwrap();
        assert_eq!(m.rate_hz, 50.0);
        assert_eq!(
            m.channels,
            vec![
                Channel::new("a", vec![1.0, 3.0]),
                Channel::new("b", vec![2.0, 4.5])
            ]
        );
        assert_eq!(m.speed, Some(vec![4, 7]));
    }

    #[test]
    fn rate_defaults_to_20() {
        assert_eq!(p("a\n1\n").unwrap().rate_hz, 20.0);
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let m = Motion {
            rate_hz: 1.0 / 0.033333,
            channels: vec![
                Channel::new("x", vec![0.1, -1e-7, 123.456_79, f32::MAX]),
                Channel::new("y", vec![1.0 / 3.0, 2.0, 3.0, 4.0]),
            ],
            speed: Some(vec![0, 1, 2, 7]),
            durations: Some(vec![0.32, 0.1, 1.0 / 3.0, 2.5]),
        };
        assert_eq!(p(&write(&m)).unwrap(), m);
    }

    #[test]
    fn header_only_is_zero_frames() {
        let m = p("a,b\n").unwrap();
        assert_eq!(m.frames(), 0);
        assert_eq!(m.channels.len(), 2);
    }

    fn error(text: &str) -> FormatError {
        p(text).unwrap_err()
    }

    #[test]
    fn errors_name_the_line_and_what_was_expected() {
        let e = error("a,b\n1,2\n1\n");
        assert_eq!(e.line, Some(3));
        assert!(
            e.to_string()
                .contains("m.csv:3: expected 2 comma-separated values"),
            "{e}"
        );

        let e = error("a,b\n1,x\n");
        assert_eq!(e.line, Some(2));
        assert!(
            e.to_string().contains("channel `b`") && e.to_string().contains("`x`"),
            "{e}"
        );

        for bad in ["NaN", "inf", ""] {
            let e = error(&format!("a,b\n1,{bad}\n"));
            assert!(matches!(e.kind, FormatErrorKind::Expected { .. }), "{e}");
        }
    }

    #[test]
    fn bad_header_rate_and_speed_are_errors() {
        assert_eq!(error("").line, Some(1));
        assert!(error("# only comments\n").to_string().contains("header"));
        assert!(error("a,a\n").to_string().contains("`a` twice"));
        assert!(error("a,,b\n").to_string().contains("header column 2"));
        assert_eq!(error("# rate_hz: -3\na\n").line, Some(1));
        assert!(
            error("# rate_hz: fast\na\n")
                .to_string()
                .contains("positive frame rate")
        );
        assert!(
            error("a,speed\n1,8\n")
                .to_string()
                .contains("speed byte 0..7")
        );
        assert!(error("a,speed\n1,2.5\n").to_string().contains("speed byte"));
        for bad in ["0", "-1", "1e9", "NaN"] {
            let e = error(&format!("a,duration_s\n1,{bad}\n"));
            assert!(e.to_string().contains("column `duration_s`"), "{e}");
        }
        let m = p("a,duration_s\n1,0.5\n").unwrap();
        assert_eq!((m.durations, m.channels.len()), (Some(vec![0.5]), 1));
    }
}
