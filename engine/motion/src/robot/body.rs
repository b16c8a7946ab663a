//! A robot's figure: the limbs it is drawn with (`adverb figure`, the studio's 3D view) and
//! planted on (the stance foot), posed from a frame's joint angles. A servo-board profile gives
//! its limbs as Denavit-Hartenberg chains (`[kinematics]`, [`Body`]); a robot file gives them as
//! paths through its URDF's links (`[figure]`, [`UrdfBody`]). Either way a pose is the same
//! [`LimbPose`]s, in the body frame (x forward, y left, z up), millimetres.

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix4, Point3, Rotation3, Vector3};
use serde::Deserialize;

use super::RobotProfile;
use super::kinematics::{Body, BodyError, LimbPose, plant};
use super::urdf::Urdf;

/// The view of a servo-board profile's figure: half its extent and its floor, millimetres.
pub const DH_VIEW: (f64, f64) = (210.0, -160.0);

/// A robot file's figure: limbs as paths of URDF links.
///
/// ```toml
/// [figure]
/// forward = "-y"          # the URDF axis the robot faces; z is up
/// head_radius = 0.045     # metres
/// torso = ["left_arm", "right_arm", "right_leg", "left_leg"]
/// stance = ["left_leg", "right_leg"]
///
/// [[figure.limb]]
/// name = "left_arm"
/// from = "l_shoulder"     # a link, drawn from its origin
/// to = "l_forearm"        # a link below it
/// tip = [0.0, 0.1, 0.0]   # a point in the last link's frame, metres (the hand)
/// ```
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfBody {
    /// The URDF axis the robot faces: `x`, `-x`, `y` or `-y` (URDF's own convention is `x`).
    #[serde(default = "ros_forward")]
    pub forward: String,
    /// The head's radius, metres, drawn around the origin of the limb named `head`.
    pub head_radius: f64,
    /// Limbs whose first points, in this order, outline the torso.
    #[serde(default)]
    pub torso: Vec<String>,
    /// Limbs the robot stands on (their last link is the sole).
    #[serde(default)]
    pub stance: Vec<String>,
    /// The limbs, drawn in this order.
    #[serde(rename = "limb")]
    pub limbs: Vec<UrdfLimb>,
}

fn ros_forward() -> String {
    "x".into()
}

/// One limb of a [`UrdfBody`]: the links from `from` down to `to`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfLimb {
    /// e.g. `left_arm`.
    pub name: String,
    /// Its first link.
    pub from: String,
    /// Its last link, `from` or below it.
    pub to: String,
    /// A point in the last link's frame (metres) drawn as one more segment.
    #[serde(default)]
    pub tip: Option<[f64; 3]>,
}

impl UrdfBody {
    /// Checks the figure against `urdf`: each limb a path down the tree, the forward axis one
    /// of four, and the torso's and stance's names limbs. The message says what is wrong.
    pub fn check(&self, urdf: &Urdf) -> Result<(), (String, String)> {
        if rotation(&self.forward).is_none() {
            return Err((
                "figure.forward".into(),
                format!("`{}` is none of x, -x, y, -y", self.forward),
            ));
        }
        if !(self.head_radius.is_finite() && self.head_radius >= 0.0) {
            return Err(("figure.head_radius".into(), "must be 0 or more".into()));
        }
        for limb in &self.limbs {
            let key = format!("figure.limb.{}", limb.name);
            for link in [&limb.from, &limb.to] {
                if !urdf.links.contains(link) {
                    return Err((key, format!("{} has no link `{link}`", urdf.name)));
                }
            }
            if urdf.path(&limb.from, &limb.to).is_none() {
                return Err((
                    key,
                    format!("`{}` is not below `{}` in the URDF", limb.to, limb.from),
                ));
            }
        }
        for (what, names) in [("torso", &self.torso), ("stance", &self.stance)] {
            if let Some(n) = names
                .iter()
                .find(|n| !self.limbs.iter().any(|l| &l.name == *n))
            {
                return Err((format!("figure.{what}"), format!("no limb named `{n}`")));
            }
        }
        Ok(())
    }
}

