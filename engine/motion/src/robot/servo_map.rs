//! A robot file: a robot described by its URDF and a map of its joints to servos (docs/robots.md).
//!
//! ```toml
//! name = "Poppy Humanoid"
//! urdf = "poppy-humanoid.urdf"   # beside this file
//!
//! [bus.lower]
//! protocol = 1                    # Dynamixel Protocol 1.0 or 2
//! baud = 1000000
//!
//! [servo]
//! l_hip_x = { bus = "lower", id = 11, model = "MX-28" }
//! l_hip_z = { bus = "lower", id = 12, model = "MX-28", direction = -1, min = -20 }
//! ```
//!
//! Every joint of the URDF that moves and has a servo becomes a joint of the robot profile, its
//! channel in degrees of the URDF's joint angle, its limits the URDF's unless `min`/`max` narrow
//! them. A servo turns to `direction × (joint + offset)` degrees from its centre.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::mirror::MirrorPair;
use super::profile::{Joint, RobotProfile, Timing, Verbs};
use super::urdf::{JointKind, Urdf};
use crate::config::{self, ConfigError};

/// One servo bus.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bus {
    /// The Dynamixel protocol the servos speak: 1 or 2.
    pub protocol: u8,
    /// Bits per second.
    pub baud: u32,
}

/// The servo that drives one joint.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Servo {
    /// The bus it is on.
    pub bus: String,
    /// Its id on that bus.
    pub id: u8,
    /// Its model, e.g. `MX-28`.
    pub model: String,
    /// Degrees added to the joint angle before the direction.
    #[serde(default)]
    pub offset: f64,
    /// 1 if the servo turns the joint's way, −1 if the other.
    #[serde(default = "forwards")]
    pub direction: i8,
    /// A narrower lowest joint angle than the URDF's, degrees.
    #[serde(default)]
    pub min: Option<f32>,
    /// A narrower highest joint angle than the URDF's, degrees.
    #[serde(default)]
    pub max: Option<f32>,
}

fn forwards() -> i8 {
    1
}

impl Servo {
    /// The servo's angle, degrees from its centre, for joint angle `joint_deg`.
    pub fn servo_deg(&self, joint_deg: f64) -> f64 {
        f64::from(self.direction) * (joint_deg + self.offset)
    }

    /// The joint angle, degrees, for servo angle `servo_deg`.
    pub fn joint_deg(&self, servo_deg: f64) -> f64 {
        f64::from(self.direction) * servo_deg - self.offset
    }
}

/// Which servo drives which joint, on which bus.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoMap {
    /// The buses by name.
    pub buses: BTreeMap<String, Bus>,
    /// Each joint's servo, by joint name.
    pub servos: BTreeMap<String, Servo>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    name: String,
    urdf: String,
    #[serde(default)]
    motions: Option<String>,
    #[serde(default)]
    max_velocity_dps: Option<f32>,
    #[serde(default)]
    home: BTreeMap<String, f32>,
    #[serde(default)]
    mirror: Vec<MirrorPair>,
    bus: BTreeMap<String, Bus>,
    servo: BTreeMap<String, toml::Spanned<Servo>>,
    #[serde(default)]
    figure: Option<super::body::UrdfBody>,
    #[serde(default)]
    foot: Vec<super::balance::FootSpec>,
    #[serde(default)]
    balance: Option<super::balance::BalanceSpec>,
}

/// Whether `text` is a robot file (it names a URDF) rather than a servo-board profile.
pub(super) fn is_robot_file(text: &str) -> bool {
    text.parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("urdf"))
}

/// Where a robot file's URDF and motions are read: the bundled ones (for a bundled robot file),
/// or the files beside it.
pub(super) enum Beside<'a> {
    /// `motions/robots/`, compiled in.
    Bundled,
    /// The robot file's folder.
    Folder(&'a Path),
}

