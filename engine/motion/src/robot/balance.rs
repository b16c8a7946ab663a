//! Balance on a robot (docs/balance.md): its mass model from the URDF's `<inertial>`s, its
//! soles from the robot file's `[[foot]]`s, and the report of a played motion frame by frame
//! (centre of mass, zero-moment point, margins), computed by `adverb-balance`.
//!
//! ```toml
//! [[foot]]
//! link = "l_foot"
//! sole = [[-0.04, -0.035, -0.02], …]   # the sole's corners in the link's frame, metres
//!
//! [balance]
//! min_margin_m = 0.01                  # warn below this (apply, play, lint)
//! joints = ["l_hip_y", "l_ankle_y", …] # what the balance effect moves by default
//! ```

use std::collections::HashMap;
use std::fmt::Write as _;

use adverb_balance::{Edge, FrameBalance, Kind, Limits, Link, LinkUse, Model, ModelError};
use serde::Deserialize;

use super::RobotProfile;
use super::urdf::{JointKind, Urdf};

/// A foot: a URDF link and its sole's corners.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FootSpec {
    /// The foot's link.
    pub link: String,
    /// The sole's corners in the link's frame, metres: at least three, on one plane.
    pub sole: Vec<[f64; 3]>,
}

/// A robot file's `[balance]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BalanceSpec {
    /// Below this margin (metres) `apply`, `play` and `explain --lint` warn.
    #[serde(default = "default_margin")]
    pub min_margin_m: f64,
    /// The joints the `balance` effect moves unless a chain names others.
    #[serde(default)]
    pub joints: Vec<String>,
}

fn default_margin() -> f64 {
    0.01
}

impl Default for BalanceSpec {
    fn default() -> Self {
        BalanceSpec {
            min_margin_m: default_margin(),
            joints: Vec::new(),
        }
    }
}

/// What a robot stands on: its feet and how balance is judged.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stand {
    /// The feet (none: balance is not checked).
    pub feet: Vec<FootSpec>,
    /// The margin and the balance effect's joints.
    pub balance: BalanceSpec,
}

/// Why a robot's balance cannot be checked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoBalance {
    /// The robot has no URDF, so no links with masses (a servo-board profile).
    #[error("no masses: balance not checked (the {0} has no URDF with link masses)")]
    NoUrdf(String),
    /// The URDF's links weigh nothing.
    #[error("no masses: balance not checked (the {0}'s URDF gives no link masses)")]
    NoMasses(String),
    /// The robot file names no feet.
    #[error("no soles: balance not checked (the {0}'s robot file has no [[foot]])")]
    NoFeet(String),
    /// The mass model or the soles are unusable.
    #[error("balance not checked: {0}")]
    Bad(String),
}

/// A robot's mass model, its channels the robot's slots.
#[derive(Debug, Clone)]
pub struct MassModel {
    /// The model (joint values by slot, radians).
    pub model: Model,
    /// Each link's name, in the model's order.
    pub links: Vec<String>,
    /// Below this margin, warn.
    pub min_margin_m: f64,
}

/// A model and, for each of its links, the robot joint that moves it (if one does).
struct Built {
    model: Model,
    links: Vec<String>,
    joints: Vec<Option<String>>,
}

impl RobotProfile {
    /// The robot's mass model and soles, or why balance cannot be checked on it.
    pub fn mass_model(&self) -> Result<MassModel, NoBalance> {
        let built = self.build(|j| self.joint(j).map(|j| j.slot), self.slots())?;
        Ok(MassModel {
            model: built.model,
            links: built.links,
            min_margin_m: self.stand.balance.min_margin_m,
        })
    }

