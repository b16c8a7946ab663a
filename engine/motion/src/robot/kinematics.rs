//! Kinematics: Denavit-Hartenberg links, forward kinematics of each limb from joint angles, and
//! the analytic inverse kinematics of a planar two-link arm.
//!
//! Convention (standard DH, as in the thesis): link *i* is `Rz(θᵢ) · Tz(dᵢ) · Tx(aᵢ) · Rx(αᵢ)`,
//! and ⁰Tₙ is the product of the links in order. Angles are in degrees at the API, lengths in
//! whatever unit the caller uses (the robot profiles use millimetres).

use nalgebra::{Matrix3, Matrix4, Point3, Rotation3, Translation3, Vector3};
use serde::Deserialize;

/// One Denavit-Hartenberg link.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhLink {
    /// Link length: the distance along xᵢ from zᵢ₋₁ to zᵢ.
    pub a: f64,
    /// Link twist, degrees: the angle about xᵢ from zᵢ₋₁ to zᵢ.
    pub alpha: f64,
    /// Link offset: the distance along zᵢ₋₁ from xᵢ₋₁ to xᵢ.
    #[serde(default)]
    pub d: f64,
}

impl DhLink {
    /// The homogeneous transform of this link at joint angle `theta_deg`.
    pub fn transform(&self, theta_deg: f64) -> Matrix4<f64> {
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), theta_deg.to_radians());
        let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), self.alpha.to_radians());
        rz.to_homogeneous()
            * Translation3::new(self.a, 0.0, self.d).to_homogeneous()
            * rx.to_homogeneous()
    }
}

/// ⁰Tᵢ for i = 1..=n: the pose of every link frame in the base frame.
///
/// # Panics
/// If `links` and `thetas_deg` differ in length.
pub fn forward(links: &[DhLink], thetas_deg: &[f64]) -> Vec<Matrix4<f64>> {
    assert_eq!(links.len(), thetas_deg.len(), "one angle per link");
    let mut t = Matrix4::identity();
    links
        .iter()
        .zip(thetas_deg)
        .map(|(link, &theta)| {
            t *= link.transform(theta);
            t
        })
        .collect()
}

/// Applies a homogeneous transform to a point.
pub fn apply(t: &Matrix4<f64>, p: Point3<f64>) -> Point3<f64> {
    Point3::from_homogeneous(t * p.to_homogeneous()).expect("an affine transform keeps w = 1")
}

/// One solution of the planar two-link inverse kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoLinkSolution {
    /// The first link's angle from the x axis, degrees.
    pub theta1: f64,
    /// The thesis's θ₂: the interior angle between the two links (180° = straight), degrees,
    /// from the law of cosines.
    pub interior: f64,
    /// The conventional joint angle of the second joint: the second link's angle relative to
    /// the first (0° = straight; positive = counter-clockwise), `±(180° − interior)`.
    pub joint2: f64,
}

/// Why a point cannot be reached.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The point is farther than `l1 + l2` or nearer than `|l1 − l2|`.
    #[error("({x}, {y}) is out of reach: distance {distance:.3} is outside {min:.3}..={max:.3}")]
    Unreachable {
        x: f64,
        y: f64,
        distance: f64,
        min: f64,
        max: f64,
    },
    /// A link length that is not positive.
    #[error("link lengths must be positive (got {0} and {1})")]
    BadLengths(f64, f64),
}

/// Both solutions for a planar arm of links `l1`, `l2` reaching `(x, y)`: elbow one way
/// (`theta1 = atan2(y, x) − β`, `joint2 > 0`), then the mirrored elbow (`atan2(y, x) + β`),
/// where β is the angle between the first link and the line to the target.
pub fn two_link_ik(l1: f64, l2: f64, x: f64, y: f64) -> Result<[TwoLinkSolution; 2], IkError> {
    if !(l1 > 0.0 && l2 > 0.0) {
        return Err(IkError::BadLengths(l1, l2));
    }
    let r2 = x * x + y * y;
    let r = r2.sqrt();
    let (min, max) = ((l1 - l2).abs(), l1 + l2);
    if !(min..=max).contains(&r) || r == 0.0 {
        return Err(IkError::Unreachable {
            x,
            y,
            distance: r,
            min,
            max,
        });
    }
    let cos_interior = ((l1 * l1 + l2 * l2 - r2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let interior = cos_interior.acos().to_degrees();
    let cos_beta = ((l1 * l1 + r2 - l2 * l2) / (2.0 * l1 * r)).clamp(-1.0, 1.0);
    let beta = cos_beta.acos().to_degrees();
    let phi = y.atan2(x).to_degrees();
    Ok([
        TwoLinkSolution {
            theta1: phi - beta,
            interior,
            joint2: 180.0 - interior,
        },
        TwoLinkSolution {
            theta1: phi + beta,
            interior,
            joint2: interior - 180.0,
        },
    ])
}

/// One joint of a limb: a DH link driven by a servo.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimbJoint {
    /// The joint's name in the robot profile.
    pub joint: String,
    /// +1 or −1: θ = sign × (servo angle − home angle) + offset, so the home pose is θ = offset.
    pub sign: f64,
    /// θ at the home pose, degrees.
    #[serde(default)]
    pub offset: f64,
    /// The DH link this joint turns.
    #[serde(flatten)]
    pub link: DhLink,
}

/// A limb: a base frame on the torso and a chain of DH links.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limb {
    /// e.g. `left_arm`.
    pub name: String,
    /// Where the first joint sits, in the body frame (x forward, y left, z up).
    pub origin: [f64; 3],
    /// The first joint's axis (z₀) in the body frame.
    pub z: [f64; 3],
    /// The base frame's x₀ in the body frame: where the limb points at θ₁ = 0.
    pub x: [f64; 3],
    /// The joints, from the torso outwards.
    pub links: Vec<LimbJoint>,
    /// A point in the last link's frame drawn as one more segment (e.g. the toe).
    #[serde(default)]
    pub tip: Option<[f64; 3]>,
}

