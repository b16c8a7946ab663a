//! The `balance` effect's correction: the least change of the joints it may move that keeps the
//! centre of mass and the zero-moment point a margin inside the support polygon.
//!
//! Outer passes, each: analyse the motion; at each frame find the nearest place for the centre
//! of mass's projection from which both it and the zero-moment point (which sits at the same
//! offset from it as now) are `margin` inside; spread those shifts smoothly over time (each
//! frame's shift is held for `SPREAD_S` around it, then blended), so the correction adds little
//! acceleration of its own; then move each frame's allowed joints by damped least squares to
//! shift the centre of mass so, keeping every foot that was on the ground where it was relative
//! to the stance foot, within the joint limits, each joint's change blurred over time as the
//! shift was. Passes repeat while they still gain: less shortfall from the margin over all
//! frames, and no lower a least static margin.

use crate::math::{self, V3};
use crate::model::{Kind, Model};
use crate::support::P2;

/// How long a frame's shift is held and blended around it, seconds.
const SPREAD_S: f64 = 0.06;
/// Outer passes at most.
const PASSES: usize = 6;
/// Least-squares steps a frame and pass.
const STEPS: usize = 4;
/// The largest joint change one step makes, radians: the linear model holds near the pose.
const MAX_STEP: f64 = 0.1;
/// A zero-moment point farther than this from the centre of mass's projection (metres) is a
/// jolt a shift cannot answer (the first frame leaving home at once): only the centre of mass
/// is pulled inside there.
const CHASE_M: f64 = 0.25;
/// The largest shift of the centre of mass a pass asks of a frame, metres (half a foot).
const MAX_SHIFT_M: f64 = 0.05;
/// A foot's size, metres: a turn of the foot by 1 rad weighs as a slide of this much.
const FOOT_M: f64 = 0.05;

/// Each channel's range, radians (or metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The lowest value.
    pub lower: f64,
    /// The highest value.
    pub upper: f64,
}

/// What the correction achieved.
#[derive(Debug, Clone, PartialEq)]
pub struct Balanced {
    /// The worst static and dynamic margins after it, metres.
    pub worst_com: f64,
    /// The worst dynamic margin after it.
    pub worst_zmp: f64,
    /// Frames whose joints it changed.
    pub changed: usize,
    /// Frames still under the margin.
    pub short: usize,
}

/// What the correction may do and must reach.
#[derive(Debug, Clone, Copy)]
pub struct Goal<'a> {
    /// Which channels it may move.
    pub allowed: &'a [bool],
    /// Each channel's range.
    pub limits: &'a [Limits],
    /// How far inside the support polygon (metres) both points must stay.
    pub margin: f64,
}