    /// The mass model with joint values by `channel` (`width` of them): each link of the URDF
    /// with its `<inertial>`, each joint at its channel or, without one, at the robot's home.
    fn build(
        &self,
        channel: impl Fn(&str) -> Option<usize>,
        width: usize,
    ) -> Result<Built, NoBalance> {
        let urdf = self
            .urdf
            .as_ref()
            .ok_or_else(|| NoBalance::NoUrdf(self.name.clone()))?;
        if urdf.inertials.iter().flatten().all(|i| i.mass == 0.0) {
            return Err(NoBalance::NoMasses(self.name.clone()));
        }
        if self.stand.feet.is_empty() {
            return Err(NoBalance::NoFeet(self.name.clone()));
        }
        let home_of = |joint: &str| {
            self.joint(joint)
                .map_or(0.0, |j| f64::from(self.home[j.slot]).to_radians())
        };
        let (links, names, joints) = tree(urdf, &channel, home_of);
        let index: HashMap<&str, usize> = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_str(), i))
            .collect();
        let feet = self
            .stand
            .feet
            .iter()
            .map(|f| {
                let link = *index.get(f.link.as_str()).ok_or_else(|| {
                    NoBalance::Bad(format!("foot `{}` is no link of the URDF", f.link))
                })?;
                Ok(adverb_balance::Foot {
                    link,
                    sole: f.sole.clone(),
                })
            })
            .collect::<Result<Vec<_>, NoBalance>>()?;
        let mut home = vec![0.0; width];
        for (l, j) in links.iter().zip(&joints) {
            if let (Some(c), Some(j)) = (l.channel, j) {
                home[c] = home_of(j);
            }
        }
        let forward = self
            .body
            .as_ref()
            .map_or([1.0, 0.0, 0.0], |b| b.forward_axis());
        let model = Model::new(links, feet, &home, forward).map_err(|e| match e {
            ModelError::NoMass => NoBalance::NoMasses(self.name.clone()),
            e => NoBalance::Bad(e.to_string()),
        })?;
        Ok(Built {
            model,
            links: names,
            joints,
        })
    }

    /// Gives `motion` a channel, at home, for each joint the `balance` effect may move that it
    /// lacks (`joints` comma-separated, or the robot file's [balance] joints when empty), so the
    /// effect can lean the legs of a motion that only moves the arms.
    pub fn widen_balance(&self, motion: &mut crate::Motion, joints: &str) {
        if self.stand.feet.is_empty() {
            return;
        }
        let named: Vec<String> = if joints.trim().is_empty() {
            self.stand.balance.joints.clone()
        } else {
            joints.split(',').map(|j| j.trim().to_string()).collect()
        };
        let frames = motion.frames();
        for name in named {
            if let (Some(joint), None) = (self.joint(&name), motion.channel(&name)) {
                let home = self.home[joint.slot];
                motion
                    .channels
                    .push(crate::Channel::new(name, vec![home; frames]));
            }
        }
    }

    /// The `balance` effect's model list for `motion` (a spec's `balance-model` role): the mass
    /// model by the motion's channels, each other joint at home, with the joints the effect moves
    /// by default and their limits; empty when the robot has none (the effect then changes
    /// nothing).
    pub fn balance_model(&self, motion: &crate::Motion) -> Vec<f64> {
        let channel = |j: &str| motion.channels.iter().position(|c| c.name == j);
        let Ok(built) = self.build(channel, motion.channels.len()) else {
            return Vec::new();
        };
        let moved = &self.stand.balance.joints;
        let uses: Vec<LinkUse> = built
            .joints
            .iter()
            .map(|j| {
                let joint = j.as_deref().and_then(|j| self.joint(j));
                LinkUse {
                    balance: j.as_ref().is_some_and(|j| moved.contains(j)),
                    // A link no joint of the robot drives is never moved: any finite range.
                    limits: joint.map_or(
                        Limits {
                            lower: -1.0,
                            upper: 1.0,
                        },
                        |j| Limits {
                            lower: f64::from(j.min).to_radians(),
                            upper: f64::from(j.max).to_radians(),
                        },
                    ),
                }
            })
            .collect();
        let forward = self
            .body
            .as_ref()
            .map_or([1.0, 0.0, 0.0], |b| b.forward_axis());
        adverb_balance::encode(&built.model, &uses, forward)
    }
}

