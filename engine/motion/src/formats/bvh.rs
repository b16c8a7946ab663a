//! BVH motion capture (Biovision Hierarchy).
//!
//! Every channel of every joint becomes one signal named `Joint.Xrotation`, `Hips.Yposition` and
//! so on, in file order; the frame time becomes the rate. The hierarchy (joints, offsets, channel
//! lists, end sites) is kept as a [`Skeleton`] so a transformed motion can be written back as BVH
//! and opened in Blender. Tabs or spaces, CRLF or LF, trailing spaces and mixed rotation orders
//! are all accepted.

use std::fmt::Write as _;
use std::path::Path;

use super::{FormatError, check_rate, parse_finite, quote};
use crate::{Channel, Motion};

/// One joint of the hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The joint's name.
    pub name: String,
    /// Index of the parent joint in [`Skeleton::joints`], `None` for a root.
    pub parent: Option<usize>,
    /// Offset from the parent.
    pub offset: [f64; 3],
    /// The channel kinds in order, e.g. `Zrotation`.
    pub channels: Vec<String>,
    /// The `End Site` offset, for a leaf that has one.
    pub end_site: Option<[f64; 3]>,
}

/// A BVH hierarchy: joints in file order (parents before children).
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    /// The joints, in file order.
    pub joints: Vec<Joint>,
    /// The file's frame time in seconds (kept so that writing gives back the same text).
    pub frame_time_s: f64,
}

impl Skeleton {
    /// The signal names, `Joint.Channel`, in file order.
    pub fn channel_names(&self) -> Vec<String> {
        self.joints
            .iter()
            .flat_map(|j| j.channels.iter().map(move |c| format!("{}.{c}", j.name)))
            .collect()
    }
}

struct Lines<'a> {
    lines: std::iter::Peekable<std::iter::Enumerate<std::str::Lines<'a>>>,
    path: &'a Path,
    last: usize,
}

impl<'a> Lines<'a> {
    /// The next non-blank line, trimmed, with its number.
    fn next(&mut self, expected: &str) -> Result<(usize, &'a str), FormatError> {
        for (i, line) in self.lines.by_ref() {
            self.last = i + 1;
            let line = line.trim();
            if !line.is_empty() {
                return Ok((i + 1, line));
            }
        }
        Err(FormatError::expected(
            self.path,
            self.last.max(1),
            expected,
            "the end of the file",
        ))
    }

    fn expect(&mut self, word: &str) -> Result<(), FormatError> {
        let (n, line) = self.next(&format!("`{word}`"))?;
        if line != word {
            return Err(FormatError::expected(
                self.path,
                n,
                format!("`{word}`"),
                quote(line),
            ));
        }
        Ok(())
    }

    fn offset(&mut self) -> Result<[f64; 3], FormatError> {
        let (n, line) = self.next("`OFFSET x y z`")?;
        let words: Vec<&str> = line.split_whitespace().collect();
        let nums: Option<Vec<f64>> = words
            .get(1..)
            .map(|w| w.iter().filter_map(|x| x.parse().ok()).collect());
        match (words.first(), nums) {
            (Some(&"OFFSET"), Some(v)) if v.len() == 3 && words.len() == 4 => {
                Ok([v[0], v[1], v[2]])
            }
            _ => Err(FormatError::expected(
                self.path,
                n,
                "`OFFSET x y z`",
                quote(line),
            )),
        }
    }
}

const CHANNEL_KINDS: [&str; 6] = [
    "Xposition",
    "Yposition",
    "Zposition",
    "Xrotation",
    "Yrotation",
    "Zrotation",
];

