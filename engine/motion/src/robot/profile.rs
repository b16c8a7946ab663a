//! Robot profiles: which servo slot is which joint, the home pose, and the limits the host
//! enforces after every chain. A profile is data (`motions/robots/<name>.toml`); a second robot
//! is a second file.

use std::collections::HashSet;
use std::path::Path;

use serde::Deserialize;

use super::kinematics::Body;
use crate::Motion;
use crate::config::{self, ConfigError};

/// The RCB-1's position range in degrees; no profile may allow more.
pub const SERVO_RANGE_DEG: (f32, f32) = (0.0, 180.0);

/// The slowest RCB-1 servo speed byte: speeds are 0 (fastest) ..= 7. Every reader, the timing
/// model, the codec and the player take the bound from here.
pub const SLOWEST_SPEED: u8 = 7;

/// One servo: where it sits and how far it may go.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    /// The slot over all boards (board = slot / slots_per_board).
    pub slot: usize,
    /// The channel name motions use for this joint.
    pub name: String,
    /// Lowest allowed angle, degrees.
    pub min: f32,
    /// Highest allowed angle, degrees.
    pub max: f32,
}

/// How long the servo boards take to reach a keyframe: the largest change of any joint (at least
/// `min_degrees`) times the seconds per degree of the keyframe's speed byte. The default is the
/// RCB-1 model of `docs/rcb1.md` (a public host library's), which Kondo's own walk-backward
/// script follows to the hundredth of a second.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Seconds per degree for speed bytes 0 (fastest) ..= 7 (slowest).
    pub seconds_per_degree: [f64; SLOWEST_SPEED as usize + 1],
    /// Small moves take as long as one of this many degrees.
    pub min_degrees: f64,
}

impl Default for Timing {
    fn default() -> Self {
        Timing {
            seconds_per_degree: [
                0.0028, 0.0030, 0.0032, 0.0034, 0.0036, 0.0038, 0.0086, 0.0178,
            ],
            min_degrees: 10.0,
        }
    }
}

impl Timing {
    /// Seconds to move the largest joint change `degrees` at `speed` (bytes past the slowest
    /// count as the slowest).
    pub fn move_s(&self, degrees: f64, speed: u8) -> f64 {
        let speed = speed.min(SLOWEST_SPEED);
        degrees.max(self.min_degrees) * self.seconds_per_degree[usize::from(speed)]
    }
}

/// A robot: its boards, joints, home pose and limits.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotProfile {
    /// The robot's name, e.g. `KHR-1`.
    pub name: String,
    /// How many servo boards share the line.
    pub boards: usize,
    /// Channel slots per board.
    pub slots_per_board: usize,
    /// The home angle of every slot, used joints and unused slots alike.
    pub home: Vec<f32>,
    /// The fastest any joint may be commanded to move, degrees per second.
    pub max_velocity_dps: f32,
    /// The servos.
    pub joints: Vec<Joint>,
    /// How long a keyframe takes on the boards (the RCB-1 model when the profile has none).
    #[serde(default)]
    pub timing: Timing,
    /// Link geometry for kinematics and the stick figure, if the profile has it.
    #[serde(default)]
    pub kinematics: Option<Body>,
    /// Left ↔ right: each pair of joints (or centre joint) and how an angle maps to the other
    /// side ([`super::mirror`]); empty: the robot cannot be mirrored.
    #[serde(default)]
    pub mirror: Vec<super::mirror::MirrorPair>,
    /// The robot's URDF, when a robot file describes it (`servo_map`): its kinematics.
    #[serde(skip)]
    pub urdf: Option<super::urdf::Urdf>,
    /// A robot file's figure: its limbs as paths of the URDF's links ([`RobotProfile::figure`]).
    #[serde(skip)]
    pub body: Option<super::body::UrdfBody>,
    /// The robot's own motions and postures, by name (a robot file's `motions` folder).
    #[serde(skip)]
    pub verbs: Verbs,
    /// Which servo drives each joint, when a robot file describes the robot; `None`: the
    /// joints are the slots of RCB-1 boards.
    #[serde(skip)]
    pub servos: Option<super::servo_map::ServoMap>,
    /// What the robot stands on: its feet's soles and how balance is judged (a robot file's
    /// `[[foot]]` and `[balance]`; none for a servo-board profile).
    #[serde(skip)]
    pub stand: super::balance::Stand,
}

