//! A robot described by URDF: its links and joints, read from the XML, and forward kinematics
//! from the joints' origins and axes (docs/robots.md).
//!
//! What is read of a URDF file: `<robot name>`, each `<link name>` with its `<inertial>` (`<origin
//! xyz rpy>`, `<mass value>`, `<inertia ixx ixy ixz iyy iyz izz>`: what balance needs), and each
//! `<joint name type>` with its `<parent link>`, `<child link>`, `<origin xyz rpy>`, `<axis xyz>`
//! and `<limit lower upper velocity>`. Geometry, meshes, transmissions and Gazebo tags are not
//! needed to pose the robot and are skipped. Units are the URDF's: metres, radians, kilograms.
//!
//! The pose of a child link in its parent's frame is `origin · motion(q)`: the joint's origin
//! (translation `xyz`, then the fixed-axis roll-pitch-yaw `rpy`, R = Rz(yaw)·Ry(pitch)·Rx(roll)),
//! then a rotation by `q` about `axis` (revolute, continuous) or a translation by `q` along it
//! (prismatic). Fixed, floating and planar joints are posed at their origin: a floating or planar
//! joint's configuration is not part of a joint-angle signal, so it is read at zero.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use quick_xml::events::{BytesStart, Event};
use quick_xml::reader::Reader;

/// How a joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Turns about its axis within its limits.
    Revolute,
    /// Turns about its axis without limits.
    Continuous,
    /// Slides along its axis within its limits.
    Prismatic,
    /// Does not move.
    Fixed,
    /// Six degrees of freedom (posed at its origin).
    Floating,
    /// Moves in the plane normal to its axis (posed at its origin).
    Planar,
}

impl JointKind {
    fn parse(s: &str) -> Option<JointKind> {
        Some(match s {
            "revolute" => JointKind::Revolute,
            "continuous" => JointKind::Continuous,
            "prismatic" => JointKind::Prismatic,
            "fixed" => JointKind::Fixed,
            "floating" => JointKind::Floating,
            "planar" => JointKind::Planar,
            _ => return None,
        })
    }

    /// Whether one value (an angle or a length) poses the joint.
    pub fn moves(self) -> bool {
        matches!(
            self,
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic
        )
    }
}

/// A joint's range: radians (metres for a prismatic joint), and its top speed per second.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// The lowest value.
    pub lower: f64,
    /// The highest value.
    pub upper: f64,
    /// The fastest it may move, per second (0 when the file gives none).
    pub velocity: f64,
}

/// One joint of a URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfJoint {
    /// The joint's name: the channel a motion drives it by.
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// The link it hangs from.
    pub parent: String,
    /// The link it moves.
    pub child: String,
    /// The child's frame in the parent's at zero.
    pub origin: Isometry3<f64>,
    /// The axis it turns about or slides along, in the child's frame (unit length).
    pub axis: Unit<Vector3<f64>>,
    /// Its range (revolute and prismatic joints have one).
    pub limit: Option<Limit>,
    /// The file's line the joint starts on.
    pub line: usize,
}

impl UrdfJoint {
    /// The child link's pose in the parent's frame at joint value `q` (radians or metres).
    pub fn transform(&self, q: f64) -> Isometry3<f64> {
        let motion = match self.kind {
            JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
            JointKind::Fixed | JointKind::Floating | JointKind::Planar => Isometry3::identity(),
        };
        self.origin * motion
    }
}

/// A link's mass and how it is spread (`<inertial>`).
#[derive(Debug, Clone, PartialEq)]
pub struct Inertial {
    /// kg (0 or more).
    pub mass: f64,
    /// The centre of mass and the inertia's axes, in the link's frame.
    pub origin: Isometry3<f64>,
    /// The inertia about the centre of mass in `origin`'s axes, kg·m².
    pub inertia: Matrix3<f64>,
    /// The file's line the `<inertial>` starts on.
    pub line: usize,
}