impl Beside<'_> {
    /// The text of `file` and the path to name it by.
    fn read(&self, file: &str, robot_file: &Path) -> Result<(String, PathBuf), ConfigError> {
        match self {
            Beside::Bundled => crate::bundled::URDFS
                .iter()
                .find(|(f, _)| *f == file)
                .map(|(f, t)| (t.to_string(), Path::new("motions/robots").join(f)))
                .ok_or_else(|| {
                    ConfigError::invalid(
                        robot_file,
                        None,
                        "urdf",
                        format!("no bundled URDF `{file}`"),
                    )
                }),
            Beside::Folder(dir) => {
                let path = dir.join(file);
                Ok((config::read(&path)?, path))
            }
        }
    }

    /// The `*.csv` files directly in folder `dir`, sorted: (path, text).
    fn csvs(&self, dir: &str) -> Result<Vec<(PathBuf, String)>, ConfigError> {
        match self {
            Beside::Bundled => Ok(crate::bundled::ROBOT_MOTIONS
                .iter()
                .filter(|(f, _)| {
                    f.strip_prefix(dir)
                        .and_then(|rest| rest.strip_prefix('/'))
                        .is_some_and(|name| !name.contains('/'))
                })
                .map(|(f, t)| (Path::new("motions/robots").join(f), t.to_string()))
                .collect()),
            Beside::Folder(folder) => {
                let dir = folder.join(dir);
                let Ok(entries) = std::fs::read_dir(&dir) else {
                    return Ok(Vec::new());
                };
                let mut files: Vec<PathBuf> = entries
                    .flatten()
                    .map(|e| e.path())
                    .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "csv"))
                    .collect();
                files.sort();
                files
                    .into_iter()
                    .map(|p| Ok((p.clone(), config::read(&p)?)))
                    .collect()
            }
        }
    }
}