/// A robot's own motions and postures by name: what a rules file's `greet` or `tired` is on
/// this robot ([`RobotProfile::basic_motion`], [`RobotProfile::posture`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Verbs {
    /// Motions by name.
    pub motions: std::collections::BTreeMap<String, Motion>,
    /// Postures by name.
    pub postures: std::collections::BTreeMap<String, crate::posture::Posture>,
}

/// What the joint limits changed in one channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Clamped {
    /// The joint.
    pub channel: String,
    /// How many samples were outside its limits.
    pub samples: usize,
    /// The farthest one was outside them, degrees.
    pub worst_deg: f32,
}

/// What the joint limits changed, per channel.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClampReport {
    /// Every channel that had samples outside its limits.
    pub clamped: Vec<Clamped>,
}

impl ClampReport {
    /// Total samples clamped over all channels.
    pub fn total(&self) -> usize {
        self.clamped.iter().map(|c| c.samples).sum()
    }
}

impl std::fmt::Display for ClampReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let parts: Vec<String> = self
            .clamped
            .iter()
            .map(|c| format!("{}: {} by up to {:.1}°", c.channel, c.samples, c.worst_deg))
            .collect();
        write!(
            f,
            "{} samples clamped to joint limits ({})",
            self.total(),
            parts.join(", ")
        )
    }
}

impl RobotProfile {
    /// A profile by name (`khr1`, one of the bundled `motions/robots/*.toml`) or by path to a
    /// `.toml` file.
    ///
    /// A robot file (one that names a URDF: `servo_map`) finds its URDF beside it, or a
    /// bundled one's among the bundled URDFs.
    pub fn resolve(name_or_path: &str) -> Result<RobotProfile, ConfigError> {
        let (text, path) = config::bundled_or_file(
            name_or_path,
            "toml",
            crate::bundled::ROBOTS,
            "motions/robots",
            "robot",
        )?;
        if !name_or_path.ends_with(".toml") && super::servo_map::is_robot_file(&text) {
            return super::servo_map::profile(&text, &path, super::servo_map::Beside::Bundled);
        }
        Self::parse(&text, &path)
    }

    /// The bundled KHR-1 profile.
    pub fn khr1() -> RobotProfile {
        Self::resolve("khr1").expect("the bundled KHR-1 profile is valid")
    }

    /// Reads a profile file.
    pub fn load(path: &Path) -> Result<RobotProfile, ConfigError> {
        Self::parse(&config::read(path)?, path)
    }

    /// Parses and checks profile text; `path` is used in errors, and a robot file's URDF is
    /// read beside it.
    pub fn parse(text: &str, path: &Path) -> Result<RobotProfile, ConfigError> {
        if super::servo_map::is_robot_file(text) {
            let dir = path.parent().unwrap_or(Path::new("."));
            return super::servo_map::profile(text, path, super::servo_map::Beside::Folder(dir));
        }
        let profile: RobotProfile = config::parse(text, path)?;
        profile.check(path)?;
        Ok(profile)
    }