/// Moves the joints of `frames` (`width` a frame, reached at `times`, from `start`) that `goal`
/// allows, within its limits, so that the centre of mass and the zero-moment point stay at
/// least its margin inside the support polygon where they can.
pub fn keep_balanced(
    model: &Model,
    frames: &mut [f64],
    width: usize,
    times: &[f64],
    start: &[f64],
    goal: Goal<'_>,
) -> Balanced {
    let Goal {
        allowed,
        limits,
        margin,
    } = goal;
    let n = times.len();
    let joints: Vec<(usize, usize)> = model
        .links
        .iter()
        .enumerate()
        .filter(|(_, l)| l.kind != Kind::Fixed)
        .filter_map(|(i, l)| Some((i, l.channel?)))
        .filter(|&(_, c)| allowed.get(c).copied().unwrap_or(false) && c < width)
        .collect();
    // Which links are a foot's ancestors (or the foot): a joint there moves that foot.
    let above: Vec<Vec<bool>> = model
        .feet
        .iter()
        .map(|f| {
            let mut mark = vec![false; model.links.len()];
            let mut at = Some(f.link);
            while let Some(i) = at {
                mark[i] = true;
                at = model.links[i].parent;
            }
            mark
        })
        .collect();
    // Each frame's feet on the ground and their places relative to the stance foot, as given.
    let keep: Vec<Vec<(usize, math::Frame)>> = (0..n)
        .map(|k| {
            let q = &frames[k * width..(k + 1) * width];
            let pose = model.pose(q);
            let stance = model.stance(&pose);
            let support = model.support(&pose, stance, &model.planted(&pose, stance));
            let s = pose[model.feet[stance].link].inverse();
            support
                .feet
                .iter()
                .filter(|&&f| f != stance)
                .map(|&f| (f, s.then(&pose[model.feet[f].link])))
                .collect()
        })
        .collect();
    let mut changed = vec![false; n];
    let mut rows = model.analyse(frames, width, times, start);
    // How far the frames fall short of the margin, in all (a frame no shift can help, such as
    // the jump from home to a first pose, must not stop the others being helped).
    // The least static margin: what a shift of the centre of mass answers for directly, so no
    // pass may lower it.
    let worst_com = |rows: &[crate::FrameBalance]| {
        rows.iter()
            .map(|r| r.com.distance)
            .fold(f64::INFINITY, f64::min)
    };
    let short_of = |rows: &[crate::FrameBalance]| -> f64 {
        rows.iter()
            .map(|r| (margin - r.com.distance.min(r.zmp_margin.distance)).clamp(0.0, 1.0))
            .sum()
    };
    for _ in 0..PASSES {
        let shifts: Vec<P2> = rows
            .iter()
            .map(|r| {
                if r.com.distance >= margin && r.zmp_margin.distance >= margin {
                    return [0.0, 0.0];
                }
                let c = [r.com_ground[0], r.com_ground[1]];
                let off = if r.zmp[0].is_finite() {
                    [r.zmp[0] - c[0], r.zmp[1] - c[1]]
                } else {
                    [0.0, 0.0]
                };
                let p = &r.support.polygon;
                let mut q = p.pull_inside(c, margin);
                if off[0].hypot(off[1]) < CHASE_M {
                    for _ in 0..12 {
                        let z = p.pull_inside([q[0] + off[0], q[1] + off[1]], margin);
                        q = p.pull_inside([z[0] - off[0], z[1] - off[1]], margin);
                    }
                }
                // Inside both where they meet; else as near as the alternation gets.
                let d = [q[0] - c[0], q[1] - c[1]];
                let len = d[0].hypot(d[1]);
                if len > MAX_SHIFT_M {
                    [d[0] * MAX_SHIFT_M / len, d[1] * MAX_SHIFT_M / len]
                } else {
                    d
                }
            })
            .collect();
        if shifts.iter().all(|s| s[0] == 0.0 && s[1] == 0.0) {
            break;
        }
        let spread = spread(&shifts, times);
        // The shift that puts a point inside statically overshoots where the motion is fast
        // (the zero-moment point moves by the shift plus its own acceleration's share): try it
        // whole, then smaller, and keep the first that gains.
        let mut gained = None;
        for scale in [1.0, 0.5, 0.25, 0.125] {
            let mut trial = frames.to_vec();
            let mut moved = changed.clone();
            for k in 0..n {
                let d = [spread[k][0] * scale, spread[k][1] * scale];
                if d[0].abs() < 1e-6 && d[1].abs() < 1e-6 {
                    continue;
                }
                let q = &mut trial[k * width..(k + 1) * width];
                let target = [rows[k].com_ground[0] + d[0], rows[k].com_ground[1] + d[1]];
                shift_com(model, q, &joints, &above, &keep[k], limits, target);
                moved[k] = true;
            }
            // Each joint's change blurred as the shift was: frame-to-frame noise of the least
            // squares would be an acceleration of its own where frames are milliseconds apart.
            for &(_, c) in &joints {
                let change: Vec<f64> = (0..n)
                    .map(|k| trial[k * width + c] - frames[k * width + c])
                    .collect();
                let smooth = blur(&blur(&change, times, SPREAD_S / 2.0), times, SPREAD_S / 2.0);
                for k in 0..n {
                    let lim = limits.get(c).copied();
                    let v = frames[k * width + c] + smooth[k];
                    trial[k * width + c] = lim.map_or(v, |l| v.clamp(l.lower, l.upper));
                }
            }
            let next = model.analyse(&trial, width, times, start);
            if short_of(&next) < short_of(&rows) - 1e-6
                && worst_com(&next) >= worst_com(&rows) - 1e-4
            {
                gained = Some((trial, moved, next));
                break;
            }
        }
        // A pass that gains nothing ends the correction: a shift the feet cannot make is not
        // forced.
        let Some((trial, moved, next)) = gained else {
            break;
        };
        frames.copy_from_slice(&trial);
        changed = moved;
        rows = next;
    }
    let fold =
        |f: fn(&crate::FrameBalance) -> f64| rows.iter().map(f).fold(f64::INFINITY, f64::min);
    Balanced {
        worst_com: fold(|r| r.com.distance),
        worst_zmp: fold(|r| r.zmp_margin.distance),
        changed: changed.iter().filter(|c| **c).count(),
        short: rows
            .iter()
            .filter(|r| r.com.distance < margin - 1e-4 || r.zmp_margin.distance < margin - 1e-4)
            .count(),
    }
}