/// A robot read from URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct Urdf {
    /// `<robot name>`.
    pub name: String,
    /// The link no joint moves: the base every pose is given in.
    pub root: String,
    /// Every link, in the file's order.
    pub links: Vec<String>,
    /// Each link's `<inertial>`, in [`Urdf::links`] order (`None`: the file gives none).
    pub inertials: Vec<Option<Inertial>>,
    /// Every joint, each after the joint that moves its parent (so poses compose in order).
    pub joints: Vec<UrdfJoint>,
}

/// A URDF that cannot be read or posed: where and what.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct UrdfError {
    /// The file.
    pub path: PathBuf,
    /// The 1-based line, when the problem is on one.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl Urdf {
    /// Reads a URDF file.
    pub fn load(path: &Path) -> Result<Urdf, UrdfError> {
        let text = adverb_limits::read_text(path).map_err(|e| UrdfError {
            path: path.to_path_buf(),
            line: None,
            message: e.to_string(),
        })?;
        Urdf::parse(&text, path)
    }

    /// Parses URDF text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Urdf, UrdfError> {
        let fail = |line: Option<usize>, message: String| UrdfError {
            path: path.to_path_buf(),
            line,
            message,
        };
        let raw = read_elements(text).map_err(|(line, m)| fail(Some(line), m))?;
        let mut name = None;
        let mut links = Vec::new();
        let mut joints = Vec::new();
        for e in &raw {
            match (e.path.as_slice(), e.name.as_str()) {
                ([], "robot") => name = Some(e.attr("name").unwrap_or_default().to_string()),
                ([r], "link") if r == "robot" => {
                    let n = e.required("name").map_err(|m| fail(Some(e.line), m))?;
                    links.push((n.to_string(), e.line, None));
                }
                ([r, l], "inertial") if r == "robot" && l == "link" => {
                    let link = links.last_mut().expect("an inertial's link comes first");
                    link.2 = Some(Inertial {
                        mass: 0.0,
                        origin: Isometry3::identity(),
                        inertia: Matrix3::zeros(),
                        line: e.line,
                    });
                }
                ([r, l, i], _) if r == "robot" && l == "link" && i == "inertial" => {
                    let (name, _, inertial) =
                        links.last_mut().expect("an inertial's link comes first");
                    if let Some(inertial) = inertial {
                        take_inertial(inertial, e)
                            .map_err(|m| fail(Some(e.line), format!("link `{name}`: {m}")))?;
                    }
                }
                ([r], "joint") if r == "robot" => {
                    joints.push(PartialJoint::start(e).map_err(|m| fail(Some(e.line), m))?)
                }
                ([r, j], _) if r == "robot" && j == "joint" => {
                    let joint = joints
                        .last_mut()
                        .expect("a joint's child follows its start");
                    joint.take(e).map_err(|m| fail(Some(e.line), m))?;
                }
                _ => {}
            }
        }
        let name = name.ok_or_else(|| fail(None, "no <robot> element".into()))?;
        let joints = joints
            .into_iter()
            .map(|j| j.finish().map_err(|(line, m)| fail(Some(line), m)))
            .collect::<Result<Vec<_>, _>>()?;
        Urdf::tree(name, links, joints).map_err(|(line, m)| fail(line, m))
    }

    /// Checks the links and joints form one tree and orders the joints from the root out.
    fn tree(
        name: String,
        links: Vec<(String, usize, Option<Inertial>)>,
        joints: Vec<UrdfJoint>,
    ) -> Result<Urdf, (Option<usize>, String)> {
        let mut known = HashSet::new();
        for (link, line, _) in &links {
            if !known.insert(link.as_str()) {
                return Err((Some(*line), format!("link `{link}` is defined twice")));
            }
        }
        let mut names = HashSet::new();
        let mut parent_of = HashMap::new();
        for j in &joints {
            if !names.insert(j.name.as_str()) {
                return Err((Some(j.line), format!("joint `{}` is defined twice", j.name)));
            }
            for link in [&j.parent, &j.child] {
                if !known.contains(link.as_str()) {
                    return Err((
                        Some(j.line),
                        format!("joint `{}`: no link `{link}`", j.name),
                    ));
                }
            }
            if parent_of.insert(j.child.as_str(), j).is_some() {
                return Err((
                    Some(j.line),
                    format!("link `{}` is the child of two joints", j.child),
                ));
            }
        }
        let roots: Vec<&str> = links
            .iter()
            .map(|(l, _, _)| l.as_str())
            .filter(|l| !parent_of.contains_key(l))
            .collect();
        let root = match roots.as_slice() {
            [root] => root.to_string(),
            [] => {
                return Err((
                    None,
                    "every link is some joint's child: the joints form a loop".into(),
                ));
            }
            many => {
                return Err((
                    None,
                    format!(
                        "{} links have no parent joint ({}): a robot is one tree",
                        many.len(),
                        many.join(", ")
                    ),
                ));
            }
        };
        // From the root out, each joint after the one that moves its parent; a joint never
        // reached hangs on a loop.
        let mut ordered: Vec<UrdfJoint> = Vec::with_capacity(joints.len());
        let mut frontier = vec![root.clone()];
        while let Some(link) = frontier.pop() {
            for j in joints.iter().filter(|j| j.parent == link) {
                frontier.push(j.child.clone());
                ordered.push(j.clone());
            }
        }
        if let Some(j) = joints
            .iter()
            .find(|j| !ordered.iter().any(|o| o.name == j.name))
        {
            return Err((
                Some(j.line),
                format!("joint `{}` is on a loop of links", j.name),
            ));
        }
        let (links, inertials) = links.into_iter().map(|(l, _, i)| (l, i)).unzip();
        Ok(Urdf {
            name,
            root,
            links,
            inertials,
            joints: ordered,
        })
    }

    /// The joint named `name`.
    pub fn joint(&self, name: &str) -> Option<&UrdfJoint> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// The joints from link `from` down to link `to`, in order: `None` unless `from` is `to`
    /// or one of its ancestors.
    pub fn path(&self, from: &str, to: &str) -> Option<Vec<&UrdfJoint>> {
        let mut path = Vec::new();
        let mut link = to;
        while link != from {
            let joint = self.joints.iter().find(|j| j.child == link)?;
            path.push(joint);
            link = &joint.parent;
        }
        path.reverse();
        Some(path)
    }

    /// Every link's pose in the root's frame, in [`Urdf::links`] order, with each joint at
    /// `value(name)` (radians or metres; a joint without a value is at 0).
    pub fn link_poses(&self, value: impl Fn(&str) -> Option<f64>) -> Vec<(String, Isometry3<f64>)> {
        let mut pose: HashMap<&str, Isometry3<f64>> = HashMap::new();
        pose.insert(self.root.as_str(), Isometry3::identity());
        for j in &self.joints {
            let parent = pose[j.parent.as_str()];
            let q = if j.kind.moves() {
                value(&j.name).unwrap_or(0.0)
            } else {
                0.0
            };
            pose.insert(j.child.as_str(), parent * j.transform(q));
        }
        self.links
            .iter()
            .map(|l| (l.clone(), pose[l.as_str()]))
            .collect()
    }

    /// Every link's origin in the root's frame (metres), as [`Urdf::link_poses`].
    pub fn link_positions(
        &self,
        value: impl Fn(&str) -> Option<f64>,
    ) -> Vec<(String, Point3<f64>)> {
        self.link_poses(value)
            .into_iter()
            .map(|(l, p)| (l, Point3::from(p.translation.vector)))
            .collect()
    }
}