/// Parses BVH text into its hierarchy and its motion; `path` is only used in errors.
pub fn parse(text: &str, path: &Path) -> Result<(Skeleton, Motion), FormatError> {
    let mut lines = Lines {
        lines: text.lines().enumerate().peekable(),
        path,
        last: 0,
    };
    lines.expect("HIERARCHY")?;
    let mut joints: Vec<Joint> = Vec::new();
    // Open braces: the joint each belongs to (None for an End Site).
    let mut open: Vec<Option<usize>> = Vec::new();
    let motion_line = loop {
        let (n, line) = lines.next("a `ROOT`, `JOINT`, `End Site`, `}` or `MOTION` line")?;
        let (keyword, rest) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
        match keyword {
            "ROOT" | "JOINT" => {
                let parent = open.last().copied().flatten();
                if keyword == "ROOT" && !open.is_empty() || keyword == "JOINT" && parent.is_none() {
                    let want = if keyword == "ROOT" {
                        "`ROOT` at the top level"
                    } else {
                        "`JOINT` inside a joint"
                    };
                    return Err(FormatError::expected(path, n, want, quote(line)));
                }
                let name = rest.trim().to_string();
                if name.is_empty() {
                    return Err(FormatError::expected(path, n, "a joint name", "nothing"));
                }
                if joints.iter().any(|j| j.name == name) {
                    // Its channels would have the same names as the first's.
                    let found = format!("`{name}` a second time");
                    return Err(FormatError::expected(
                        path,
                        n,
                        "a joint name not used before",
                        found,
                    ));
                }
                if open.len() >= adverb_limits::MAX_NESTING {
                    let want = format!("joints nested at most {} deep", adverb_limits::MAX_NESTING);
                    return Err(FormatError::expected(path, n, want, "a deeper one"));
                }
                lines.expect("{")?;
                let offset = lines.offset()?;
                let (cn, cline) = lines.next("`CHANNELS n ...`")?;
                let words: Vec<&str> = cline.split_whitespace().collect();
                let count = words.get(1).and_then(|w| w.parse::<usize>().ok());
                let ok = words.first() == Some(&"CHANNELS")
                    && count.is_some()
                    && count == words.len().checked_sub(2)
                    && words[2..].iter().all(|w| CHANNEL_KINDS.contains(w));
                if !ok {
                    return Err(FormatError::expected(
                        path,
                        cn,
                        "`CHANNELS n` followed by n of Xposition..Zrotation",
                        quote(cline),
                    ));
                }
                let channels = words[2..].iter().map(|w| w.to_string()).collect();
                joints.push(Joint {
                    name,
                    parent,
                    offset,
                    channels,
                    end_site: None,
                });
                open.push(Some(joints.len() - 1));
            }
            "End" if rest.trim() == "Site" => {
                let Some(Some(owner)) = open.last().copied() else {
                    return Err(FormatError::expected(
                        path,
                        n,
                        "`End Site` inside a joint",
                        quote(line),
                    ));
                };
                lines.expect("{")?;
                joints[owner].end_site = Some(lines.offset()?);
                lines.expect("}")?;
            }
            "}" => {
                if open.pop().is_none() {
                    return Err(FormatError::expected(path, n, "a joint to close", "`}`"));
                }
            }
            "MOTION" => {
                if !open.is_empty() || joints.is_empty() {
                    let want = if joints.is_empty() {
                        "a `ROOT` joint before `MOTION`"
                    } else {
                        "`}` before `MOTION`"
                    };
                    return Err(FormatError::expected(path, n, want, "`MOTION`"));
                }
                break n;
            }
            _ => {
                return Err(FormatError::expected(
                    path,
                    n,
                    "a `ROOT`, `JOINT`, `End Site`, `}` or `MOTION` line",
                    quote(line),
                ));
            }
        }
    };

    let (n, line) = lines.next("`Frames: N`")?;
    let frames = line
        .strip_prefix("Frames:")
        .and_then(|v| v.trim().parse::<usize>().ok())
        .ok_or_else(|| FormatError::expected(path, n, "`Frames: N`", quote(line)))?;
    let (n, line) = lines.next("`Frame Time: seconds`")?;
    let frame_time_s = line
        .strip_prefix("Frame Time:")
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|t| t.is_finite() && *t > 0.0)
        .ok_or_else(|| {
            FormatError::expected(path, n, "`Frame Time: seconds` (positive)", quote(line))
        })?;
    check_rate(1.0 / frame_time_s, path, n, quote(line))?;

    let skeleton = Skeleton {
        joints,
        frame_time_s,
    };
    let names = skeleton.channel_names();
    if frames.saturating_mul(names.len()) > adverb_limits::MAX_SAMPLES {
        let want = format!("at most {} samples", adverb_limits::MAX_SAMPLES);
        let plural = if names.len() == 1 { "" } else { "s" };
        let found = format!("{frames} frames of {} channel{plural}", names.len());
        return Err(FormatError::expected(path, n - 1, want, found));
    }
    // The header's count is checked against the lines below, not trusted for allocation.
    let mut columns = vec![Vec::new(); names.len()];
    for frame in 0..frames {
        let what = format!("frame {frame} of {frames} ({} values)", names.len());
        let (n, line) = lines.next(&what)?;
        let mut count = 0;
        for (i, cell) in line.split_whitespace().enumerate() {
            if i < names.len() {
                columns[i].push(parse_finite(cell, path, n, format!("`{}`", names[i]))?);
            }
            count += 1;
        }
        if count != names.len() {
            return Err(FormatError::expected(
                path,
                n,
                format!("{} values (one per channel)", names.len()),
                format!("{count}"),
            ));
        }
    }
    if let Ok((n, line)) = lines.next("") {
        return Err(FormatError::expected(
            path,
            n,
            format!("the end of the file after {frames} frames (line {motion_line} says so)"),
            quote(line),
        ));
    }
    let channels = names
        .into_iter()
        .zip(columns)
        .map(|(name, samples)| Channel { name, samples })
        .collect();
    let motion = Motion::new(1.0 / frame_time_s, channels);
    Ok((skeleton, motion))
}