impl UrdfBody {
    /// The URDF axis the robot faces (x for a `forward` that is none of the four, which
    /// [`UrdfBody::check`] refuses).
    pub fn forward_axis(&self) -> [f64; 3] {
        let r = rotation(&self.forward).unwrap_or_else(Rotation3::identity);
        let axis = r.inverse() * Vector3::x();
        [axis.x, axis.y, axis.z]
    }
}

/// The body frame's rotation from a URDF whose robot faces `forward` (z up in both).
fn rotation(forward: &str) -> Option<Rotation3<f64>> {
    let turn = match forward {
        "x" => 0.0,
        "y" => -90.0,
        "-x" => 180.0,
        "-y" => 90.0,
        _ => return None,
    };
    Some(Rotation3::from_axis_angle(
        &Vector3::z_axis(),
        f64::to_radians(turn),
    ))
}

/// A robot's figure, whichever way it is described.
#[derive(Debug, Clone, Copy)]
pub enum Figure<'a> {
    /// Denavit-Hartenberg limbs (a servo-board profile's `[kinematics]`).
    Dh(&'a Body),
    /// Paths of URDF links (a robot file's `[figure]`).
    Urdf(&'a Urdf, &'a UrdfBody),
}

/// One limb of a figure, for a client that draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct LimbInfo {
    /// Its name.
    pub name: String,
    /// The robot joints that move it (for a URDF limb: those on its path, and the one that
    /// moves its first link).
    pub joints: Vec<String>,
    /// How many points a pose gives it.
    pub points: usize,
}

impl RobotProfile {
    /// The robot's figure, if its profile or robot file describes one.
    pub fn figure(&self) -> Option<Figure<'_>> {
        match (&self.kinematics, &self.urdf, &self.body) {
            (Some(body), _, _) => Some(Figure::Dh(body)),
            (None, Some(urdf), Some(body)) => Some(Figure::Urdf(urdf, body)),
            _ => None,
        }
    }
}

impl Figure<'_> {
    /// Every limb's points for the joint angles `slots` (degrees, one per slot) of `robot`.
    pub fn pose(&self, slots: &[f32], robot: &RobotProfile) -> Result<Vec<LimbPose>, BodyError> {
        match self {
            Figure::Dh(body) => body.pose(slots, &robot.home, |n| robot.joint(n).map(|j| j.slot)),
            Figure::Urdf(urdf, body) => Ok(urdf_pose(urdf, body, slots, robot)),
        }
    }

    /// `pose` planted on the lowest stance limb where it is in `home_pose` (see
    /// [`Body::planted`]).
    pub fn planted(&self, pose: &[LimbPose], home_pose: &[LimbPose]) -> Vec<LimbPose> {
        plant(self.stance(), pose, home_pose)
    }

    fn stance(&self) -> &[String] {
        match self {
            Figure::Dh(body) => &body.stance,
            Figure::Urdf(_, body) => &body.stance,
        }
    }

    /// The limbs whose first points outline the torso.
    pub fn torso(&self) -> &[String] {
        match self {
            Figure::Dh(body) => &body.torso,
            Figure::Urdf(_, body) => &body.torso,
        }
    }

    /// The head's radius, millimetres.
    pub fn head_radius(&self) -> f64 {
        match self {
            Figure::Dh(body) => body.head_radius,
            Figure::Urdf(_, body) => body.head_radius * 1000.0,
        }
    }

    /// Half the extent the figure is drawn in and its floor's height, millimetres, from its
    /// home pose: a servo-board profile's are the KHR-1's (about 340 mm tall, its soles 160 mm
    /// under its body's origin); a URDF figure's are its farthest point with a margin and its
    /// lowest point.
    pub fn view(&self, home: &[LimbPose]) -> (f64, f64) {
        if let Figure::Dh(_) = self {
            return DH_VIEW;
        }
        let points = home.iter().flat_map(|l| &l.points);
        let far = points
            .clone()
            .flat_map(|p| [p.x.abs(), p.y.abs(), p.z.abs()])
            .fold(0.0, f64::max);
        let floor = points.map(|p| p.z).fold(f64::INFINITY, f64::min);
        (far * 1.15, if floor.is_finite() { floor } else { -far })
    }

    /// The limbs, in a pose's order.
    pub fn limbs(&self, robot: &RobotProfile) -> Vec<LimbInfo> {
        match self {
            Figure::Dh(body) => body
                .limbs
                .iter()
                .map(|l| LimbInfo {
                    name: l.name.clone(),
                    joints: l.links.iter().map(|k| k.joint.clone()).collect(),
                    points: 1 + l.links.len() + usize::from(l.tip.is_some()),
                })
                .collect(),
            Figure::Urdf(urdf, body) => body
                .limbs
                .iter()
                .map(|l| {
                    let path = urdf.path(&l.from, &l.to).unwrap_or_default();
                    // The joint that moves its first link moves it too (a shoulder, a hip).
                    let above = urdf.joints.iter().find(|j| j.child == l.from);
                    LimbInfo {
                        name: l.name.clone(),
                        joints: above
                            .into_iter()
                            .chain(path.iter().copied())
                            .filter(|j| robot.joint(&j.name).is_some())
                            .map(|j| j.name.clone())
                            .collect(),
                        points: 1 + path.len() + usize::from(l.tip.is_some()),
                    }
                })
                .collect(),
        }
    }
}

