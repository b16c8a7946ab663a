//! A robot's mass model: its links as a tree of joints with their masses and inertias, and its
//! feet's soles; posed from joint values, planted on the ground.

use crate::math::{self, Frame, M3, V3};
use crate::support::{Edge, Margin, P2, Polygon};

/// Gravity, m/s², along the ground's down.
pub const GRAVITY: f64 = 9.81;

/// How far (metres) a sole's corners may be from the ground and still bear weight: a foot this
/// close to the stance sole's plane is on the ground too.
pub const ON_GROUND_M: f64 = 1e-3;

/// How a link's joint moves it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Does not move (and the root, which has no joint).
    Fixed,
    /// Turns about its axis by the value, radians.
    Revolute,
    /// Slides along its axis by the value, metres.
    Prismatic,
}

/// One link and the joint that moves it.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// The link's parent, earlier in [`Model::links`] (`None` for the root).
    pub parent: Option<usize>,
    /// The joint's frame in the parent link's at zero.
    pub origin: Frame,
    /// The joint's unit axis, in the link's frame.
    pub axis: V3,
    /// How the joint moves.
    pub kind: Kind,
    /// The index of the joint value that drives it, if any.
    pub channel: Option<usize>,
    /// The joint's value when no channel drives it (the robot's home).
    pub rest: f64,
    /// kg.
    pub mass: f64,
    /// The centre of mass, in the link's frame.
    pub com: V3,
    /// The inertia about the centre of mass, in the link's frame (kg·m²).
    pub inertia: M3,
}

/// A foot: a link and its sole.
#[derive(Debug, Clone, PartialEq)]
pub struct Foot {
    /// The link, by index.
    pub link: usize,
    /// The sole's corners in the link's frame, metres: at least three, on one plane.
    pub sole: Vec<V3>,
}

/// Why a mass model cannot be used.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// The robot's links weigh nothing.
    NoMass,
    /// No feet, or a foot's sole of fewer than three corners or not flat.
    BadSole(String),
    /// A link out of order or a value that is not a number.
    Bad(String),
}

impl core::fmt::Display for ModelError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ModelError::NoMass => write!(f, "no masses: balance not checked"),
            ModelError::BadSole(m) | ModelError::Bad(m) => f.write_str(m),
        }
    }
}

/// A robot's mass model and soles, with its ground worked out at home.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The links, each after its parent; the first is the root.
    pub links: Vec<Link>,
    /// The feet.
    pub feet: Vec<Foot>,
    /// The ground frame in the root's frame at home: z the soles' normal (up), x the robot's
    /// forward, origin on the soles' plane under the root.
    pub ground: Frame,
    /// Each foot's frame at home, in the root's.
    home_feet: Vec<Frame>,
    /// The robot's middle, sideways on the ground: halfway between the feet at home.
    pub middle_y: f64,
    /// kg in all.
    pub mass: f64,
}

/// The links' frames in the root's, for one pose.
pub type Pose = Vec<Frame>;