/// The URDF's links as a model's, from the root out: each with its joint, `channel` and rest
/// (`home`), and its `<inertial>`; with each link's name and moving joint's name.
fn tree(
    urdf: &Urdf,
    channel: impl Fn(&str) -> Option<usize>,
    home: impl Fn(&str) -> f64,
) -> (Vec<Link>, Vec<String>, Vec<Option<String>>) {
    let inertials: HashMap<&str, &super::urdf::Inertial> = urdf
        .links
        .iter()
        .zip(&urdf.inertials)
        .filter_map(|(l, i)| Some((l.as_str(), i.as_ref()?)))
        .collect();
    let body = |name: &str| -> (f64, [f64; 3], [[f64; 3]; 3]) {
        let Some(i) = inertials.get(name) else {
            return (0.0, [0.0; 3], [[0.0; 3]; 3]);
        };
        let r = i.origin.rotation.to_rotation_matrix();
        let turned = r.matrix() * i.inertia * r.matrix().transpose();
        let t = i.origin.translation.vector;
        (
            i.mass,
            [t.x, t.y, t.z],
            std::array::from_fn(|a| std::array::from_fn(|b| turned[(a, b)])),
        )
    };
    let mut names = vec![urdf.root.clone()];
    let mut index: HashMap<&str, usize> = HashMap::from([(urdf.root.as_str(), 0)]);
    let (mass, com, inertia) = body(&urdf.root);
    let mut links = vec![Link {
        parent: None,
        origin: adverb_balance::math::Frame::IDENTITY,
        axis: [1.0, 0.0, 0.0],
        kind: Kind::Fixed,
        channel: None,
        rest: 0.0,
        mass,
        com,
        inertia,
    }];
    let mut joints = vec![None];
    for j in &urdf.joints {
        let (mass, com, inertia) = body(&j.child);
        let r = j.origin.rotation.to_rotation_matrix();
        let t = j.origin.translation.vector;
        let kind = match j.kind {
            JointKind::Revolute | JointKind::Continuous => Kind::Revolute,
            JointKind::Prismatic => Kind::Prismatic,
            _ => Kind::Fixed,
        };
        let moves = j.kind.moves();
        index.insert(j.child.as_str(), links.len());
        links.push(Link {
            // The joints come from the root out: a parent is always indexed first.
            parent: index.get(j.parent.as_str()).copied(),
            origin: adverb_balance::math::Frame {
                r: std::array::from_fn(|a| std::array::from_fn(|b| r[(a, b)])),
                t: [t.x, t.y, t.z],
            },
            axis: [j.axis.x, j.axis.y, j.axis.z],
            kind,
            channel: if moves { channel(&j.name) } else { None },
            rest: if moves { home(&j.name) } else { 0.0 },
            mass,
            com,
            inertia,
        });
        names.push(j.child.clone());
        joints.push(moves.then(|| j.name.clone()));
    }
    (links, names, joints)
}

/// A played motion's balance, frame by frame.
#[derive(Debug, Clone)]
pub struct BalanceReport {
    /// One row a frame.
    pub rows: Vec<FrameBalance>,
    /// Below this margin, warn.
    pub min_margin_m: f64,
}

/// Which margin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// The centre of mass's projection: static balance.
    Static,
    /// The zero-moment point: dynamic balance.
    Dynamic,
}

impl Measure {
    /// The point it measures: `COM` or `ZMP`.
    pub fn point(self) -> &'static str {
        match self {
            Measure::Static => "COM",
            Measure::Dynamic => "ZMP",
        }
    }
}

impl MassModel {
    /// `motion`'s balance on its own timing (each frame's `frame_s`, no velocity limit), every
    /// joint clamped to its limits and the robot's other joints at home, from rest at home: for
    /// callers without the player (`adverb check`); `adverb_robot::balance::played` judges
    /// a motion as the player times it.
    pub fn judge(&self, motion: &crate::Motion, robot: &RobotProfile) -> BalanceReport {
        let mut clamped = motion.clone();
        robot.clamp(&mut clamped);
        let poses: Vec<Vec<f32>> = (0..clamped.frames())
            .map(|k| crate::figure::slots_at(&clamped, robot, k))
            .collect();
        let mut t = 0.0;
        let times: Vec<f64> = (0..clamped.frames())
            .map(|k| {
                t += clamped.frame_s(k);
                t
            })
            .collect();
        self.report(poses.iter().map(Vec::as_slice), &times, &robot.home_pose())
    }