/// One element of interest: its name, the names of the elements around it, its attributes and
/// its line.
struct Element {
    name: String,
    path: Vec<String>,
    attrs: Vec<(String, String)>,
    line: usize,
}

impl Element {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn required(&self, key: &str) -> Result<&str, String> {
        self.attr(key)
            .ok_or_else(|| format!("<{}> has no `{key}` attribute", self.name))
    }

    /// Attribute `key` as `N` numbers separated by spaces.
    fn numbers<const N: usize>(&self, key: &str) -> Result<Option<[f64; N]>, String> {
        let Some(text) = self.attr(key) else {
            return Ok(None);
        };
        let bad = || {
            format!(
                "<{} {key}=\"{text}\">: {N} numbers were expected",
                self.name
            )
        };
        let values: Vec<f64> = text
            .split_whitespace()
            .map(|w| w.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(bad)?;
        values.try_into().map(Some).map_err(|_| bad())
    }
}

/// The elements of the document down to `robot/joint/*` and `robot/link/inertial/*` (deeper
/// ones are not needed), each
/// with its line; or the line and message of the first XML error.
fn read_elements(text: &str) -> Result<Vec<Element>, (usize, String)> {
    let mut reader = Reader::from_str(text);
    reader.config_mut().check_end_names = true;
    let line_at = |offset: u64| {
        let end = (offset as usize).min(text.len());
        1 + text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
    };
    let mut path: Vec<String> = Vec::new();
    let mut out = Vec::new();
    loop {
        let at = reader.buffer_position();
        let event = reader.read_event().map_err(|e| {
            (
                line_at(reader.error_position()),
                format!("not well-formed XML: {e}"),
            )
        })?;
        let mut take = |start: &BytesStart<'_>, path: &[String]| {
            if path.len() <= 2 || (path.len() == 3 && path[1] == "link" && path[2] == "inertial") {
                out.push(Element {
                    name: start.local_name().as_ref().to_string(),
                    path: path.to_vec(),
                    attrs: start
                        .attributes()
                        .flatten()
                        .map(|a| {
                            let value = a
                                .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                                .map(|v| v.into_owned())
                                .unwrap_or_else(|_| a.value.to_string());
                            (a.key.local_name().as_ref().to_string(), value)
                        })
                        .collect(),
                    line: line_at(at),
                });
            }
        };
        match event {
            Event::Start(s) => {
                if path.len() >= adverb_limits::MAX_NESTING {
                    return Err((
                        line_at(at),
                        format!("elements nested deeper than {}", adverb_limits::MAX_NESTING),
                    ));
                }
                take(&s, &path);
                path.push(s.local_name().as_ref().to_string());
            }
            Event::Empty(s) => take(&s, &path),
            Event::End(_) => {
                path.pop();
            }
            Event::Eof => return Ok(out),
            _ => {}
        }
    }
}