impl Model {
    /// A model of `links` and `feet` whose home pose is `home` (joint values by channel):
    /// checks it, and plants it (the lowest foot's sole is the ground; `forward` is the root
    /// frame's axis the robot faces).
    pub fn new(
        links: Vec<Link>,
        feet: Vec<Foot>,
        home: &[f64],
        forward: V3,
    ) -> Result<Model, ModelError> {
        if links.is_empty() {
            return Err(ModelError::Bad("no links".into()));
        }
        for (i, l) in links.iter().enumerate() {
            if l.parent.is_some_and(|p| p >= i) || (i > 0 && l.parent.is_none()) {
                return Err(ModelError::Bad(format!("link {i} comes before its parent")));
            }
            let numbers = [l.mass, l.rest]
                .into_iter()
                .chain(l.com)
                .chain(l.axis)
                .chain(l.origin.t)
                .chain(l.inertia.iter().flatten().copied())
                .chain(l.origin.r.iter().flatten().copied());
            if numbers.into_iter().any(|x| !x.is_finite()) || l.mass < 0.0 {
                return Err(ModelError::Bad(format!(
                    "link {i}: a mass or a frame is not a finite number"
                )));
            }
        }
        let mass: f64 = links.iter().map(|l| l.mass).sum();
        if mass <= 0.0 {
            return Err(ModelError::NoMass);
        }
        if feet.is_empty() {
            return Err(ModelError::BadSole(
                "no feet: a robot stands on at least one [[foot]]".into(),
            ));
        }
        for (k, f) in feet.iter().enumerate() {
            if f.link >= links.len() {
                return Err(ModelError::BadSole(format!("foot {k}: no link {}", f.link)));
            }
            if f.sole.len() < 3 {
                return Err(ModelError::BadSole(format!(
                    "foot {k}: a sole needs at least 3 corners, not {}",
                    f.sole.len()
                )));
            }
            let n = newell(&f.sole);
            let len = math::norm(n);
            if len.is_nan() || len <= 1e-12 {
                return Err(ModelError::BadSole(format!(
                    "foot {k}: the sole's corners are on one line"
                )));
            }
            let n = math::scale(n, 1.0 / len);
            let c = centroid(&f.sole);
            if let Some(off) = f
                .sole
                .iter()
                .map(|p| math::dot(math::sub(*p, c), n).abs())
                .find(|d| *d > 1e-4)
            {
                return Err(ModelError::BadSole(format!(
                    "foot {k}: the sole's corners are not on one plane (one is {:.1} mm off it)",
                    off * 1000.0
                )));
            }
        }
        let mut model = Model {
            links,
            feet,
            ground: Frame::IDENTITY,
            home_feet: Vec::new(),
            middle_y: 0.0,
            mass,
        };
        let pose = model.pose(home);
        model.home_feet = model.feet.iter().map(|f| pose[f.link]).collect();
        let stance = model.stance(&pose);
        let foot = &model.feet[stance];
        let frame = pose[foot.link];
        let corners: Vec<V3> = foot.sole.iter().map(|p| frame.apply(*p)).collect();
        let mut up = math::scale(newell(&corners), 1.0);
        up = math::scale(up, 1.0 / math::norm(up));
        let com = model.com(&pose);
        if math::dot(math::sub(com, corners[0]), up) < 0.0 {
            up = math::scale(up, -1.0);
        }
        let ahead = math::sub(forward, math::scale(up, math::dot(forward, up)));
        if math::norm(ahead) < 1e-9 {
            return Err(ModelError::Bad(
                "the forward axis is the soles' normal".into(),
            ));
        }
        let x = math::scale(ahead, 1.0 / math::norm(ahead));
        let y = math::cross(up, x);
        // Columns x, y, z: ground coordinates into root coordinates.
        let r = [
            [x[0], y[0], up[0]],
            [x[1], y[1], up[1]],
            [x[2], y[2], up[2]],
        ];
        let origin = math::scale(up, math::dot(corners[0], up));
        model.ground = Frame { r, t: origin };
        let to_ground = model.ground.inverse();
        let ys: Vec<f64> = model
            .home_feet
            .iter()
            .zip(&model.feet)
            .map(|(f, foot)| to_ground.apply(f.apply(centroid(&foot.sole)))[1])
            .collect();
        model.middle_y = ys.iter().sum::<f64>() / ys.len() as f64;
        Ok(model)
    }