/// Each frame's shift held for `SPREAD_S` either side (the largest in each direction), then
/// averaged twice over `SPREAD_S` (a triangle): at least the shift each frame needed, changing
/// with a bounded acceleration.
fn spread(shifts: &[P2], times: &[f64]) -> Vec<P2> {
    let n = shifts.len();
    let mut out = vec![[0.0; 2]; n];
    for axis in 0..2 {
        for sign in [1.0, -1.0] {
            let part: Vec<f64> = shifts.iter().map(|s| (sign * s[axis]).max(0.0)).collect();
            if part.iter().all(|p| *p == 0.0) {
                continue;
            }
            let held: Vec<f64> = (0..n)
                .map(|k| {
                    part[window(times, k, SPREAD_S)]
                        .iter()
                        .copied()
                        .fold(0.0, f64::max)
                })
                .collect();
            let blurred = blur(&blur(&held, times, SPREAD_S / 2.0), times, SPREAD_S / 2.0);
            for k in 0..n {
                out[k][axis] += sign * blurred[k].max(part[k]);
            }
        }
    }
    out
}

/// The frames within `radius` seconds of frame `k`.
fn window(times: &[f64], k: usize, radius: f64) -> std::ops::Range<usize> {
    let lo = times[..k]
        .iter()
        .rposition(|t| times[k] - t > radius)
        .map_or(0, |i| i + 1);
    let hi = k + times[k..]
        .iter()
        .position(|t| t - times[k] > radius)
        .unwrap_or(times.len() - k);
    lo..hi
}

/// Each value averaged over the frames within `radius` seconds of it.
fn blur(values: &[f64], times: &[f64], radius: f64) -> Vec<f64> {
    (0..values.len())
        .map(|k| {
            let w = window(times, k, radius);
            values[w.clone()].iter().sum::<f64>() / w.len() as f64
        })
        .collect()
}