    /// Balance at each of `poses` (degrees by slot, as the player sends them), reached at
    /// `times` (seconds), from rest at `start` (degrees by slot).
    pub fn report<'a>(
        &self,
        poses: impl Iterator<Item = &'a [f32]>,
        times: &[f64],
        start: &[f32],
    ) -> BalanceReport {
        let radians = |p: &[f32]| {
            p.iter()
                .map(|d| f64::from(*d).to_radians())
                .collect::<Vec<_>>()
        };
        let width = start.len();
        let frames: Vec<f64> = poses.flat_map(radians).collect();
        BalanceReport {
            rows: self.model.analyse(&frames, width, times, &radians(start)),
            min_margin_m: self.min_margin_m,
        }
    }
}

impl BalanceReport {
    /// The frame with the least margin of `measure` (`None` without frames).
    pub fn worst(&self, measure: Measure) -> Option<usize> {
        (0..self.rows.len())
            .min_by(|&a, &b| self.margin(a, measure).total_cmp(&self.margin(b, measure)))
    }

    /// The least margin of either measure: its frame and measure (`None` without frames).
    pub fn worst_of_both(&self) -> Option<(usize, Measure)> {
        [Measure::Static, Measure::Dynamic]
            .into_iter()
            .filter_map(|m| Some((self.worst(m)?, m)))
            .min_by(|a, b| self.margin(a.0, a.1).total_cmp(&self.margin(b.0, b.1)))
    }

    /// Frame `i`'s margin of `measure`, metres.
    pub fn margin(&self, i: usize, measure: Measure) -> f64 {
        match measure {
            Measure::Static => self.rows[i].com.distance,
            Measure::Dynamic => self.rows[i].zmp_margin.distance,
        }
    }

    /// Frame `i`'s nearest edge for `measure`.
    pub fn edge(&self, i: usize, measure: Measure) -> Edge {
        match measure {
            Measure::Static => self.rows[i].com_edge,
            Measure::Dynamic => self.rows[i].zmp_edge,
        }
    }

    /// The frames whose static or dynamic margin is below `min_margin_m`.
    pub fn below(&self) -> Vec<usize> {
        (0..self.rows.len())
            .filter(|&i| {
                self.margin(i, Measure::Static) < self.min_margin_m
                    || self.margin(i, Measure::Dynamic) < self.min_margin_m
            })
            .collect()
    }

    /// Whether the zero-moment point leaves the support polygon at some frame.
    pub fn tips_over(&self) -> bool {
        (0..self.rows.len()).any(|i| self.margin(i, Measure::Dynamic) < 0.0)
    }

    /// One measure's worst, for people: "dynamic 0.4 cm past the toe edge at frame 12 (2.10 s)".
    pub fn describe(&self, measure: Measure) -> String {
        let Some(i) = self.worst(measure) else {
            return "no frames".into();
        };
        let what = match measure {
            Measure::Static => "static",
            Measure::Dynamic => "dynamic",
        };
        format!(
            "{what} {} the {} edge at frame {i} ({:.2} s)",
            distance_words(self.margin(i, measure), measure.point()),
            self.edge(i, measure).name(),
            self.rows[i].time_s
        )
    }

    /// The summary line: both worst margins.
    pub fn summary(&self) -> String {
        format!(
            "worst margins: {}; {}",
            self.describe(Measure::Static),
            self.describe(Measure::Dynamic)
        )
    }