/// Reads one element inside an `<inertial>`: its origin, mass or inertia.
fn take_inertial(inertial: &mut Inertial, e: &Element) -> Result<(), String> {
    match e.name.as_str() {
        "origin" => {
            let [x, y, z] = e.numbers::<3>("xyz")?.unwrap_or_default();
            let [roll, pitch, yaw] = e.numbers::<3>("rpy")?.unwrap_or_default();
            inertial.origin = Isometry3::from_parts(
                Translation3::new(x, y, z),
                UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            );
        }
        "mass" => {
            let [mass] = e.numbers::<1>("value")?.ok_or("<mass> has no `value`")?;
            if mass < 0.0 {
                return Err(format!("its mass {mass} kg is negative"));
            }
            inertial.mass = mass;
        }
        "inertia" => {
            let mut v = [0.0; 6];
            for (slot, key) in v.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
                *slot = e.numbers::<1>(key)?.map_or(0.0, |[x]| x);
            }
            let [xx, xy, xz, yy, yz, zz] = v;
            inertial.inertia = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        }
        _ => {}
    }
    Ok(())
}

/// A joint as its elements are read.
struct PartialJoint {
    name: String,
    kind: JointKind,
    line: usize,
    parent: Option<String>,
    child: Option<String>,
    origin: Isometry3<f64>,
    axis: Option<(Vector3<f64>, usize)>,
    limit: Option<Limit>,
}