    pub(super) fn check(&self, path: &Path) -> Result<(), ConfigError> {
        let bad = |key: &str, msg: String| Err(ConfigError::invalid(path, None, key, msg));
        let slots = self.slots();
        if self.home.len() != slots {
            return bad(
                "home",
                format!(
                    "{} values given, the robot has {slots} slots ({} boards x {})",
                    self.home.len(),
                    self.boards,
                    self.slots_per_board
                ),
            );
        }
        if !(self.max_velocity_dps.is_finite() && self.max_velocity_dps > 0.0) {
            return bad("max_velocity_dps", "must be a positive number".into());
        }
        let t = &self.timing;
        if !(t
            .seconds_per_degree
            .iter()
            .all(|s| s.is_finite() && *s > 0.0)
            && t.min_degrees.is_finite()
            && t.min_degrees > 0.0)
        {
            return bad(
                "timing",
                format!(
                    "seconds_per_degree ({} values) and min_degrees must be positive numbers",
                    usize::from(SLOWEST_SPEED) + 1
                ),
            );
        }
        // The RCB-1's servos take 0..180; a robot file's joints take their URDF's range.
        let (lo, hi) = match self.servos {
            None => SERVO_RANGE_DEG,
            Some(_) => (f32::NEG_INFINITY, f32::INFINITY),
        };
        let mut slots_seen = HashSet::new();
        let mut names_seen = HashSet::new();
        for j in &self.joints {
            let key = format!("joints.{}", j.name);
            if j.slot >= slots {
                return bad(
                    &key,
                    format!("slot {} is past the last slot {}", j.slot, slots - 1),
                );
            }
            if !slots_seen.insert(j.slot) {
                return bad(&key, format!("slot {} is used twice", j.slot));
            }
            if !names_seen.insert(j.name.as_str()) {
                return bad(&key, "the name is used twice".into());
            }
            if !(lo <= j.min && j.min <= j.max && j.max <= hi) {
                return bad(
                    &key,
                    format!(
                        "limits {}..{} must satisfy {lo} <= min <= max <= {hi}",
                        j.min, j.max
                    ),
                );
            }
            let home = self.home[j.slot];
            if !(j.min..=j.max).contains(&home) {
                return bad(
                    &key,
                    format!(
                        "home angle {home} is outside the joint's limits {}..{}",
                        j.min, j.max
                    ),
                );
            }
        }
        if let Err((key, message)) = self.check_mirror() {
            return bad(&key, message);
        }
        if let Some(body) = &self.kinematics {
            for limb in &body.limbs {
                let key = format!("kinematics.limb.{}", limb.name);
                if let Err(e) = limb.base() {
                    return bad(&key, e.to_string());
                }
                for j in &limb.links {
                    if self.joint(&j.joint).is_none() {
                        return bad(&key, format!("`{}` is not a joint of this robot", j.joint));
                    }
                }
            }
            for name in &body.torso {
                if !body.limbs.iter().any(|l| &l.name == name) {
                    return bad("kinematics.torso", format!("no limb named `{name}`"));
                }
            }
        }
        Ok(())
    }

    /// The home pose as servo bytes, one per slot (what the boards are sent).
    pub fn home_positions(&self) -> Vec<u8> {
        let (lo, hi) = SERVO_RANGE_DEG;
        self.home
            .iter()
            .map(|&h| h.round().clamp(lo, hi) as u8)
            .collect()
    }

    /// The home pose as the robot's line takes it, degrees, one per slot: the whole degrees
    /// the RCB-1 boards are sent ([`RobotProfile::home_positions`]), or a robot file's home
    /// inside each joint's limits.
    pub fn home_pose(&self) -> Vec<f32> {
        if self.servos.is_none() {
            return self.home_positions().into_iter().map(f32::from).collect();
        }
        let mut pose = self.home.clone();
        for j in &self.joints {
            pose[j.slot] = pose[j.slot].clamp(j.min, j.max);
        }
        pose
    }

    /// The basic motion `name_or_path` as this robot plays it: its own motion of that name,
    /// else a bundled, saved or file one ([`crate::formats::basic_motion`]).
    pub fn basic_motion(&self, name_or_path: &str) -> Result<Motion, ConfigError> {
        match self.verbs.motions.get(name_or_path) {
            Some(m) => Ok(m.clone()),
            None => crate::formats::basic_motion(name_or_path),
        }
    }

    /// The posture `name_or_path` on this robot: its own posture of that name, else a bundled,
    /// saved or file one ([`crate::posture::Posture::resolve`]).
    pub fn posture(&self, name_or_path: &str) -> Result<crate::posture::Posture, ConfigError> {
        match self.verbs.postures.get(name_or_path) {
            Some(p) => Ok(p.clone()),
            None => crate::posture::Posture::resolve(name_or_path),
        }
    }

    /// All channel slots over all boards.
    pub fn slots(&self) -> usize {
        self.boards * self.slots_per_board
    }

    /// The joint called `name`.
    pub fn joint(&self, name: &str) -> Option<&Joint> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// The joint at `slot`, if the slot is used.
    pub fn joint_at(&self, slot: usize) -> Option<&Joint> {
        self.joints.iter().find(|j| j.slot == slot)
    }