/// Writes a motion as BVH with the given hierarchy. The motion must have exactly the skeleton's
/// channels, in order (as a BVH read and transformed by adverb does).
pub fn write(skeleton: &Skeleton, motion: &Motion, path: &Path) -> Result<String, FormatError> {
    let names = skeleton.channel_names();
    let given: Vec<&str> = motion.channels.iter().map(|c| c.name.as_str()).collect();
    if given != names {
        return Err(FormatError::unrepresentable(
            path,
            format!(
                "the motion's {} channels are not the skeleton's {} channels in order",
                given.len(),
                names.len()
            ),
        ));
    }
    let mut out = String::from("HIERARCHY\n");
    let depth_of = |mut j: usize| {
        let mut d = 0;
        while let Some(p) = skeleton.joints[j].parent {
            d += 1;
            j = p;
        }
        d
    };
    let fmt3 = |v: &[f64; 3]| format!("{} {} {}", v[0], v[1], v[2]);
    // Closing braces are written when the next joint is no deeper than an open one.
    let mut open_depths: Vec<usize> = Vec::new();
    let close_to = |out: &mut String, open: &mut Vec<usize>, depth: usize| {
        while open.last().is_some_and(|&d| d >= depth) {
            let d = open.pop().unwrap();
            writeln!(out, "{}}}", "\t".repeat(d)).unwrap();
        }
    };
    for (i, joint) in skeleton.joints.iter().enumerate() {
        let depth = depth_of(i);
        close_to(&mut out, &mut open_depths, depth);
        let tab = "\t".repeat(depth);
        let keyword = if joint.parent.is_none() {
            "ROOT"
        } else {
            "JOINT"
        };
        writeln!(out, "{tab}{keyword} {}\n{tab}{{", joint.name).unwrap();
        writeln!(out, "{tab}\tOFFSET {}", fmt3(&joint.offset)).unwrap();
        writeln!(
            out,
            "{tab}\tCHANNELS {} {}",
            joint.channels.len(),
            joint.channels.join(" ")
        )
        .unwrap();
        if let Some(end) = &joint.end_site {
            writeln!(
                out,
                "{tab}\tEnd Site\n{tab}\t{{\n{tab}\t\tOFFSET {}\n{tab}\t}}",
                fmt3(end)
            )
            .unwrap();
        }
        open_depths.push(depth);
    }
    close_to(&mut out, &mut open_depths, 0);
    let frame_time = if (1.0 / skeleton.frame_time_s) == motion.rate_hz {
        skeleton.frame_time_s
    } else {
        1.0 / motion.rate_hz
    };
    writeln!(
        out,
        "MOTION\nFrames: {}\nFrame Time: {frame_time}",
        motion.frames()
    )
    .unwrap();
    for frame in 0..motion.frames() {
        let row: Vec<String> = motion
            .channels
            .iter()
            .map(|c| c.samples[frame].to_string())
            .collect();
        writeln!(out, "{}", row.join(" ")).unwrap();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n\tJOINT Chest\r\n\t{\r\n\t\tOFFSET 0 5.5 0\r\n\t\tCHANNELS 3 Xrotation Yrotation Zrotation\r\n\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 3 0\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: 0.04\r\n1 2 3 4 5 6 7 8 9  \r\n-1 -2 -3 -4 -5 -6 -7 -8 -9\r\n";

    #[test]
    fn reads_hierarchy_and_channels() {
        let (s, m) = parse(SMALL, Path::new("s.bvh")).unwrap();
        assert_eq!(s.joints.len(), 2);
        assert_eq!(s.joints[1].parent, Some(0));
        assert_eq!(s.joints[1].end_site, Some([0.0, 3.0, 0.0]));
        assert_eq!(m.rate_hz, 25.0);
        assert_eq!(m.channels[3].name, "Hips.Zrotation");
        assert_eq!(
            m.channel("Chest.Zrotation").unwrap().samples,
            vec![9.0, -9.0]
        );
    }

    #[test]
    fn write_then_read_is_lossless() {
        let (s, m) = parse(SMALL, Path::new("s.bvh")).unwrap();
        let text = write(&s, &m, Path::new("o.bvh")).unwrap();
        let (s2, m2) = parse(&text, Path::new("o.bvh")).unwrap();
        assert_eq!((s2, m2), (s, m));
    }

    #[test]
    fn malformed_files_are_errors_with_lines() {
        let e = |t: &str| parse(t, Path::new("b.bvh")).unwrap_err().to_string();
        assert!(e("").contains("expected `HIERARCHY`, found the end of the file"));
        assert!(e(&SMALL.replace("Frames: 2", "Frames: 3")).contains("frame 2 of 3"));
        assert!(
            e(&SMALL.replace("Frames: 2", "Frames: 1"))
                .contains("b.bvh:20: expected the end of the file")
        );
        assert!(e(&SMALL.replace("CHANNELS 3 X", "CHANNELS 4 X")).starts_with("b.bvh:9:"));
        assert!(
            e(&SMALL.replace("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS"))
                .starts_with("b.bvh:9:")
        );
        assert!(
            e(&SMALL.replace("Zrotation\r\n\t\tEnd", "Wrotation\r\n\t\tEnd"))
                .contains("n of Xposition..Zrotation")
        );
        assert!(
            e(&SMALL.replace("OFFSET 0 5.5 0", "OFFSET 0 five 0"))
                .starts_with("b.bvh:8: expected `OFFSET x y z`")
        );
        assert!(e(&SMALL.replace("-7 -8 -9", "-7 -8 nan")).contains("`Chest.Zrotation`"));
        assert!(e(&SMALL.replace("-7 -8 -9", "-7 -8")).starts_with("b.bvh:20: expected 9 values"));
        assert!(e(&SMALL.replace("Frame Time: 0.04", "Frame Time: 0")).contains("positive"));
        assert!(e(&SMALL.replacen("}\r\nMOTION", "MOTION", 1)).contains("`}` before `MOTION`"));
        assert!(e(&SMALL.replace("ROOT Hips", "JOINT Hips")).contains("`JOINT` inside a joint"));
    }
}