/// The robot profile of a robot file, its URDF and motions read from `beside`.
pub(super) fn profile(
    text: &str,
    path: &Path,
    beside: Beside<'_>,
) -> Result<RobotProfile, ConfigError> {
    let file: RobotFile = config::parse(text, path)?;
    let at = |span: std::ops::Range<usize>, key: &str, message: String| {
        ConfigError::invalid_at_key(path, text, span, key, message)
    };
    let whole = 0..text.len();
    let (urdf_source, urdf_path) = beside.read(&file.urdf, path)?;
    let urdf = Urdf::parse(&urdf_source, &urdf_path)
        .map_err(|e| at(whole.clone(), "urdf", e.to_string()))?;
    for (name, bus) in &file.bus {
        if !matches!(bus.protocol, 1 | 2) {
            return Err(at(
                whole.clone(),
                &format!("bus.{name}.protocol"),
                format!("protocol {} is neither 1 nor 2", bus.protocol),
            ));
        }
        if bus.baud == 0 {
            return Err(at(
                whole.clone(),
                &format!("bus.{name}.baud"),
                "the baud rate must be positive".into(),
            ));
        }
    }
    let mut ids = BTreeMap::new();
    let mut joints = Vec::new();
    let mut home = Vec::new();
    for (name, spanned) in &file.servo {
        let span = spanned.span();
        let servo = spanned.get_ref();
        let key = |k: &str| format!("servo.{name}.{k}");
        let joint = urdf.joint(name).filter(|j| j.kind.moves()).ok_or_else(|| {
            let moving: Vec<&str> = urdf
                .joints
                .iter()
                .filter(|j| j.kind.moves())
                .map(|j| j.name.as_str())
                .collect();
            at(
                span.clone(),
                &format!("servo.{name}"),
                format!(
                    "{} has no moving joint `{name}`: {}its joints are {}",
                    urdf.name,
                    config::DidYouMean::among(name, moving.iter().copied()),
                    moving.join(", ")
                ),
            )
        })?;
        if !file.bus.contains_key(&servo.bus) {
            return Err(at(
                span.clone(),
                &key("bus"),
                format!("no [bus.{}]", servo.bus),
            ));
        }
        if servo.id > 253 {
            return Err(at(
                span.clone(),
                &key("id"),
                format!("id {} is past 253 (254 is the broadcast id)", servo.id),
            ));
        }
        if let Some(other) = ids.insert((servo.bus.clone(), servo.id), name) {
            return Err(at(
                span.clone(),
                &key("id"),
                format!("id {} on bus `{}` is `{other}`'s too", servo.id, servo.bus),
            ));
        }
        if servo.direction.abs() != 1 {
            return Err(at(
                span.clone(),
                &key("direction"),
                format!("direction {} is neither 1 nor -1", servo.direction),
            ));
        }
        if !servo.offset.is_finite() {
            return Err(at(
                span.clone(),
                &key("offset"),
                "the offset must be a number".into(),
            ));
        }
        let (lo, hi) = match (joint.kind, joint.limit) {
            (JointKind::Revolute, Some(l)) | (JointKind::Prismatic, Some(l)) => {
                (l.lower.to_degrees() as f32, l.upper.to_degrees() as f32)
            }
            _ => (-180.0, 180.0),
        };
        let (min, max) = (servo.min.unwrap_or(lo), servo.max.unwrap_or(hi));
        if !(lo <= min && min <= max && max <= hi) {
            return Err(at(
                span.clone(),
                &key(if min < lo || min > max { "min" } else { "max" }),
                format!("limits {min}..{max} must lie within the URDF's {lo}..{hi}"),
            ));
        }
        let h = file
            .home
            .get(name)
            .copied()
            .unwrap_or(0.0_f32.clamp(min, max));
        if !(min..=max).contains(&h) {
            return Err(at(
                whole.clone(),
                &format!("home.{name}"),
                format!("home {h} is outside the joint's limits {min}..{max}"),
            ));
        }
        joints.push((
            joint.name.clone(),
            min,
            max,
            joint.limit.map(|l| l.velocity),
        ));
        home.push(h);
    }
    if let Some(name) = file.home.keys().find(|n| !file.servo.contains_key(*n)) {
        return Err(at(
            whole.clone(),
            &format!("home.{name}"),
            format!("`{name}` has no servo"),
        ));
    }
    // The URDF's order (from the root out), so the slots follow the body.
    let order = |n: &str| urdf.joints.iter().position(|j| j.name == n);
    let mut slots: Vec<usize> = (0..joints.len()).collect();
    slots.sort_by_key(|&i| order(&joints[i].0));
    let velocity = file.max_velocity_dps.or_else(|| {
        joints
            .iter()
            .filter_map(|j| j.3.filter(|&v| v > 0.0))
            .map(|v| v.to_degrees() as f32)
            .reduce(f32::min)
    });
    let Some(max_velocity_dps) = velocity else {
        return Err(at(whole, "max_velocity_dps", "the URDF gives no joint velocity: say the fastest a joint may move, degrees per second".into()));
    };
    if let Some(figure) = &file.figure
        && let Err((key, message)) = figure.check(&urdf)
    {
        return Err(at(whole, &key, message));
    }
    for (k, foot) in file.foot.iter().enumerate() {
        if !urdf.links.contains(&foot.link) {
            return Err(at(
                whole.clone(),
                &format!("foot.{k}.link"),
                format!(
                    "{} has no link `{}`: {}",
                    urdf.name,
                    foot.link,
                    config::DidYouMean::among(&foot.link, urdf.links.iter().map(String::as_str))
                ),
            ));
        }
        if foot.sole.len() < 3 || foot.sole.iter().flatten().any(|x| !x.is_finite()) {
            return Err(at(
                whole.clone(),
                &format!("foot.{k}.sole"),
                "a sole is at least 3 corners [x, y, z], metres".into(),
            ));
        }
    }
    let balance = file.balance.clone().unwrap_or_default();
    if !(balance.min_margin_m.is_finite() && balance.min_margin_m >= 0.0) {
        return Err(at(
            whole.clone(),
            "balance.min_margin_m",
            "the margin must be 0 or more, metres".into(),
        ));
    }
    if let Some(j) = balance.joints.iter().find(|j| !file.servo.contains_key(*j)) {
        return Err(at(
            whole.clone(),
            "balance.joints",
            format!("`{j}` is not a joint with a servo"),
        ));
    }
    let n = joints.len();
    let file_motions = file.motions.clone();
    let profile = RobotProfile {
        name: file.name,
        boards: 1,
        slots_per_board: n,
        home: slots.iter().map(|&i| home[i]).collect(),
        max_velocity_dps,
        joints: slots
            .iter()
            .enumerate()
            .map(|(slot, &i)| Joint {
                slot,
                name: joints[i].0.clone(),
                min: joints[i].1,
                max: joints[i].2,
            })
            .collect(),
        timing: Timing::default(),
        kinematics: None,
        mirror: file.mirror,
        body: file.figure,
        verbs: Verbs::default(),
        stand: super::balance::Stand {
            feet: file.foot,
            balance,
        },
        urdf: Some(urdf),
        servos: Some(ServoMap {
            buses: file.bus,
            servos: file
                .servo
                .into_iter()
                .map(|(k, v)| (k, v.into_inner()))
                .collect(),
        }),
    };
    let mut profile = profile;
    profile.check(path)?;
    if let Some(dir) = &file_motions {
        profile.verbs = verbs(&profile, &beside, dir)?;
    }
    Ok(profile)
}