    /// What [`RobotProfile::clamp`] would change, without changing it: per channel that names one
    /// of this robot's joints, how many samples lie outside its limits and how far the farthest.
    pub fn clamp_report(&self, motion: &Motion) -> ClampReport {
        let clamped = motion
            .channels
            .iter()
            .filter_map(|channel| {
                let joint = self.joint(&channel.name)?;
                // Most channels are inside: one pass that vectorises tells, before the count.
                let (lo, hi) = channel.extent();
                if joint.min <= lo && hi <= joint.max {
                    return None;
                }
                let outside = channel
                    .samples
                    .iter()
                    .map(|&s| (s.clamp(joint.min, joint.max) - s).abs())
                    .filter(|&d| d > 0.0);
                let (samples, worst_deg) =
                    outside.fold((0, 0.0f32), |(n, worst), d| (n + 1, worst.max(d)));
                (samples > 0).then(|| Clamped {
                    channel: channel.name.clone(),
                    samples,
                    worst_deg,
                })
            })
            .collect();
        ClampReport { clamped }
    }

    /// Clamps every sample of every channel that names one of this robot's joints to that joint's
    /// limits. Channels that are not joints of this robot (e.g. BVH rotations) are left alone.
    pub fn clamp(&self, motion: &mut Motion) -> ClampReport {
        let report = self.clamp_report(motion);
        for changed in &report.clamped {
            let joint = self
                .joint(&changed.channel)
                .expect("reported channels are joints");
            let channel = motion
                .channels
                .iter_mut()
                .find(|c| c.name == changed.channel)
                .expect("reported channels are the motion's");
            for s in &mut channel.samples {
                *s = s.clamp(joint.min, joint.max);
            }
        }
        report
    }