impl Limb {
    /// The body-frame transform of the base frame. Errors if `z` and `x` are not orthogonal
    /// unit-able vectors.
    pub fn base(&self) -> Result<Matrix4<f64>, BodyError> {
        let z = Vector3::from(self.z);
        let x = Vector3::from(self.x);
        if z.norm() == 0.0 || x.norm() == 0.0 || z.dot(&x).abs() > 1e-9 * z.norm() * x.norm() {
            return Err(BodyError::BaseAxes {
                limb: self.name.clone(),
            });
        }
        let (z, x) = (z.normalize(), x.normalize());
        let y = z.cross(&x);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
        Ok(Translation3::from(Vector3::from(self.origin)).to_homogeneous() * r.to_homogeneous())
    }

    /// The limb's points in the body frame: the base origin, then every link frame's origin,
    /// then the tip if it has one.
    pub fn points(&self, thetas_deg: &[f64]) -> Result<Vec<Point3<f64>>, BodyError> {
        Ok(self.pose(thetas_deg)?.0)
    }

    /// The points (as [`Limb::points`]) and the last link frame, in the body frame.
    fn pose(&self, thetas_deg: &[f64]) -> Result<(Vec<Point3<f64>>, Matrix4<f64>), BodyError> {
        let base = self.base()?;
        let links: Vec<DhLink> = self.links.iter().map(|j| j.link).collect();
        let frames = forward(&links, thetas_deg);
        let mut points = vec![Point3::from(self.origin)];
        points.extend(frames.iter().map(|t| apply(&(base * t), Point3::origin())));
        let end = base * frames.last().copied().unwrap_or_else(Matrix4::identity);
        if let Some(tip) = self.tip {
            points.push(apply(&end, Point3::from(tip)));
        }
        Ok((points, end))
    }
}

/// A body description that cannot be posed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BodyError {
    /// A limb's base axes are zero or not orthogonal.
    #[error("limb `{limb}`: `z` and `x` must be non-zero and orthogonal")]
    BaseAxes {
        /// The limb.
        limb: String,
    },
    /// A limb's link names a joint the robot does not have.
    #[error("limb `{limb}`: no joint `{joint}`")]
    NoJoint {
        /// The limb.
        limb: String,
        /// The joint named.
        joint: String,
    },
}

/// A robot's body for kinematics and the stick figure.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// The head's radius, drawn around the origin of the limb named `head`.
    pub head_radius: f64,
    /// Limbs whose origins, in this order, outline the torso.
    pub torso: Vec<String>,
    /// Limbs the robot can stand on (their last frame is the sole). [`Body::planted`] keeps the
    /// lowest of them where it is at home, so a hip flexion leans the torso instead of swinging
    /// the legs up.
    #[serde(default)]
    pub stance: Vec<String>,
    /// The limbs.
    #[serde(rename = "limb")]
    pub limbs: Vec<Limb>,
}

/// A limb's points in one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct LimbPose {
    /// The limb's name.
    pub name: String,
    /// Base origin, each link frame's origin, then the tip.
    pub points: Vec<Point3<f64>>,
    /// The last link frame in the body frame.
    pub end: Matrix4<f64>,
}

impl Body {
    /// Every limb's points for servo angles `slots` (one per slot, degrees), with `home` the
    /// profile's home angles and `slot_of` the slot of a joint name.
    pub fn pose(
        &self,
        slots: &[f32],
        home: &[f32],
        slot_of: impl Fn(&str) -> Option<usize>,
    ) -> Result<Vec<LimbPose>, BodyError> {
        self.limbs
            .iter()
            .map(|limb| {
                let thetas: Vec<f64> = limb
                    .links
                    .iter()
                    .map(|j| {
                        let s = slot_of(&j.joint).ok_or_else(|| BodyError::NoJoint {
                            limb: limb.name.clone(),
                            joint: j.joint.clone(),
                        })?;
                        Ok(j.sign * f64::from(slots[s] - home[s]) + j.offset)
                    })
                    .collect::<Result<_, BodyError>>()?;
                let (points, end) = limb.pose(&thetas)?;
                Ok(LimbPose {
                    name: limb.name.clone(),
                    points,
                    end,
                })
            })
            .collect()
    }