    /// The warning for a motion whose margin goes below `min_margin_m`, if it does: "tips over
    /// forward at 2.10 s: ZMP 0.4 cm past the toe edge (…)" (callers say it is balance's).
    pub fn warning(&self) -> Option<String> {
        let below = self.below();
        let first = *below.first()?;
        let (i, measure) = self.worst_of_both()?;
        let verb = if self.margin(i, measure) < 0.0 {
            format!("tips over {}", self.direction(i, measure))
        } else {
            "comes close to tipping".to_string()
        };
        Some(format!(
            "{verb} at {:.2} s: {} the {} edge ({} of {} frames under the {:.1} cm margin, the first at {:.2} s)",
            self.rows[i].time_s,
            distance_words(self.margin(i, measure), measure.point()),
            self.edge(i, measure).name(),
            below.len(),
            self.rows.len(),
            self.min_margin_m * 100.0,
            self.rows[first].time_s,
        ))
    }

    /// Which way the robot would fall at frame `i` over `measure`'s nearest edge: forward,
    /// backward, to the left or to the right.
    pub fn direction(&self, i: usize, measure: Measure) -> &'static str {
        tip_direction(self.edge(i, measure), &self.rows[i], measure)
    }

    /// One CSV row a frame: time, the centre of mass (root frame and on the ground), the
    /// zero-moment point, both margins and their edges, and the feet on the ground.
    pub fn csv(&self, feet: &[String]) -> String {
        let mut out = String::from(
            "time_s,com_x,com_y,com_z,com_ground_x,com_ground_y,zmp_x,zmp_y,com_margin_m,zmp_margin_m,com_edge,zmp_edge,support\n",
        );
        for r in &self.rows {
            let on: Vec<&str> = r
                .support
                .feet
                .iter()
                .map(|&f| feet.get(f).map_or("?", |s| s.as_str()))
                .collect();
            let _ = writeln!(
                out,
                "{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{}",
                r.time_s,
                r.com_root[0],
                r.com_root[1],
                r.com_root[2],
                r.com_ground[0],
                r.com_ground[1],
                r.zmp[0],
                r.zmp[1],
                r.com.distance,
                r.zmp_margin.distance,
                r.com_edge.name(),
                r.zmp_edge.name(),
                on.join("+")
            );
        }
        out
    }
}

/// "0.4 cm past" or "2.9 cm inside", for a margin in metres.
fn distance_words(margin: f64, point: &str) -> String {
    if margin.is_infinite() {
        return format!("{point} undefined (free fall) at");
    }
    if margin < 0.0 {
        format!("{point} {:.1} cm past", -margin * 100.0)
    } else {
        format!("{point} {:.1} cm inside", margin * 100.0)
    }
}

/// Which way a robot falls over an edge.
fn tip_direction(edge: Edge, row: &FrameBalance, measure: Measure) -> &'static str {
    let normal = match measure {
        Measure::Static => row.com.normal,
        Measure::Dynamic => row.zmp_margin.normal,
    };
    match edge {
        Edge::Toe => "forward",
        Edge::Heel => "backward",
        _ if normal[1] > 0.0 => "to the left",
        _ => "to the right",
    }
}