    /// How long each keyframe of `motion` takes on the boards by [`Timing`], starting from the
    /// home pose: the largest change of any of this robot's joints from the frame before, at the
    /// frame's speed byte (the RCB-1 default 4 without one). Other channels do not count.
    pub fn keyframe_durations(&self, motion: &Motion) -> Vec<f32> {
        let joints: Vec<(&[f32], f32)> = motion
            .channels
            .iter()
            .filter_map(|c| Some((c.samples.as_slice(), self.home[self.joint(&c.name)?.slot])))
            .collect();
        (0..motion.frames())
            .map(|i| {
                let degrees = joints
                    .iter()
                    .map(|&(s, home)| {
                        let before = if i == 0 { home } else { s[i - 1] };
                        (s[i] - before).abs()
                    })
                    .fold(0.0f32, f32::max);
                let speed = motion
                    .speed
                    .as_ref()
                    .map_or(crate::formats::DEFAULT_SPEED, |s| s[i]);
                self.timing.move_s(f64::from(degrees), speed) as f32
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Channel;

    #[test]
    fn khr1_matches_the_factory_map() {
        let p = RobotProfile::khr1();
        assert_eq!(p.slots(), 24);
        assert_eq!(p.joints.len(), 17);
        assert_eq!(p.joint("neck").unwrap().slot, 5);
        assert_eq!(p.joint_at(22).unwrap().name, "right_ankle_roll");
        assert_eq!(p.home[6], 175.0);
        for unused in [3, 4, 9, 10, 11, 17, 23] {
            assert!(p.joint_at(unused).is_none());
        }
    }

    #[test]
    fn clamps_only_joints_and_counts() {
        let p = RobotProfile::khr1();
        let mut m = Motion::new(
            20.0,
            vec![
                Channel::new("left_elbow", vec![-4.0, 90.0, 185.0]),
                Channel::new("Hips.Xrotation", vec![-400.0]),
            ],
        );
        let r = p.clamp(&mut m);
        assert_eq!(m.channels[0].samples, vec![0.0, 90.0, 180.0]);
        assert_eq!(m.channels[1].samples, vec![-400.0]);
        assert_eq!(
            r.clamped,
            vec![Clamped {
                channel: "left_elbow".to_string(),
                samples: 2,
                worst_deg: 5.0
            }]
        );
        assert!(r.to_string().contains("left_elbow: 2 by up to 5.0°"), "{r}");
    }

    /// docs/rcb1.md's model by hand, against Kondo's walk-backward script's own waits: speed 3, 48°
    /// -> 0.16 s; speed 6, 60° -> 0.52 s; small moves count as 10°.
    #[test]
    fn keyframes_take_the_rcb1_time() {
        let t = Timing::default();
        assert!((t.move_s(48.0, 3) - 0.1632).abs() < 1e-12);
        assert!((t.move_s(60.0, 6) - 0.516).abs() < 1e-12);
        assert!((t.move_s(2.0, 0) - 0.028).abs() < 1e-12);
        let p = RobotProfile::khr1();
        // neck home 90: 90 -> 150 at speed 6 (60°), then 150 -> 148 at speed 0 (10° minimum).
        let mut m = Motion::new(4.0, vec![Channel::new("neck", vec![150.0, 148.0])]);
        m.speed = Some(vec![6, 0]);
        assert_eq!(p.keyframe_durations(&m), [0.516, 0.028]);
    }

    /// The bundled geometry, checked by hand: at home every limb hangs straight down; raising
    /// the right arm sideways (flexion 180 → 90) puts the hand level with the shoulder, out to
    /// the right; swinging the left arm forward (rotation 5 → 95) points it straight ahead.
    #[test]
    fn khr1_kinematics_by_hand() {
        let p = RobotProfile::khr1();
        let body = p.kinematics.as_ref().unwrap();
        let pose = |slots: &[f32]| {
            body.pose(slots, &p.home, |n| p.joint(n).map(|j| j.slot))
                .unwrap()
                .into_iter()
                .map(|l| (l.name, l.points.last().unwrap().coords))
                .collect::<std::collections::HashMap<_, _>>()
        };
        let near =
            |a: nalgebra::Vector3<f64>, b: [f64; 3]| (a - nalgebra::Vector3::from(b)).norm() < 1e-9;
        let home = pose(&p.home);
        assert!(
            near(home["right_arm"], [0.0, -55.0, 100.0 - 135.0]),
            "{}",
            home["right_arm"]
        );
        assert!(
            near(home["left_leg"], [45.0, 24.0, -158.0]),
            "{}",
            home["left_leg"]
        );
        assert!(near(home["head"], [30.0, 0.0, 140.0]));
        let mut raised = p.home.clone();
        raised[7] = 90.0;
        assert!(near(
            pose(&raised)["right_arm"],
            [0.0, -55.0 - 135.0, 100.0]
        ));
        let mut forward = p.home.clone();
        forward[0] = 95.0;
        assert!(near(pose(&forward)["left_arm"], [135.0, 55.0, 100.0]));
        // Bending the left knee (115 → 145) moves the left foot backwards and up.
        let mut bent = p.home.clone();
        bent[14] = 145.0;
        let sole = body
            .pose(&bent, &p.home, |n| p.joint(n).map(|j| j.slot))
            .unwrap();
        let left_leg = sole.iter().find(|l| l.name == "left_leg").unwrap();
        let ankle = left_leg.points[4];
        assert!(ankle.x < -30.0 && ankle.z > -126.0, "{ankle}");
    }

    fn err(text: &str) -> String {
        RobotProfile::parse(text, Path::new("r.toml"))
            .unwrap_err()
            .to_string()
    }

    const OK: &str = "name='r'\nboards=1\nslots_per_board=2\nhome=[90,90]\nmax_velocity_dps=100\n";

    #[test]
    fn bad_profiles_are_errors() {
        assert!(RobotProfile::parse(&format!("{OK}joints=[]"), Path::new("r")).is_ok());
        assert!(
            err(&format!("{OK}joints=[{{slot=2,name='a',min=0,max=180}}]"))
                .contains("past the last slot")
        );
        assert!(
            err(&format!("{OK}joints=[{{slot=0,name='a',min=0,max=190}}]"))
                .contains("0 <= min <= max <= 180")
        );
        assert!(
            err(&format!("{OK}joints=[{{slot=0,name='a',min=0,max=80}}]"))
                .contains("outside the joint's limits")
        );
        assert!(
            err(&format!(
                "{OK}joints=[{{slot=0,name='a',min=0,max=180}},{{slot=0,name='b',min=0,max=180}}]"
            ))
            .contains("used twice")
        );
        assert!(
            err("name='r'\nboards=1\nslots_per_board=2\nhome=[90]\nmax_velocity_dps=1\njoints=[]")
                .contains("`home`: 1 values given")
        );
        assert!(
            err(&format!("{OK}joints=[]\ncolour='red'"))
                .starts_with("r.toml:7:1: unknown field `colour`")
        );
        assert!(
            RobotProfile::resolve("nao")
                .unwrap_err()
                .to_string()
                .contains("bundled: khr1")
        );
    }
}