    /// `pose` moved as a whole so that its lowest stance limb's sole is where it is in
    /// `home_pose`: the foot stays on the floor and the rest of the body moves over it.
    /// Without stance limbs, `pose` is returned as it is.
    pub fn planted(&self, pose: &[LimbPose], home_pose: &[LimbPose]) -> Vec<LimbPose> {
        plant(&self.stance, pose, home_pose)
    }
}

/// `pose` moved as a whole so that the lowest of the `stance` limbs' last frames is where it is
/// in `home_pose` ([`Body::planted`]; a URDF figure's too).
pub(super) fn plant(stance: &[String], pose: &[LimbPose], home_pose: &[LimbPose]) -> Vec<LimbPose> {
    let find = |p: &[LimbPose], n: &str| p.iter().position(|l| l.name == n);
    let lowest = stance
        .iter()
        .filter_map(|n| Some((find(pose, n)?, find(home_pose, n)?)))
        .min_by(|a, b| pose[a.0].end[(2, 3)].total_cmp(&pose[b.0].end[(2, 3)]));
    let Some((now, home)) = lowest else {
        return pose.to_vec();
    };
    let Some(inverse) = pose[now].end.try_inverse() else {
        return pose.to_vec();
    };
    let shift = home_pose[home].end * inverse;
    pose.iter()
        .map(|l| LimbPose {
            name: l.name.clone(),
            points: l.points.iter().map(|&p| apply(&shift, p)).collect(),
            end: shift * l.end,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// The thesis's 3-DOF arm: a = [0, 1, 1], α = [90°, 0, 0], d = [1, 0, 0], θ = [90°, 0, 0].
    #[test]
    fn thesis_three_dof_arm() {
        let links = [
            DhLink {
                a: 0.0,
                alpha: 90.0,
                d: 1.0,
            },
            DhLink {
                a: 1.0,
                alpha: 0.0,
                d: 0.0,
            },
            DhLink {
                a: 1.0,
                alpha: 0.0,
                d: 0.0,
            },
        ];
        let t = forward(&links, &[90.0, 0.0, 0.0]);
        let t03 = t[2];
        let origin = apply(&t03, Point3::origin());
        assert!(
            (origin - Point3::new(0.0, 2.0, 1.0)).norm() < 1e-12,
            "{origin}"
        );
        let p = apply(&t03, Point3::new(1.0, 2.0, 3.0));
        assert!((p - Point3::new(3.0, 3.0, 3.0)).norm() < 1e-12, "{p}");
    }

    /// The thesis's planar arm l₁ = l₂ = 10 reaching (10, 15): θ₂ = 128.68°, θ₁ = 30.65° or
    /// 81.97° (mirrored elbow).
    #[test]
    fn thesis_planar_two_link_arm() {
        let [a, b] = two_link_ik(10.0, 10.0, 10.0, 15.0).unwrap();
        assert!(close(a.interior, 128.68, 0.005), "{a:?}");
        assert!(close(a.theta1, 30.65, 0.005), "{a:?}");
        assert!(close(b.theta1, 81.97, 0.005), "{b:?}");
        assert!(close(a.joint2, 51.32, 0.005) && close(b.joint2, -51.32, 0.005));
        // The conventional angles put the hand on the target (forward kinematics, planar).
        for s in [a, b] {
            let links = [
                DhLink {
                    a: 10.0,
                    alpha: 0.0,
                    d: 0.0,
                },
                DhLink {
                    a: 10.0,
                    alpha: 0.0,
                    d: 0.0,
                },
            ];
            let hand = apply(&forward(&links, &[s.theta1, s.joint2])[1], Point3::origin());
            assert!(
                (hand - Point3::new(10.0, 15.0, 0.0)).norm() < 1e-9,
                "{hand}"
            );
        }
    }

    #[test]
    fn unreachable_points_are_errors() {
        let e = two_link_ik(10.0, 10.0, 30.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("out of reach"), "{e}");
        assert!(two_link_ik(10.0, 5.0, 1.0, 0.0).is_err());
        assert!(two_link_ik(0.0, 5.0, 1.0, 0.0).is_err());
        // Straight out is reachable (interior 180°).
        let [s, _] = two_link_ik(10.0, 10.0, 20.0, 0.0).unwrap();
        assert!(close(s.interior, 180.0, 1e-6) && close(s.theta1, 0.0, 1e-6));
    }
}
