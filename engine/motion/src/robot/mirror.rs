//! Left ↔ right: how a robot's pose mirrors, from the pairs its profile declares.
//!
//! Each entry pairs a left joint with a right one (or names one centre joint, which mirrors
//! onto itself) and says how an angle maps to the other side: `180 - x` (the two servos face
//! each other, so the right one mirrors the left about 90°, as on the KHR-1) or `x` (the same
//! angle). Both maps are their own inverse, so mirroring twice is the identity; the profile is
//! refused unless mirroring the home pose gives the home pose.

use serde::Deserialize;

use super::RobotProfile;
use crate::Motion;

/// One pair of the profile's `mirror` list, as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MirrorPair {
    /// The left joint of a pair.
    #[serde(default)]
    pub left: Option<String>,
    /// The right joint of a pair.
    #[serde(default)]
    pub right: Option<String>,
    /// A joint on the middle line (the neck), mirrored onto itself.
    #[serde(default)]
    pub centre: Option<String>,
    /// How an angle maps to the other side: `"x"` or `"N - x"`.
    pub angle: String,
}

impl MirrorPair {
    /// The two joints it maps onto each other (a centre joint twice), or `None` for an entry
    /// that gives neither `left` and `right` nor `centre` alone.
    fn ends(&self) -> Option<(&String, &String)> {
        match (&self.left, &self.right, &self.centre) {
            (Some(l), Some(r), None) => Some((l, r)),
            (None, None, Some(c)) => Some((c, c)),
            _ => None,
        }
    }
}

/// Which side a joint is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Centre,
    Right,
}

impl Side {
    /// As the mirror effect's map writes it: −1 left, 0 centre, 1 right.
    pub fn code(self) -> f64 {
        match self {
            Side::Left => -1.0,
            Side::Centre => 0.0,
            Side::Right => 1.0,
        }
    }
}

/// `angle`'s map as `a + b · x`: `x` is (0, 1), `N - x` is (N, −1).
pub fn parse_angle(angle: &str) -> Option<(f64, f64)> {
    let text: String = angle.chars().filter(|c| !c.is_whitespace()).collect();
    if text == "x" {
        return Some((0.0, 1.0));
    }
    let n: f64 = text.strip_suffix("-x")?.parse().ok()?;
    n.is_finite().then_some((n, -1.0))
}

impl RobotProfile {
    /// Every joint the mirror pairs name: (joint, its partner, `a`, `b` of `partner' = a + b ·
    /// joint`, its side). A pair gives two entries, a centre joint one.
    pub fn mirror_partners(&self) -> Vec<(String, String, f64, f64, Side)> {
        let mut out = Vec::new();
        for pair in &self.mirror {
            let (Some((a, b)), Some((l, r))) = (parse_angle(&pair.angle), pair.ends()) else {
                continue;
            };
            if l == r {
                out.push((l.clone(), l.clone(), a, b, Side::Centre));
            } else {
                out.push((l.clone(), r.clone(), a, b, Side::Left));
                out.push((r.clone(), l.clone(), a, b, Side::Right));
            }
        }
        out
    }

    /// What the mirror pairs must satisfy: joints of this robot, each named once, a map of
    /// `x` or `N - x`, and the home pose mirroring to itself (within half a degree).
    pub(super) fn check_mirror(&self) -> Result<(), (String, String)> {
        let mut seen = std::collections::HashSet::new();
        for (i, pair) in self.mirror.iter().enumerate() {
            let key = format!("mirror.{}", i + 1);
            let Some((a, b)) = parse_angle(&pair.angle) else {
                let message = format!(
                    "`{}` is no map this reads: write \"180 - x\" (the right servo mirrors the left \
                     about 90) or \"x\" (the same angle)",
                    pair.angle
                );
                return Err((format!("{key}.angle"), message));
            };
            let Some((first, last)) = pair.ends() else {
                let message = "give `left` and `right` (a pair) or `centre` (one joint on the \
                               middle line)"
                    .to_string();
                return Err((key, message));
            };
            let names: Vec<&String> = match first == last {
                true => vec![first],
                false => vec![first, last],
            };
            let mut slots = Vec::new();
            for name in &names {
                let Some(j) = self.joint(name) else {
                    let message = format!("`{name}` is not a joint of this robot");
                    return Err((key, message));
                };
                if !seen.insert(name.as_str()) {
                    return Err((key, format!("`{name}` is in two mirror pairs")));
                }
                slots.push(j.slot);
            }
            // The first joint's home, mirrored, must be the last one's (the same joint for a
            // centre joint); the map being its own inverse, the other way round follows.
            let (from, to) = (slots[0], slots[slots.len() - 1]);
            let mirrored = a + b * f64::from(self.home[from]);
            if (mirrored - f64::from(self.home[to])).abs() > 0.5 {
                let message = format!(
                    "mirroring the home pose must give the home pose: `{}` at home ({}) maps to \
                     {mirrored}, but `{}` is at {} at home",
                    names[0],
                    self.home[from],
                    names[names.len() - 1],
                    self.home[to]
                );
                return Err((key, message));
            }
        }
        Ok(())
    }

