//! Postures: one pose (absolute joint angles for some joints) that the `posture` effect adds to
//! every frame of a motion as offsets from the robot's home (the thesis's physical states:
//! tired slouch, energetic upright). A posture is a one-frame adverb CSV in
//! `motions/postures/<name>.csv` (bundled), in the data folder's `postures/` (saved by name:
//! `adverb robot capture --save-posture NAME`), or any such file by path.

use std::path::Path;

use crate::config::{self, ConfigError};
use crate::robot::RobotProfile;
use crate::{Motion, bundled, formats::csv};

/// The folder postures saved by name are kept in: `postures/` of the data folder
/// ([`adverb_limits::data_dir`]).
pub fn saved_postures_dir() -> std::path::PathBuf {
    adverb_limits::data_dir().join("postures")
}

/// A named pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Posture {
    /// Its name (the file stem).
    pub name: String,
    /// `(joint, absolute angle)` for each joint it names.
    pub angles: Vec<(String, f32)>,
}

impl Posture {
    /// A bundled posture by name (`tired`, `energetic`, `neutral`), or a path to a `.csv`.
    pub fn resolve(name_or_path: &str) -> Result<Posture, ConfigError> {
        let (text, path) = config::bundled_saved_or_file(
            name_or_path,
            "csv",
            bundled::POSTURES,
            "motions/postures",
            "posture",
            &saved_postures_dir(),
        )?;
        Self::parse(&text, &path)
    }

    /// A bundled posture by name only (no file is read): `None` for another name.
    pub fn bundled(name: &str) -> Option<Posture> {
        let file = format!("{name}.csv");
        let (_, text) = bundled::POSTURES.iter().find(|(f, _)| *f == file)?;
        Self::parse(text, &Path::new("motions/postures").join(file)).ok()
    }

    /// This posture as `robot` takes it: the robot's own posture of the same name when this one
    /// sets a joint the robot lacks (a rules file's `tired`, read before the robot was known,
    /// is the KHR-1's; a Poppy has a `tired` of its own), else this one.
    pub fn on<'a>(&'a self, robot: &'a RobotProfile) -> &'a Posture {
        let foreign = self.angles.iter().any(|(j, _)| robot.joint(j).is_none());
        match robot.verbs.postures.get(&self.name) {
            Some(own) if foreign => own,
            _ => self,
        }
    }

    /// The posture a one-frame motion holds, named `name`.
    pub fn of_frame(name: &str, motion: &Motion) -> Result<Posture, String> {
        if motion.frames() != 1 {
            return Err(format!(
                "a posture is one frame, `{name}` has {}",
                motion.frames()
            ));
        }
        Ok(Posture {
            name: name.to_string(),
            angles: motion
                .channels
                .iter()
                .map(|c| (c.name.clone(), c.samples[0]))
                .collect(),
        })
    }

    /// Parses a one-frame adverb CSV.
    pub fn parse(text: &str, path: &Path) -> Result<Posture, ConfigError> {
        let motion = csv::parse(text, path)
            .map_err(|e| ConfigError::invalid(path, e.line, "posture", e.kind.to_string()))?;
        if motion.frames() != 1 {
            return Err(ConfigError::invalid(
                path,
                None,
                "posture",
                format!("a posture is one frame, this file has {}", motion.frames()),
            ));
        }
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Ok(Posture {
            name,
            angles: motion
                .channels
                .into_iter()
                .map(|c| (c.name, c.samples[0]))
                .collect(),
        })
    }

    /// Adds to `motion` every joint this posture names and the motion does not drive, holding
    /// the robot's home angle. The posture effect offsets only the channels a motion has, so this
    /// is what lets a wave of the arm slouch when the robot is tired; played alone, the added
    /// channels change nothing (the player holds undriven joints at home anyway).
    pub fn widen(&self, motion: &mut Motion, robot: &RobotProfile) {
        for (name, _) in &self.angles {
            if motion.channel(name).is_some() {
                continue;
            }
            if let Some(j) = robot.joint(name) {
                let home = robot.home[j.slot];
                motion.channels.push(crate::Channel::new(
                    name.clone(),
                    vec![home; motion.frames()],
                ));
            }
        }
    }

    /// The offset (posture − home) for each channel of `motion`, in its order; 0 for channels
    /// the posture does not name or the robot does not have.
    pub fn offsets(&self, motion: &Motion, robot: &RobotProfile) -> Vec<f64> {
        motion
            .channels
            .iter()
            .map(|c| {
                let angle = self
                    .angles
                    .iter()
                    .find(|(j, _)| *j == c.name)
                    .map(|(_, a)| *a);
                match (angle, robot.joint(&c.name)) {
                    (Some(a), Some(j)) => f64::from(a) - f64::from(robot.home[j.slot]),
                    _ => 0.0,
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
    fn widen_adds_the_posture_joints_at_home_and_keeps_the_rest() {
        let robot = RobotProfile::khr1();
        let p = Posture::parse("neck,left_knee\n70,133\n", std::path::Path::new("p.csv")).unwrap();
        let mut m = Motion::new(4.0, vec![Channel::new("neck", vec![80.0, 100.0])]);
        p.widen(&mut m, &robot);
        // The neck is the motion's own; the knee comes in at its home, 115 (khr1.toml slot 14).
        assert_eq!(m.channels.len(), 2);
        assert_eq!(m.channels[0].samples, [80.0, 100.0]);
        assert_eq!(m.channels[1].name, "left_knee");
        assert_eq!(m.channels[1].samples, [115.0, 115.0]);
    }

    #[test]
    fn bundled_postures_name_only_khr1_joints_within_limits() {
        let robot = RobotProfile::khr1();
        for name in ["tired", "energetic", "neutral"] {
            let p = Posture::resolve(name).unwrap();
            for (joint, angle) in &p.angles {
                let j = robot
                    .joint(joint)
                    .unwrap_or_else(|| panic!("{name}: {joint} is not a KHR-1 joint"));
                assert!((j.min..=j.max).contains(angle), "{name}: {joint} {angle}");
            }
        }
        assert_eq!(Posture::resolve("neutral").unwrap().angles.len(), 17);
    }

    #[test]
    fn offsets_are_posture_minus_home_by_channel() {
        let robot = RobotProfile::khr1();
        let tired = Posture::resolve("tired").unwrap();
        let m = Motion::new(
            20.0,
            vec![
                Channel::new("left_knee", vec![0.0]),
                Channel::new("neck", vec![0.0]),
                Channel::new("tail", vec![0.0]),
            ],
        );
        // tired left_knee 133, home 115; the neck is not in `tired`; `tail` is not a joint.
        assert_eq!(tired.offsets(&m, &robot), vec![18.0, 0.0, 0.0]);
    }

    #[test]
    fn bad_postures_are_errors() {
        assert!(
            Posture::resolve("sleepy")
                .unwrap_err()
                .to_string()
                .contains("bundled: energetic, neutral, tired")
        );
        let e = Posture::parse("a\n1\n2\n", Path::new("p.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("a posture is one frame, this file has 2"), "{e}");
    }
}
