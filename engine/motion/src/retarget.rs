//! Human motion on a robot: a retarget map (TOML) names, for each robot joint, the motion
//! capture channel that drives it, with a sign, a scale and an offset (docs/robots.md).
//!
//! ```toml
//! robot = "khr1"
//! skeleton = "the mocapbank skeleton (Hips, LeftShoulder, LeftElbow, …)"
//!
//! [joint]
//! left_elbow = { from = "LeftElbow.Xrotation", sign = -1, offset = 90 }
//! ```
//!
//! A joint is `offset + sign × scale × channel` (scale 1, the offset the joint's home unless
//! given); every other joint of the robot is held at home. The result is a motion of the robot,
//! at the capture's rate: chains run on it, and its clamp to the joint limits is reported as for
//! any motion.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::config::{self, ConfigError, DidYouMean};
use crate::robot::RobotProfile;
use crate::{Channel, Motion};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    robot: String,
    #[serde(default)]
    skeleton: Option<String>,
    joint: BTreeMap<String, toml::Spanned<Link>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Link {
    from: String,
    #[serde(default = "one")]
    sign: f32,
    #[serde(default = "one")]
    scale: f32,
    #[serde(default)]
    offset: Option<f32>,
}

fn one() -> f32 {
    1.0
}

/// One robot joint driven by one capture channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Mapped {
    /// The robot's joint.
    pub joint: String,
    /// The capture's channel, `Joint.Channel` as the BVH reader names it.
    pub from: String,
    /// Sign × scale.
    pub factor: f32,
    /// The joint's value where the channel is 0; the joint's home when the map gives none.
    pub offset: Option<f32>,
}

/// A retarget map.
#[derive(Debug, Clone, PartialEq)]
pub struct Retarget {
    /// The robot it is for, as `--robot` names it.
    pub robot: String,
    /// The skeleton it reads, in words.
    pub skeleton: Option<String>,
    /// The joints it drives.
    pub joints: Vec<Mapped>,
    /// Where it was read from, for errors.
    pub path: std::path::PathBuf,
}

/// Why a motion cannot be retargeted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RetargetError {
    /// The map is for another robot.
    #[error("{map}: the map is for `{map_robot}`, not the {robot}")]
    OtherRobot {
        /// The map's file.
        map: String,
        /// Its robot.
        map_robot: String,
        /// The robot in use.
        robot: String,
    },
    /// A joint the robot does not have.
    #[error("{map}: the {robot} has no joint `{joint}`; {did_you_mean}")]
    NoJoint {
        /// The map's file.
        map: String,
        /// The robot.
        robot: String,
        /// The joint.
        joint: String,
        /// The nearest joint's name.
        did_you_mean: DidYouMean,
    },
    /// A channel the motion does not have (another skeleton's capture).
    #[error("{map}: the motion has no channel `{channel}` (for `{joint}`); {did_you_mean}is it the skeleton the map is for{}?", skeleton.as_ref().map(|s| format!(", {s}")).unwrap_or_default())]
    NoChannel {
        /// The map's file.
        map: String,
        /// The channel.
        channel: String,
        /// The joint it drives.
        joint: String,
        /// The nearest channel's name.
        did_you_mean: DidYouMean,
        /// The map's skeleton.
        skeleton: Option<String>,
    },
}

impl Retarget {
    /// A map by name (a bundled `motions/retarget/<name>.toml`, compiled in) or by path to a
    /// `.toml` file.
    pub fn resolve(name_or_path: &str) -> Result<Retarget, ConfigError> {
        let (text, path) = config::bundled_or_file(
            name_or_path,
            "toml",
            crate::bundled::RETARGETS,
            "motions/retarget",
            "retarget map",
        )?;
        Retarget::parse(&text, &path)
    }