    /// Adds to `motion` the mirror partner of each channel it has and lacks the partner of,
    /// held at home: a wave of the right arm gains the left arm's channels, so mirroring can
    /// move them.
    pub fn widen_mirror(&self, motion: &mut Motion) {
        for (joint, partner, ..) in self.mirror_partners() {
            if motion.channel(&joint).is_some() && motion.channel(&partner).is_none() {
                let slot = self.joint(&partner).expect("checked at load").slot;
                let home = self.home[slot];
                let frames = motion.frames();
                motion
                    .channels
                    .push(crate::Channel::new(partner, vec![home; frames]));
            }
        }
    }

    /// The mirror effect's `map` for `motion`: four numbers per channel, in its order — the
    /// index of the channel it mirrors from (−1: none), `a` and `b` of `out = a + b · in`, and
    /// its side (−1 left, 0 centre, 1 right).
    pub fn mirror_map(&self, motion: &Motion) -> Vec<f64> {
        let partners = self.mirror_partners();
        motion
            .channels
            .iter()
            .flat_map(|c| {
                let found = partners.iter().find(|(joint, ..)| *joint == c.name);
                let from = found.and_then(|(_, partner, ..)| {
                    motion.channels.iter().position(|p| p.name == *partner)
                });
                match (found, from) {
                    (Some((_, _, a, b, side)), Some(i)) => [i as f64, *a, *b, side.code()],
                    _ => [-1.0, 0.0, 1.0, 0.0],
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Channel;

    #[test]
    fn bad_pairs_are_refused_at_load() {
        let text = include_str!("../../../../motions/robots/khr1.toml");
        let err = |from: &str, to: &str| {
            assert!(text.contains(from), "{from}");
            RobotProfile::parse(&text.replacen(from, to, 1), std::path::Path::new("r.toml"))
                .unwrap_err()
                .to_string()
        };
        let elbow = r#"{ left = "left_elbow", right = "right_elbow", angle = "180 - x" }"#;
        let e = err(
            elbow,
            r#"{ left = "left_elbow", right = "right_elbow", angle = "190 - x" }"#,
        );
        assert!(
            e.contains("`mirror.3`: mirroring the home pose must give the home pose: `left_elbow` at home (90) maps to 100, but `right_elbow` is at 90 at home"),
            "{e}"
        );
        // `x` is a map too: both elbows are at 90 at home, so it loads.
        let same = text.replacen(
            elbow,
            r#"{ left = "left_elbow", right = "right_elbow", angle = "x" }"#,
            1,
        );
        assert!(RobotProfile::parse(&same, std::path::Path::new("r.toml")).is_ok());
        let e = err(
            elbow,
            r#"{ left = "left_elbow", right = "rigth_elbow", angle = "180 - x" }"#,
        );
        assert!(
            e.contains("`mirror.3`: `rigth_elbow` is not a joint of this robot"),
            "{e}"
        );
        let neck = r#"{ centre = "neck", angle = "180 - x" }"#;
        let e = err(neck, r#"{ centre = "right_elbow", angle = "180 - x" }"#);
        assert!(
            e.contains("`mirror.9`: `right_elbow` is in two mirror pairs"),
            "{e}"
        );
        let e = err(elbow, r#"{ left = "left_elbow", angle = "180 - x" }"#);
        assert!(
            e.contains("give `left` and `right` (a pair) or `centre`"),
            "{e}"
        );
        let e = err(
            elbow,
            r#"{ left = "left_elbow", right = "right_elbow", angle = "180 + x" }"#,
        );
        assert!(
            e.contains("`mirror.3.angle`: `180 + x` is no map this reads"),
            "{e}"
        );
    }

    #[test]
    fn maps_read_as_written() {
        assert_eq!(parse_angle("x"), Some((0.0, 1.0)));
        assert_eq!(parse_angle("180 - x"), Some((180.0, -1.0)));
        assert_eq!(parse_angle(" 200-x "), Some((200.0, -1.0)));
        for bad in ["2x", "x + 1", "180 - y", "-x", "inf - x", ""] {
            assert_eq!(parse_angle(bad), None, "{bad}");
        }
    }

    #[test]
    fn the_khr1_map_pairs_each_side_and_widens_a_one_sided_motion() {
        let robot = RobotProfile::khr1();
        let mut wave = Motion::new(
            4.0,
            vec![
                Channel::new("right_elbow", vec![90.0, 40.0]),
                Channel::new("neck", vec![90.0, 100.0]),
            ],
        );
        robot.widen_mirror(&mut wave);
        let names: Vec<&str> = wave.channels.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["right_elbow", "neck", "left_elbow"]);
        // The left elbow is added at its home, 90.
        assert_eq!(wave.channels[2].samples, [90.0, 90.0]);
        // right_elbow reads left_elbow (index 2) as 180 − x, right side; the neck reads itself;
        // left_elbow reads right_elbow (index 0), left side.
        assert_eq!(
            robot.mirror_map(&wave),
            [
                2.0, 180.0, -1.0, 1.0, 1.0, 180.0, -1.0, 0.0, 0.0, 180.0, -1.0, -1.0
            ]
        );
    }
}
