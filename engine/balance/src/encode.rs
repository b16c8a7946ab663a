//! A model as one list of numbers: how the host hands a robot's mass model and soles to the
//! `balance` plugin (a `float-list` parameter of role `balance-model`), so that the plugin knows
//! no robot by name.
//!
//! `[1, links, feet, forward x, y, z]`, then per link `[parent (−1 for the root), kind (0
//! fixed, 1 revolute, 2 prismatic), channel (−1 none), rest, origin rotation (9, row by row),
//! origin translation (3), axis (3), mass, centre of mass (3), inertia xx xy xz yy yz zz,
//! balance (1: the effect may move it by default), lower, upper]`, then per foot `[link,
//! corners, x y z per corner]`. Channels index the motion's channels; values are radians (or
//! metres) and SI units.

use crate::math::V3;
use crate::model::{Foot, Kind, Link, Model, ModelError};
use crate::solve::Limits;

const VERSION: f64 = 1.0;
const PER_LINK: usize = 32;

/// A model list that cannot be read.
#[derive(Debug, Clone, PartialEq)]
pub struct DecodeError(pub String);

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<ModelError> for DecodeError {
    fn from(e: ModelError) -> Self {
        DecodeError(e.to_string())
    }
}

/// What the host says of each link beside the model: whether the effect may move its joint by
/// default, and the joint's limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkUse {
    /// The `balance` effect may move it unless told which joints to move.
    pub balance: bool,
    /// Its limits, radians (or metres).
    pub limits: Limits,
}

/// The list for `model`, each link with its `uses`, the robot facing `forward` (root frame).
pub fn encode(model: &Model, uses: &[LinkUse], forward: V3) -> Vec<f64> {
    let mut out = vec![VERSION, model.links.len() as f64, model.feet.len() as f64];
    out.extend(forward);
    for (l, u) in model.links.iter().zip(uses) {
        out.push(l.parent.map_or(-1.0, |p| p as f64));
        out.push(match l.kind {
            Kind::Fixed => 0.0,
            Kind::Revolute => 1.0,
            Kind::Prismatic => 2.0,
        });
        out.push(l.channel.map_or(-1.0, |c| c as f64));
        out.push(l.rest);
        out.extend(l.origin.r.iter().flatten());
        out.extend(l.origin.t);
        out.extend(l.axis);
        out.push(l.mass);
        out.extend(l.com);
        let i = l.inertia;
        out.extend([i[0][0], i[0][1], i[0][2], i[1][1], i[1][2], i[2][2]]);
        out.push(f64::from(u8::from(u.balance)));
        out.extend([u.limits.lower, u.limits.upper]);
    }
    for f in &model.feet {
        out.push(f.link as f64);
        out.push(f.sole.len() as f64);
        out.extend(f.sole.iter().flatten());
    }
    out
}

/// The model a list describes, with its channels' default `balance` flags and limits (by
/// channel, `channels` of them).
pub fn decode(
    list: &[f64],
    channels: usize,
) -> Result<(Model, Vec<bool>, Vec<Limits>), DecodeError> {
    let bad = |m: &str| {
        DecodeError(format!(
            "the balance model list {m} (the host fills it from the robot file: leave it empty)"
        ))
    };
    let mut at = 0usize;
    let mut take = |n: usize| -> Result<&[f64], DecodeError> {
        let s = list.get(at..at + n).ok_or_else(|| bad("ends early"))?;
        at += n;
        Ok(s)
    };
    let head = take(6)?;
    if head[0] != VERSION {
        return Err(bad("is of another version"));
    }
    let index = |x: f64, below: usize| -> Option<usize> {
        (x >= 0.0 && x.fract() == 0.0 && (x as usize) < below).then_some(x as usize)
    };
    let (n_links, n_feet) = (head[1], head[2]);
    let forward = [head[3], head[4], head[5]];
    let n_links =
        index(n_links, list.len() / PER_LINK + 1).ok_or_else(|| bad("has a bad link count"))?;
    let n_feet = index(n_feet, list.len() + 1).ok_or_else(|| bad("has a bad foot count"))?;
    let mut links = Vec::with_capacity(n_links);
    let mut allowed = vec![false; channels];
    let mut limits = vec![
        Limits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY
        };
        channels
    ];
    let mut home = vec![0.0; channels];
    for i in 0..n_links {
        let v = take(PER_LINK)?;
        let parent = if v[0] == -1.0 {
            None
        } else {
            Some(index(v[0], i).ok_or_else(|| bad("names a parent after its child"))?)
        };
        let kind = match v[1] {
            0.0 => Kind::Fixed,
            1.0 => Kind::Revolute,
            2.0 => Kind::Prismatic,
            _ => return Err(bad("has an unknown joint kind")),
        };
        let channel = if v[2] == -1.0 {
            None
        } else {
            Some(index(v[2], channels).ok_or_else(|| bad("names a channel the motion lacks"))?)
        };
        let r = [
            [v[4], v[5], v[6]],
            [v[7], v[8], v[9]],
            [v[10], v[11], v[12]],
        ];
        let inertia = [
            [v[23], v[24], v[25]],
            [v[24], v[26], v[27]],
            [v[25], v[27], v[28]],
        ];
        if let Some(c) = channel {
            allowed[c] = v[29] == 1.0;
            limits[c] = Limits {
                lower: v[30],
                upper: v[31],
            };
            home[c] = v[3];
        }
        links.push(Link {
            parent,
            origin: crate::math::Frame {
                r,
                t: [v[13], v[14], v[15]],
            },
            axis: [v[16], v[17], v[18]],
            kind,
            channel,
            rest: v[3],
            mass: v[19],
            com: [v[20], v[21], v[22]],
            inertia,
        });
    }
    let mut feet = Vec::with_capacity(n_feet);
    for _ in 0..n_feet {
        let h = take(2)?;
        let link = index(h[0], n_links).ok_or_else(|| bad("names a foot link it lacks"))?;
        let corners = index(h[1], list.len()).ok_or_else(|| bad("has a bad corner count"))?;
        let c = take(3 * corners)?;
        feet.push(Foot {
            link,
            sole: c.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
        });
    }
    if at != list.len() {
        return Err(bad("has numbers past its end"));
    }
    Ok((Model::new(links, feet, &home, forward)?, allowed, limits))
}