/// The picture `adverb balance -o` draws: the support polygons from above (forward up the page,
/// the robot's left to the left), with the centre of mass's path (dots) and the zero-moment
/// point's (crosses), each frame coloured by its margin: green at `min_margin_m` or more,
/// orange inside but under it, red outside.
pub fn draw(
    report: &BalanceReport,
    title: &str,
    path: &std::path::Path,
) -> Result<(), crate::plot::PlotError> {
    use plotters::prelude::*;
    let fail = |e: &dyn std::fmt::Display| crate::plot::PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    // Page coordinates: across = −y (the robot's right to the right), up = x (forward).
    let page = |p: [f64; 2]| (-p[1], p[0]);
    let mut polygons: Vec<&adverb_balance::Polygon> = Vec::new();
    for r in &report.rows {
        if !polygons.iter().any(|p| **p == r.support.polygon) {
            polygons.push(&r.support.polygon);
        }
    }
    let points = report
        .rows
        .iter()
        .flat_map(|r| [[r.com_ground[0], r.com_ground[1]], r.zmp])
        .chain(polygons.iter().flat_map(|p| p.corners.iter().copied()))
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .map(page);
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for (a, b) in points {
        lo = (lo.0.min(a), lo.1.min(b));
        hi = (hi.0.max(a), hi.1.max(b));
    }
    if !lo.0.is_finite() {
        return Err(crate::plot::PlotError::Empty);
    }
    // A square view around everything, with a margin.
    let side = (hi.0 - lo.0).max(hi.1 - lo.1) * 1.15 + 0.01;
    let centre = ((lo.0 + hi.0) / 2.0, (lo.1 + hi.1) / 2.0);
    let (x0, x1) = (centre.0 - side / 2.0, centre.0 + side / 2.0);
    // A fifth more above, where the legend sits clear of the polygon; the page keeps the
    // scale the same both ways.
    let (y0, y1) = (centre.1 - side / 2.0, centre.1 + side * 0.7);
    let root = SVGBackend::new(path, (720, 880)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(x0 * 100.0..x1 * 100.0, y0 * 100.0..y1 * 100.0)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("the robot's right →  (cm)")
        .y_desc("forward ↑  (cm)")
        .light_line_style(WHITE)
        .draw()
        .map_err(|e| fail(&e))?;
    let cm = |p: [f64; 2]| {
        let (a, b) = page(p);
        (a * 100.0, b * 100.0)
    };
    for (k, p) in polygons.iter().enumerate() {
        let mut ring: Vec<(f64, f64)> = p.corners.iter().map(|c| cm(*c)).collect();
        if let Some(first) = ring.first().copied() {
            ring.push(first);
        }
        let shade = RGBColor(90, 90, 90).mix(if k == 0 { 0.9 } else { 0.35 });
        chart
            .draw_series(std::iter::once(PathElement::new(
                ring.clone(),
                shade.stroke_width(2),
            )))
            .map_err(|e| fail(&e))?;
        chart
            .draw_series(std::iter::once(Polygon::new(
                ring,
                RGBColor(120, 120, 120).mix(0.06),
            )))
            .map_err(|e| fail(&e))?;
    }
    let colour = |margin: f64| {
        if margin < 0.0 {
            RGBColor(214, 39, 40)
        } else if margin < report.min_margin_m {
            RGBColor(255, 150, 20)
        } else {
            RGBColor(44, 160, 44)
        }
    };
    let com: Vec<(f64, f64)> = report
        .rows
        .iter()
        .map(|r| cm([r.com_ground[0], r.com_ground[1]]))
        .collect();
    let zmp: Vec<(f64, f64)> = report
        .rows
        .iter()
        .filter(|r| r.zmp[0].is_finite())
        .map(|r| cm(r.zmp))
        .collect();
    chart
        .draw_series(std::iter::once(PathElement::new(
            zmp,
            RGBColor(31, 119, 180).mix(0.35),
        )))
        .map_err(|e| fail(&e))?
        .label("ZMP (×)")
        .legend(|(x, y)| Cross::new((x + 10, y), 5, RGBColor(31, 119, 180)));
    chart
        .draw_series(std::iter::once(PathElement::new(com, BLACK.mix(0.5))))
        .map_err(|e| fail(&e))?
        .label("centre of mass (●)")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
    chart
        .draw_series(
            report
                .rows
                .iter()
                .filter(|r| r.zmp[0].is_finite())
                .map(|r| Cross::new(cm(r.zmp), 4, colour(r.zmp_margin.distance).stroke_width(2))),
        )
        .map_err(|e| fail(&e))?;
    chart
        .draw_series(report.rows.iter().map(|r| {
            Circle::new(
                cm([r.com_ground[0], r.com_ground[1]]),
                4,
                colour(r.com.distance).filled(),
            )
        }))
        .map_err(|e| fail(&e))?;
    // What the colours say, in the legend.
    let min_cm = report.min_margin_m * 100.0;
    for (margin, label) in [
        (
            report.min_margin_m,
            format!("{min_cm:.1} cm or more inside"),
        ),
        (
            report.min_margin_m / 2.0,
            format!("inside, under {min_cm:.1} cm"),
        ),
        (-1.0, "outside: it falls".to_string()),
    ] {
        let c = colour(margin);
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(|e| fail(&e))?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x + 4, y - 4), (x + 14, y + 4)], c.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}