    /// Every link's frame in the root's for joint values `q` (by channel; a link without one
    /// at its rest).
    pub fn pose(&self, q: &[f64]) -> Pose {
        let mut out: Pose = Vec::with_capacity(self.links.len());
        for l in &self.links {
            let v = l.channel.and_then(|c| q.get(c).copied()).unwrap_or(l.rest);
            let motion = match l.kind {
                Kind::Fixed => Frame::IDENTITY,
                Kind::Revolute => Frame {
                    r: math::axis_angle(l.axis, v),
                    t: [0.0; 3],
                },
                Kind::Prismatic => Frame {
                    r: math::IDENTITY,
                    t: math::scale(l.axis, v),
                },
            };
            let local = l.origin.then(&motion);
            out.push(match l.parent {
                Some(p) => out[p].then(&local),
                None => local,
            });
        }
        out
    }

    /// The centre of mass in the root's frame.
    pub fn com(&self, pose: &Pose) -> V3 {
        let mut sum = [0.0; 3];
        for (l, f) in self.links.iter().zip(pose) {
            sum = math::add(sum, math::scale(f.apply(l.com), l.mass));
        }
        math::scale(sum, 1.0 / self.mass)
    }

    /// The foot the robot stands on: the lowest in the root's frame, as the figure plants it.
    pub fn stance(&self, pose: &Pose) -> usize {
        (0..self.feet.len())
            .min_by(|&a, &b| pose[self.feet[a].link].t[2].total_cmp(&pose[self.feet[b].link].t[2]))
            .unwrap_or(0)
    }

    /// Root coordinates at this pose into ground coordinates: planted on `stance` where it is
    /// at home.
    pub fn planted(&self, pose: &Pose, stance: usize) -> Frame {
        let foot = pose[self.feet[stance].link];
        self.ground
            .inverse()
            .then(&self.home_feet[stance].then(&foot.inverse()))
    }

    /// The support polygon on the ground at this pose, and which feet bear weight: the stance
    /// sole, and every other sole that lies on its plane.
    pub fn support(&self, pose: &Pose, stance: usize, planted: &Frame) -> Support {
        let mut points: Vec<P2> = Vec::new();
        let mut feet = Vec::new();
        for (k, foot) in self.feet.iter().enumerate() {
            let frame = planted.then(&pose[foot.link]);
            let corners: Vec<V3> = foot.sole.iter().map(|p| frame.apply(*p)).collect();
            if k == stance || corners.iter().all(|c| c[2].abs() <= ON_GROUND_M) {
                points.extend(corners.iter().map(|c| [c[0], c[1]]));
                feet.push(k);
            }
        }
        let single = (feet.len() == 1).then(|| {
            let c = planted
                .then(&pose[self.feet[stance].link])
                .apply(centroid(&self.feet[stance].sole));
            c[1]
        });
        Support {
            polygon: Polygon::hull(&points),
            feet,
            single_at: single,
        }
    }

    /// Which edge a margin's nearest edge is.
    pub fn edge(&self, support: &Support, margin: &Margin) -> Edge {
        support
            .polygon
            .edge_kind(margin, support.single_at, self.middle_y)
    }
}

/// The soles that bear weight at one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Support {
    /// Their convex hull on the ground.
    pub polygon: Polygon,
    /// The feet on the ground, by index.
    pub feet: Vec<usize>,
    /// For single support, the stance foot's sideways place (to tell its inner edge).
    pub single_at: Option<f64>,
}

/// The mean of points.
pub fn centroid(points: &[V3]) -> V3 {
    let sum = points.iter().fold([0.0; 3], |a, p| math::add(a, *p));
    math::scale(sum, 1.0 / points.len().max(1) as f64)
}

/// Newell's normal of a polygon (its length twice the area; robust for any corner order).
fn newell(points: &[V3]) -> V3 {
    let c = centroid(points);
    let mut n = [0.0; 3];
    // Corners in any order: sum the normals of the fan of triangles around the centroid,
    // each turned to agree with the first.
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            let t = math::cross(math::sub(points[i], c), math::sub(points[j], c));
            let t = if math::dot(t, n) < 0.0 {
                math::scale(t, -1.0)
            } else {
                t
            };
            n = math::add(n, t);
        }
    }
    n
}