    /// Parses map text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Retarget, ConfigError> {
        let file: MapFile = config::parse(text, path)?;
        let mut joints = Vec::new();
        for (joint, spanned) in file.joint {
            let span = spanned.span();
            let link = spanned.into_inner();
            let bad = |key: &str, message: String| {
                ConfigError::invalid_at_key(
                    path,
                    text,
                    span.clone(),
                    &format!("joint.{joint}.{key}"),
                    message,
                )
            };
            if link.sign.abs() != 1.0 {
                return Err(bad(
                    "sign",
                    format!("sign {} is neither 1 nor -1", link.sign),
                ));
            }
            if !(link.scale.is_finite() && link.scale > 0.0) {
                return Err(bad(
                    "scale",
                    format!("scale {} must be a positive number", link.scale),
                ));
            }
            if link.offset.is_some_and(|o| !o.is_finite()) {
                return Err(bad("offset", "the offset must be a number".into()));
            }
            joints.push(Mapped {
                joint,
                from: link.from,
                factor: link.sign * link.scale,
                offset: link.offset,
            });
        }
        Ok(Retarget {
            robot: file.robot,
            skeleton: file.skeleton,
            joints,
            path: path.to_path_buf(),
        })
    }

    /// `motion` (a capture) as a motion of `robot`: the mapped joints from their channels,
    /// every other joint at home, at the capture's rate.
    pub fn apply(&self, motion: &Motion, robot: &RobotProfile) -> Result<Motion, RetargetError> {
        let map = self.path.display().to_string();
        let for_robot = RobotProfile::resolve(&self.robot).ok().map(|p| p.name);
        if for_robot.as_ref() != Some(&robot.name) {
            return Err(RetargetError::OtherRobot {
                map,
                map_robot: self.robot.clone(),
                robot: robot.name.clone(),
            });
        }
        let channels = robot
            .joints
            .iter()
            .map(|j| {
                let home = robot.home[j.slot];
                let samples = match self.joints.iter().find(|m| m.joint == j.name) {
                    None => vec![home; motion.frames()],
                    Some(m) => {
                        let source =
                            motion
                                .channel(&m.from)
                                .ok_or_else(|| RetargetError::NoChannel {
                                    map: map.clone(),
                                    channel: m.from.clone(),
                                    joint: m.joint.clone(),
                                    did_you_mean: DidYouMean::among(
                                        &m.from,
                                        motion.channels.iter().map(|c| c.name.as_str()),
                                    ),
                                    skeleton: self.skeleton.clone(),
                                })?;
                        let offset = m.offset.unwrap_or(home);
                        source
                            .samples
                            .iter()
                            .map(|&v| offset + m.factor * v)
                            .collect()
                    }
                };
                Ok(Channel::new(j.name.clone(), samples))
            })
            .collect::<Result<Vec<_>, RetargetError>>()?;
        if let Some(m) = self.joints.iter().find(|m| robot.joint(&m.joint).is_none()) {
            return Err(RetargetError::NoJoint {
                map,
                robot: robot.name.clone(),
                joint: m.joint.clone(),
                did_you_mean: DidYouMean::among(
                    &m.joint,
                    robot.joints.iter().map(|j| j.name.as_str()),
                ),
            });
        }
        let mut out = Motion::new(motion.rate_hz, channels);
        out.durations = motion.durations.clone();
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAP: &str = r#"robot = "khr1"
skeleton = "a test skeleton"

[joint]
left_elbow = { from = "LeftElbow.Xrotation", sign = -1, offset = 90 }
left_knee = { from = "LeftKnee.Xrotation", scale = 0.5 }
"#;

    fn capture() -> Motion {
        Motion::new(
            30.0,
            vec![
                Channel::new("LeftElbow.Xrotation", vec![0.0, -40.0]),
                Channel::new("LeftKnee.Xrotation", vec![10.0, 60.0]),
            ],
        )
    }

    #[test]
    fn each_joint_is_offset_plus_sign_times_scale_times_its_channel_and_the_rest_home() {
        let robot = RobotProfile::khr1();
        let map = Retarget::parse(MAP, Path::new("m.toml")).unwrap();
        let m = map.apply(&capture(), &robot).unwrap();
        // 90 − (−40) = 130; the knee's offset is its home, 115: 115 + 0.5 × 60 = 145.
        assert_eq!(m.channel("left_elbow").unwrap().samples, [90.0, 130.0]);
        assert_eq!(m.channel("left_knee").unwrap().samples, [120.0, 145.0]);
        assert_eq!(
            m.channel("neck").unwrap().samples,
            [90.0, 90.0],
            "held at home"
        );
        assert_eq!(m.channels.len(), robot.joints.len());
        assert_eq!(m.rate_hz, 30.0);
    }

    #[test]
    fn a_map_that_does_not_fit_says_so() {
        let robot = RobotProfile::khr1();
        let map = Retarget::parse(MAP, Path::new("m.toml")).unwrap();
        let poppy = RobotProfile::resolve("poppy-humanoid").unwrap();
        let e = map.apply(&capture(), &poppy).unwrap_err();
        assert_eq!(
            e.to_string(),
            "m.toml: the map is for `khr1`, not the Poppy Humanoid"
        );
        let other = Motion::new(30.0, vec![Channel::new("LeftElbow.Yrotation", vec![0.0])]);
        let e = map.apply(&other, &robot).unwrap_err();
        assert!(e.to_string().contains("no channel `LeftElbow.Xrotation` (for `left_elbow`); did you mean `LeftElbow.Yrotation`?"), "{e}");
        let typo = MAP.replace("left_knee =", "left_kne =");
        let e = Retarget::parse(&typo, Path::new("m.toml"))
            .unwrap()
            .apply(&capture(), &robot)
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("no joint `left_kne`; did you mean `left_knee`?"),
            "{e}"
        );
        let e = Retarget::parse(&MAP.replace("sign = -1", "sign = 2"), Path::new("m.toml"))
            .unwrap_err();
        assert_eq!(e.line, Some(5), "{e}");
        assert!(e.to_string().contains("sign 2 is neither 1 nor -1"), "{e}");
    }
}