/// The robot's own motions (`DIR/*.csv`) and postures (`DIR/postures/*.csv`), each driving only
/// its joints.
fn verbs(robot: &RobotProfile, beside: &Beside<'_>, dir: &str) -> Result<Verbs, ConfigError> {
    let mut verbs = Verbs::default();
    let stem = |p: &Path| {
        p.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let foreign = |p: &Path, names: Vec<&str>| -> Result<(), ConfigError> {
        match names.into_iter().find(|n| robot.joint(n).is_none()) {
            Some(n) => Err(ConfigError::invalid(
                p,
                None,
                "channels",
                format!("`{n}` is not a joint of the {}", robot.name),
            )),
            None => Ok(()),
        }
    };
    for (p, text) in beside.csvs(dir)? {
        let motion = crate::formats::csv::parse(&text, &p)
            .map_err(|e| ConfigError::invalid(&p, e.line, "motion", e.kind.to_string()))?;
        foreign(
            &p,
            motion.channels.iter().map(|c| c.name.as_str()).collect(),
        )?;
        verbs.motions.insert(stem(&p), motion);
    }
    for (p, text) in beside.csvs(&format!("{dir}/postures"))? {
        let posture = crate::posture::Posture::parse(&text, &p)?;
        foreign(&p, posture.angles.iter().map(|(j, _)| j.as_str()).collect())?;
        verbs.postures.insert(stem(&p), posture);
    }
    Ok(verbs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-joint arm (the shoulder ±90°, the elbow 0..150°, 2 rad/s) for robot files to map.
    const ARM: &str = r#"<robot name="arm">
  <link name="base"/><link name="upper"/><link name="fore"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="0.5 0 0"/><parent link="upper"/><child link="fore"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="2.6179938779914944" velocity="3"/>
  </joint>
</robot>"#;

    const FILE: &str = r#"name = "Arm"
urdf = "arm.urdf"

[bus.main]
protocol = 2
baud = 1000000

[servo]
elbow = { bus = "main", id = 2, model = "XM430-W350", direction = -1, offset = 10 }
shoulder = { bus = "main", id = 1, model = "XM430-W350", max = 45 }
"#;

    /// The robot file `text` beside the arm's URDF.
    fn robot(text: &str) -> Result<RobotProfile, ConfigError> {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("arm.urdf"), ARM).unwrap();
        profile(text, Path::new("arm.toml"), Beside::Folder(dir.path()))
    }

    #[test]
    fn a_robot_file_makes_a_profile_of_its_urdfs_joints() {
        let p = robot(FILE).unwrap();
        // The URDF's order, its limits in degrees (the shoulder narrowed), home 0 inside them,
        // and the slowest joint's top speed: 2 rad/s is 114.59°/s.
        let joints: Vec<(&str, usize, f32, f32)> = p
            .joints
            .iter()
            .map(|j| (j.name.as_str(), j.slot, j.min, j.max))
            .collect();
        assert_eq!(
            joints,
            [("shoulder", 0, -90.0, 45.0), ("elbow", 1, 0.0, 150.0)]
        );
        assert_eq!(p.home, [0.0, 0.0]);
        assert!(
            (p.max_velocity_dps - 114.591_56).abs() < 1e-3,
            "{}",
            p.max_velocity_dps
        );
        let elbow = &p.servos.as_ref().unwrap().servos["elbow"];
        // direction × (joint + offset): the elbow at 30° is the servo at −40°, and back.
        assert_eq!(elbow.servo_deg(30.0), -40.0);
        assert_eq!(elbow.joint_deg(-40.0), 30.0);
        assert!(p.urdf.is_some());
    }

    #[test]
    fn a_bad_robot_file_says_where_and_what() {
        let cases = [
            (
                FILE.replace("elbow = {", "elbo = {"),
                9,
                "no moving joint `elbo`: did you mean `elbow`? its joints are shoulder, elbow",
            ),
            (
                FILE.replace("id = 1,", "id = 2,"),
                10,
                "id 2 on bus `main` is `elbow`'s too",
            ),
            (
                FILE.replace("direction = -1", "direction = 2"),
                9,
                "direction 2 is neither 1 nor -1",
            ),
            (
                FILE.replace("max = 45", "max = 100"),
                10,
                "within the URDF's -90..90",
            ),
            (
                FILE.replace(r#"bus = "main", id = 1"#, r#"bus = "arms", id = 1"#),
                10,
                "no [bus.arms]",
            ),
            (
                FILE.replace("protocol = 2", "protocol = 3"),
                5,
                "protocol 3 is neither 1 nor 2",
            ),
        ];
        for (text, line, what) in cases {
            let e = robot(&text).unwrap_err();
            assert!(e.to_string().contains(what), "{e}");
            assert_eq!(e.line, Some(line), "{e}");
        }
    }

    #[test]
    fn a_robot_files_own_motions_and_postures_drive_only_its_joints() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("arm.urdf"), ARM).unwrap();
        let own = dir.path().join("arm");
        std::fs::create_dir_all(own.join("postures")).unwrap();
        std::fs::write(own.join("greet.csv"), "# rate_hz: 2\nelbow\n0\n90\n").unwrap();
        std::fs::write(own.join("postures/tired.csv"), "shoulder\n-30\n").unwrap();
        let text = FILE.replace(
            "urdf = \"arm.urdf\"",
            "urdf = \"arm.urdf\"\nmotions = \"arm\"",
        );
        let file = dir.path().join("arm.toml");
        let p = profile(&text, &file, Beside::Folder(dir.path())).unwrap();
        assert_eq!(
            p.basic_motion("greet")
                .unwrap()
                .channel("elbow")
                .unwrap()
                .samples,
            [0.0, 90.0]
        );
        assert_eq!(
            p.posture("tired").unwrap().angles,
            [("shoulder".to_string(), -30.0)]
        );
        // A name it has no motion of is the bundled one.
        assert!(
            p.basic_motion("bow")
                .unwrap()
                .channel("left_hip_flexion")
                .is_some()
        );
        // A motion of a joint it lacks is refused, by file.
        std::fs::write(own.join("kick.csv"), "# rate_hz: 2\nknee\n0\n").unwrap();
        let e = profile(&text, &file, Beside::Folder(dir.path()))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("kick.csv") && e.contains("`knee` is not a joint of the Arm"),
            "{e}"
        );
    }
}