/// Moves frame `q`'s `joints` (link, channel) so the centre of mass's ground projection
/// reaches `target`, keeping each foot in `keep` where it is relative to the stance foot.
fn shift_com(
    model: &Model,
    q: &mut [f64],
    joints: &[(usize, usize)],
    above: &[Vec<bool>],
    keep: &[(usize, math::Frame)],
    limits: &[Limits],
    target: P2,
) {
    let k = joints.len();
    if k == 0 {
        return;
    }
    let mut stuck = vec![false; k];
    for _ in 0..STEPS {
        let pose = model.pose(q);
        let stance = model.stance(&pose);
        let planted = model.planted(&pose, stance);
        let com = model.com(&pose);
        let g = planted.apply(com);
        let err = [target[0] - g[0], target[1] - g[1]];
        // Subtree masses and mass-weighted centres, from the leaves in.
        let mut mass = vec![0.0; pose.len()];
        let mut moment: Vec<V3> = vec![[0.0; 3]; pose.len()];
        for i in (0..pose.len()).rev() {
            let l = &model.links[i];
            mass[i] += l.mass;
            moment[i] = math::add(moment[i], math::scale(pose[i].apply(l.com), l.mass));
            if let Some(p) = l.parent {
                mass[p] += mass[i];
                moment[p] = math::add(moment[p], moment[i]);
            }
        }
        let sf = pose[model.feet[stance].link];
        // Rows: the centre of mass (x, y on the ground), then 6 per kept foot.
        let rows = 2 + 6 * keep.len();
        let mut jac = vec![0.0; rows * k];
        let mut e = vec![0.0; rows];
        let mut w = vec![1.0; rows];
        e[0] = err[0];
        e[1] = err[1];
        for (f, (foot, rel0)) in keep.iter().enumerate() {
            let rel = sf.inverse().then(&pose[model.feet[*foot].link]);
            let dp = math::sub(rel0.t, rel.t);
            let dr = math::log(&math::mul(&rel0.r, &math::transpose(&rel.r)));
            for a in 0..3 {
                e[2 + 6 * f + a] = dp[a];
                e[5 + 6 * f + a] = dr[a];
                // A foot that slides 1 mm costs as much as the centre of mass 10 cm off its
                // target: the feet stay put and the shift is what gives.
                w[2 + 6 * f + a] = 1e4;
                w[5 + 6 * f + a] = 1e4 * FOOT_M * FOOT_M;
            }
        }
        let done =
            err[0].abs() < 2e-5 && err[1].abs() < 2e-5 && e[2..].iter().all(|x| x.abs() < 1e-5);
        if done {
            return;
        }
        for (col, &(link, _)) in joints.iter().enumerate() {
            if stuck[col] {
                continue;
            }
            let l = &model.links[link];
            let f = pose[link];
            let axis = math::mul_v(&f.r, l.axis);
            let o = f.t;
            let in_stance = above[stance][link];
            let (dc, ds) = match l.kind {
                Kind::Revolute => (
                    math::scale(
                        math::cross(
                            axis,
                            math::sub(math::scale(moment[link], 1.0 / mass[link].max(1e-12)), o),
                        ),
                        mass[link] / model.mass,
                    ),
                    math::cross(axis, math::sub(com, o)),
                ),
                Kind::Prismatic => (math::scale(axis, mass[link] / model.mass), axis),
                Kind::Fixed => continue,
            };
            let dcom = if in_stance { math::sub(dc, ds) } else { dc };
            let dg = math::mul_v(&planted.r, dcom);
            jac[col] = dg[0];
            jac[k + col] = dg[1];
            for (fi, (foot, _)) in keep.iter().enumerate() {
                let sign = f64::from(u8::from(above[*foot][link])) - f64::from(u8::from(in_stance));
                if sign == 0.0 {
                    continue;
                }
                let fo = pose[model.feet[*foot].link].t;
                let (dp, dr) = match l.kind {
                    Kind::Revolute => (math::cross(axis, math::sub(fo, o)), axis),
                    _ => (axis, [0.0; 3]),
                };
                let dp = math::tmul_v(&sf.r, math::scale(dp, sign));
                let dr = math::tmul_v(&sf.r, math::scale(dr, sign));
                for a in 0..3 {
                    jac[(2 + 6 * fi + a) * k + col] = dp[a];
                    jac[(5 + 6 * fi + a) * k + col] = dr[a];
                }
            }
        }
        // (Jᵀ W J + λ I) Δ = Jᵀ W e.
        let mut a = vec![0.0; k * k];
        let mut b = vec![0.0; k];
        for r in 0..rows {
            let row = &jac[r * k..(r + 1) * k];
            for i in 0..k {
                if row[i] == 0.0 {
                    continue;
                }
                b[i] += w[r] * row[i] * e[r];
                for j in 0..k {
                    a[i * k + j] += w[r] * row[i] * row[j];
                }
            }
        }
        for i in 0..k {
            a[i * k + i] += 1e-6;
        }
        let Some(mut step) = solve(&mut a, &mut b, k) else {
            return;
        };
        let largest = step.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if largest > MAX_STEP {
            step.iter_mut().for_each(|x| *x *= MAX_STEP / largest);
        }
        for (col, &(_, c)) in joints.iter().enumerate() {
            let lim = limits.get(c).copied().unwrap_or(Limits {
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
            });
            let v = q[c] + step[col];
            q[c] = v.clamp(lim.lower, lim.upper);
            if q[c] != v {
                stuck[col] = true;
            }
        }
    }
}

/// Solves the symmetric positive definite `a x = b` (`k × k`) by Cholesky; `None` if it is not.
fn solve(a: &mut [f64], b: &mut [f64], k: usize) -> Option<Vec<f64>> {
    for j in 0..k {
        let mut d = a[j * k + j];
        for p in 0..j {
            d -= a[j * k + p] * a[j * k + p];
        }
        if d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        a[j * k + j] = d;
        for i in j + 1..k {
            let mut s = a[i * k + j];
            for p in 0..j {
                s -= a[i * k + p] * a[j * k + p];
            }
            a[i * k + j] = s / d;
        }
    }
    for i in 0..k {
        let mut s = b[i];
        for p in 0..i {
            s -= a[i * k + p] * b[p];
        }
        b[i] = s / a[i * k + i];
    }
    for i in (0..k).rev() {
        let mut s = b[i];
        for p in i + 1..k {
            s -= a[p * k + i] * b[p];
        }
        b[i] = s / a[i * k + i];
    }
    Some(b.to_vec())
}