impl PartialJoint {
    fn start(e: &Element) -> Result<PartialJoint, String> {
        let name = e.required("name")?.to_string();
        let kind = e.required("type")?;
        let kind = JointKind::parse(kind).ok_or_else(|| {
            format!("joint `{name}`: type `{kind}` is none of revolute, continuous, prismatic, fixed, floating, planar")
        })?;
        Ok(PartialJoint {
            name,
            kind,
            line: e.line,
            parent: None,
            child: None,
            origin: Isometry3::identity(),
            axis: None,
            limit: None,
        })
    }

    fn take(&mut self, e: &Element) -> Result<(), String> {
        let joint = &self.name;
        let context = |m: String| format!("joint `{joint}`: {m}");
        match e.name.as_str() {
            "parent" => self.parent = Some(e.required("link").map_err(context)?.to_string()),
            "child" => self.child = Some(e.required("link").map_err(context)?.to_string()),
            "origin" => {
                let [x, y, z] = e.numbers::<3>("xyz").map_err(context)?.unwrap_or_default();
                let [roll, pitch, yaw] =
                    e.numbers::<3>("rpy").map_err(context)?.unwrap_or_default();
                self.origin = Isometry3::from_parts(
                    Translation3::new(x, y, z),
                    UnitQuaternion::from_euler_angles(roll, pitch, yaw),
                );
            }
            "axis" => {
                let xyz = e
                    .numbers::<3>("xyz")
                    .map_err(context)?
                    .unwrap_or([1.0, 0.0, 0.0]);
                self.axis = Some((Vector3::from(xyz), e.line));
            }
            "limit" => {
                let number = |key: &str| -> Result<Option<f64>, String> {
                    Ok(e.numbers::<1>(key).map_err(context)?.map(|[v]| v))
                };
                self.limit = Some(Limit {
                    lower: number("lower")?.unwrap_or(0.0),
                    upper: number("upper")?.unwrap_or(0.0),
                    velocity: number("velocity")?.unwrap_or(0.0),
                });
            }
            _ => {}
        }
        Ok(())
    }