/// The URDF figure's limbs at `slots`: each limb's links from `from` to `to` (and its tip), in
/// the body frame, millimetres.
fn urdf_pose(urdf: &Urdf, body: &UrdfBody, slots: &[f32], robot: &RobotProfile) -> Vec<LimbPose> {
    let angle = |name: &str| {
        robot
            .joint(name)
            .map(|j| f64::from(slots[j.slot]).to_radians())
    };
    let turn = rotation(&body.forward).unwrap_or_else(Rotation3::identity);
    let to_body = |p: &Isometry3<f64>| -> Matrix4<f64> {
        let mut m = turn.to_homogeneous() * p.to_homogeneous();
        for r in 0..3 {
            m[(r, 3)] *= 1000.0;
        }
        m
    };
    let poses: HashMap<String, Matrix4<f64>> = urdf
        .link_poses(angle)
        .iter()
        .map(|(link, p)| (link.clone(), to_body(p)))
        .collect();
    let origin = |m: &Matrix4<f64>| Point3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    body.limbs
        .iter()
        .map(|l| {
            let path = urdf.path(&l.from, &l.to).unwrap_or_default();
            let links =
                std::iter::once(l.from.as_str()).chain(path.iter().map(|j| j.child.as_str()));
            let mut points: Vec<Point3<f64>> = links.map(|link| origin(&poses[link])).collect();
            let end = poses[&l.to];
            if let Some(tip) = l.tip {
                let tip = Point3::from(Vector3::from(tip) * 1000.0);
                points.push(Point3::from_homogeneous(end * tip.to_homogeneous()).unwrap_or(tip));
            }
            LimbPose {
                name: l.name.clone(),
                points,
                end,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poppy() -> RobotProfile {
        RobotProfile::resolve("poppy-humanoid").unwrap()
    }

    fn point(pose: &[LimbPose], limb: &str, i: usize) -> Point3<f64> {
        let l = pose.iter().find(|l| l.name == limb).unwrap();
        l.points[i]
    }

    #[test]
    fn the_poppys_figure_is_its_urdf_turned_to_face_forward_in_millimetres() {
        let robot = poppy();
        let figure = robot.figure().unwrap();
        // The URDF's zero pose (the arms out to the sides).
        let zero = vec![0.0; robot.slots()];
        let home = figure.pose(&zero, &robot).unwrap();
        // The URDF's l_shoulder is at (0.0771, -0.0238, 0.2425) m, its left at +x, facing -y:
        // in the body frame (x forward, y left) that is (23.8, 77.1, 242.5) mm.
        let shoulder = point(&home, "left_arm", 0);
        for (got, want) in [
            (shoulder.x, 23.8),
            (shoulder.y, 77.1),
            (shoulder.z, 242.487474),
        ] {
            assert!((got - want).abs() < 1e-6, "{shoulder:?}");
        }
        // The hand: 100 mm down the straight arm from the elbow (l_forearm at x = 0.2535 m).
        let hand = point(&home, "left_arm", 4);
        assert!((hand.y - 353.5).abs() < 1e-6, "{hand:?}");
        // l_shoulder_x at 90 swings the arm forward (+x), the hand 100 mm before the elbow.
        let mut slots = zero.clone();
        slots[robot.joint("l_shoulder_x").unwrap().slot] = 90.0;
        let swung = figure.pose(&slots, &robot).unwrap();
        let (elbow, hand) = (point(&swung, "left_arm", 3), point(&swung, "left_arm", 4));
        assert!(
            (hand.x - elbow.x - 100.0).abs() < 1e-6,
            "{elbow:?} {hand:?}"
        );
        // Planted: the lower foot stays where it is at home.
        let planted = figure.planted(&swung, &home);
        let foot = |p: &[LimbPose]| p.iter().find(|l| l.name == "left_leg").unwrap().end;
        assert!((foot(&planted) - foot(&home)).norm() < 1e-9);
        // At the robot file's home the arms hang, 5° forward and 5° out: each hand nearly 100 mm
        // under its elbow.
        let standing = figure.pose(&robot.home, &robot).unwrap();
        for arm in ["left_arm", "right_arm"] {
            let (elbow, hand) = (point(&standing, arm, 3), point(&standing, arm, 4));
            assert!(elbow.z - hand.z > 98.0, "{arm}: {elbow:?} {hand:?}");
        }
        assert_eq!(figure.head_radius(), 50.0);
        assert_eq!(
            figure.torso(),
            ["left_arm", "right_arm", "right_leg", "left_leg"]
        );
    }

    #[test]
    fn each_poppy_joint_moves_one_limb_of_the_figure() {
        let robot = poppy();
        let limbs = robot.figure().unwrap().limbs(&robot);
        let joints_of = |name: &str| &limbs.iter().find(|l| l.name == name).unwrap().joints;
        assert_eq!(
            joints_of("left_arm"),
            &["l_shoulder_y", "l_shoulder_x", "l_arm_z", "l_elbow_y"]
        );
        assert_eq!(
            joints_of("right_leg"),
            &["r_hip_x", "r_hip_z", "r_hip_y", "r_knee_y", "r_ankle_y"]
        );
        for j in &robot.joints {
            assert!(
                limbs.iter().any(|l| l.joints.contains(&j.name)),
                "{} moves no limb",
                j.name
            );
        }
        // Points: the first link, one a joint on the path, then the tip.
        let arm = limbs.iter().find(|l| l.name == "left_arm").unwrap();
        assert_eq!(arm.points, 1 + 3 + 1);
    }

    #[test]
    fn a_figure_that_does_not_fit_its_urdf_is_refused() {
        let urdf = poppy().urdf.unwrap();
        let body = |text: &str| -> UrdfBody { toml::from_str(text).unwrap() };
        let limb = "[[limb]]\nname = \"arm\"\n";
        for (text, key, what) in [
            (
                format!(
                    "forward = \"z\"\nhead_radius = 0.05\n{limb}from = \"chest\"\nto = \"head\""
                ),
                "figure.forward",
                "none of x, -x, y, -y",
            ),
            (
                format!("head_radius = 0.05\n{limb}from = \"chest\"\nto = \"hand\""),
                "figure.limb.arm",
                "no link `hand`",
            ),
            (
                format!("head_radius = 0.05\n{limb}from = \"head\"\nto = \"chest\""),
                "figure.limb.arm",
                "`chest` is not below `head`",
            ),
            (
                format!(
                    "head_radius = 0.05\ntorso = [\"leg\"]\n{limb}from = \"chest\"\nto = \"head\""
                ),
                "figure.torso",
                "no limb named `leg`",
            ),
        ] {
            let (k, message) = body(&text).check(&urdf).unwrap_err();
            assert_eq!(k, key);
            assert!(message.contains(what), "{message}");
        }
    }
}