    fn finish(self) -> Result<UrdfJoint, (usize, String)> {
        let name = &self.name;
        let missing = |what: &str| {
            (
                self.line,
                format!("joint `{name}` has no <{what} link=\"…\">"),
            )
        };
        let parent = self.parent.clone().ok_or_else(|| missing("parent"))?;
        let child = self.child.clone().ok_or_else(|| missing("child"))?;
        let (axis, axis_line) = self.axis.unwrap_or((Vector3::x(), self.line));
        let axis = Unit::try_new(axis, 1e-12)
            .ok_or_else(|| (axis_line, format!("joint `{name}`: its axis is zero")))?;
        let bounded = matches!(self.kind, JointKind::Revolute | JointKind::Prismatic);
        if bounded {
            let l = self.limit.ok_or_else(|| {
                (
                    self.line,
                    format!("joint `{name}`: a {:?} joint needs a <limit>", self.kind)
                        .to_lowercase(),
                )
            })?;
            if l.lower > l.upper {
                return Err((
                    self.line,
                    format!(
                        "joint `{name}`: its limit's lower {} is above its upper {}",
                        l.lower, l.upper
                    ),
                ));
            }
        }
        Ok(UrdfJoint {
            name: self.name,
            kind: self.kind,
            parent,
            child,
            origin: self.origin,
            axis,
            limit: if bounded { self.limit } else { None },
            line: self.line,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Urdf, UrdfError> {
        Urdf::parse(text, Path::new("test.urdf"))
    }

    /// A two-link arm worked by hand: the shoulder at (0, 0, 1) turning about z, the elbow 0.5 m
    /// out along x turning about y, the hand 0.3 m further.
    const ARM: &str = r#"<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper"><visual><origin xyz="9 9 9"/></visual></link>
  <link name="fore"/>
  <link name="hand"/>
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="0.5 0 0"/>
    <parent link="upper"/><child link="fore"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3"/>
  </joint>
  <joint name="wrist" type="fixed">
    <origin xyz="0.3 0 0"/>
    <parent link="fore"/><child link="hand"/>
  </joint>
</robot>"#;

    fn at(poses: &[(String, Point3<f64>)], link: &str) -> Point3<f64> {
        poses.iter().find(|(l, _)| l == link).unwrap().1
    }

    #[test]
    fn a_two_link_arm_is_posed_as_worked_by_hand() {
        let urdf = parse(ARM).unwrap();
        assert_eq!(urdf.root, "base");
        assert_eq!(urdf.joints.len(), 3);
        // Shoulder 90° about z: the arm points along +y. Elbow 90° about y (which the
        // shoulder turned to −x): x → −z, so the forearm points down.
        let half_pi = std::f64::consts::FRAC_PI_2;
        let poses = urdf.link_positions(|j| match j {
            "shoulder" | "elbow" => Some(half_pi),
            _ => None,
        });
        let close = |p: Point3<f64>, q: [f64; 3]| (p - Point3::from(q)).norm() < 1e-12;
        assert!(close(at(&poses, "base"), [0.0, 0.0, 0.0]));
        assert!(close(at(&poses, "upper"), [0.0, 0.0, 1.0]));
        assert!(
            close(at(&poses, "fore"), [0.0, 0.5, 1.0]),
            "{:?}",
            at(&poses, "fore")
        );
        assert!(
            close(at(&poses, "hand"), [0.0, 0.5, 0.7]),
            "{:?}",
            at(&poses, "hand")
        );
        // At zero it is straight out along x; the visual's origin is not the joint's.
        let zero = urdf.link_positions(|_| None);
        assert!(close(at(&zero, "hand"), [0.8, 0.0, 1.0]));
        let limit = urdf.joint("shoulder").unwrap().limit.unwrap();
        assert_eq!((limit.lower, limit.upper, limit.velocity), (-3.0, 3.0, 2.0));
    }

    #[test]
    fn rpy_is_fixed_axis_roll_then_pitch_then_yaw() {
        // rpy = (90°, 0, 90°): roll takes y to z, then yaw takes x to y. A child point 1 m
        // along its y ends at the parent's z; 1 m along its x at the parent's y.
        let text = ARM.replace(
            r#"<origin xyz="0 0 1" rpy="0 0 0"/>"#,
            r#"<origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>"#,
        );
        let urdf = parse(&text).unwrap();
        let r = urdf.joint("shoulder").unwrap().origin.rotation;
        assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-12);
        assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn the_bundled_poppy_humanoid_has_its_25_joints_from_the_pelvis() {
        let robot = crate::robot::RobotProfile::resolve("poppy-humanoid").unwrap();
        let urdf = robot.urdf.unwrap();
        assert_eq!(urdf.name, "Poppy_Humanoid");
        assert_eq!(urdf.root, "pelvis");
        assert_eq!(urdf.joints.len(), 25);
        assert!(urdf.joints.iter().all(|j| j.kind == JointKind::Revolute));
        let knee = urdf.joint("r_knee_y").unwrap();
        assert_eq!(
            (knee.parent.as_str(), knee.child.as_str()),
            ("r_thigh", "r_shin")
        );
        assert_eq!(knee.limit.unwrap().upper, 0.0610865238198);
    }

    /// The elbow made prismatic slides the forearm along its axis, the upper link's y.
    #[test]
    fn a_prismatic_joint_slides_along_its_axis() {
        let text = ARM.replace(
            r#"name="elbow" type="revolute""#,
            r#"name="elbow" type="prismatic""#,
        );
        let urdf = parse(&text).unwrap();
        let poses = urdf.link_positions(|j| (j == "elbow").then_some(0.25));
        assert!((at(&poses, "fore") - Point3::new(0.5, 0.25, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn a_links_inertial_is_read_and_a_negative_mass_refused_by_link_and_line() {
        let with = ARM.replace(
            r#"<link name="fore"/>"#,
            "<link name=\"fore\">\n  <inertial>\n    <origin xyz=\"0.1 0 0\" rpy=\"0 0 1.5707963267948966\"/>\n    <mass value=\"0.5\"/>\n    <inertia ixx=\"1\" ixy=\"0.1\" ixz=\"0\" iyy=\"2\" iyz=\"0\" izz=\"3\"/>\n  </inertial>\n</link>",
        );
        let urdf = parse(&with).unwrap();
        let fore = urdf.links.iter().position(|l| l == "fore").unwrap();
        let inertial = urdf.inertials[fore].as_ref().unwrap();
        assert_eq!(inertial.mass, 0.5);
        assert_eq!(inertial.line, 6);
        assert_eq!(
            inertial.origin.translation.vector,
            Vector3::new(0.1, 0.0, 0.0)
        );
        assert_eq!(inertial.inertia[(0, 1)], 0.1);
        assert_eq!(inertial.inertia[(1, 0)], 0.1);
        assert_eq!(inertial.inertia[(2, 2)], 3.0);
        assert!(urdf.inertials[0].is_none(), "the base gives none");
        let e = parse(&with.replace(r#"value="0.5""#, r#"value="-0.5""#)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "test.urdf:8: link `fore`: its mass -0.5 kg is negative"
        );
        let e = parse(&with.replace(r#"value="0.5""#, r#"value="NaN""#)).unwrap_err();
        assert_eq!(e.line, Some(8), "{e}");
        assert!(e.to_string().contains("link `fore`"), "{e}");
    }

    #[test]
    fn a_bad_file_says_where_and_what() {
        let cases = [
            (
                ARM.replace(r#"<child link="fore"/>"#, r#"<child link="forearm"/>"#),
                13,
                "no link `forearm`",
            ),
            (
                ARM.replace(r#"type="fixed""#, r#"type="hinge""#),
                19,
                "type `hinge`",
            ),
            (
                ARM.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#),
                16,
                "axis is zero",
            ),
            (
                ARM.replace(
                    r#"<origin xyz="0.5 0 0"/>"#,
                    r#"<origin xyz="0.5 zero 0"/>"#,
                ),
                14,
                "3 numbers",
            ),
            (
                ARM.replace(r#"<limit lower="-3" upper="3"/>"#, ""),
                13,
                "needs a <limit>",
            ),
            (
                ARM.replace(
                    r#"<limit lower="-3" upper="3"/>"#,
                    r#"<limit lower="1" upper="-1"/>"#,
                ),
                13,
                "lower 1 is above",
            ),
            (
                ARM.replace(r#"<child link="hand"/>"#, r#"<child link="upper"/>"#),
                19,
                "child of two joints",
            ),
            (
                ARM.replace("</joint>\n</robot>", "</joint>\n</robt>"),
                23,
                "not well-formed",
            ),
        ];
        for (text, line, what) in cases {
            let e = parse(&text).unwrap_err();
            assert_eq!(e.line, Some(line), "{e}");
            assert!(e.to_string().contains(what), "{e}");
            assert!(
                e.to_string().starts_with(&format!("test.urdf:{line}: ")),
                "{e}"
            );
        }
        let two_roots = ARM.replace(
            r#"<link name="hand"/>"#,
            "<link name=\"hand\"/><link name=\"loose\"/>",
        );
        let e = parse(&two_roots).unwrap_err();
        assert!(e.to_string().contains("base, loose"), "{e}");
    }
}
