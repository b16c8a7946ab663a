//! Balance frame by frame: the centre of mass, the zero-moment point from the whole body's
//! motion, and how far inside the support polygon each lies.
//!
//! Velocities and accelerations are finite differences over the times the poses are reached:
//! before the first frame the robot rests in the start pose at time 0, and after the last it
//! holds it (so the end's stop counts). For each link `i` with mass `m`, centre of mass `x`
//! and inertia `I` (about `x`, turned into the ground frame), the gravito-inertial force is
//! `F = Σ m (ẍ − g)` and the rate of angular momentum about the centre of mass `c` is
//! `Ḣ = Σ m (x − c) × ẍ + I ω̇ + ω × I ω`. The zero-moment point is where the moment of that
//! wrench has no horizontal part: `zmp = (c_x − (Ḣ_y + c_z F_x) / F_z, c_y + (Ḣ_x − c_z F_y) / F_z)`.
//!
//! `F` and `Ḣ` are averaged over the frames within [`SERVO_RESPONSE_S`] of each frame (each
//! weighted by the time it stands for): a servo does not change speed within a few milliseconds,
//! so a motion sampled finely (kb-interp's in-betweens, a stop at the end) is judged on what the
//! servos can do, not on a difference quotient that grows with the frame rate. Frames farther
//! apart than that (the bundled keyframes) are each judged alone.

use crate::math::{self, M3, V3};
use crate::model::{GRAVITY, Model, Support};
use crate::support::{Edge, Margin, P2};

/// How fast a servo answers a change of speed, seconds: accelerations are averaged over this
/// much either side of a frame.
pub const SERVO_RESPONSE_S: f64 = 0.05;

/// Balance at one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameBalance {
    /// When the pose is reached, seconds.
    pub time_s: f64,
    /// The centre of mass in the root link's frame, metres.
    pub com_root: V3,
    /// The centre of mass on the ground frame (x forward, y left, z its height), metres.
    pub com_ground: V3,
    /// The zero-moment point on the ground (NaN when the robot would be in free fall).
    pub zmp: P2,
    /// The centre of mass's projection against the support polygon (static).
    pub com: Margin,
    /// Its nearest edge.
    pub com_edge: Edge,
    /// The zero-moment point against the support polygon (dynamic).
    pub zmp_margin: Margin,
    /// Its nearest edge.
    pub zmp_edge: Edge,
    /// The support polygon and the feet on the ground.
    pub support: Support,
}

/// One pose on the ground: what the differences need.
#[derive(Clone)]
struct Sample {
    t: f64,
    x: Vec<V3>,
    r: Vec<M3>,
    com: V3,
    com_root: V3,
    support: Support,
}

impl Model {
    fn sample(&self, q: &[f64], t: f64, support: bool) -> Sample {
        let pose = self.pose(q);
        let stance = self.stance(&pose);
        let planted = self.planted(&pose, stance);
        let (mut x, mut r) = (
            Vec::with_capacity(pose.len()),
            Vec::with_capacity(pose.len()),
        );
        for (l, f) in self.links.iter().zip(&pose) {
            let world = planted.then(f);
            x.push(world.apply(l.com));
            r.push(world.r);
        }
        let com_root = self.com(&pose);
        Sample {
            t,
            x,
            r,
            com: planted.apply(com_root),
            com_root,
            support: if support {
                self.support(&pose, stance, &planted)
            } else {
                Support {
                    polygon: crate::support::Polygon {
                        corners: Vec::new(),
                    },
                    feet: Vec::new(),
                    single_at: None,
                }
            },
        }
    }

    /// Balance at every frame of a motion: `frames` joint values per frame (`width` a frame,
    /// by channel), reached at `times` (seconds, increasing), starting at rest in `start` at 0.
    pub fn analyse(
        &self,
        frames: &[f64],
        width: usize,
        times: &[f64],
        start: &[f64],
    ) -> Vec<FrameBalance> {
        let n = times.len();
        let mut out = Vec::with_capacity(n);
        if n == 0 || width == 0 {
            return out;
        }
        let frame = |k: usize| &frames[k * width..(k + 1) * width];
        let mut before = self.sample(start, 0.0, false);
        let mut now = self.sample(frame(0), times[0], true);
        // Each frame's wrench, the time it stands for, and its row (the ZMP filled in below).
        let mut wrenches: Vec<(V3, V3, f64)> = Vec::with_capacity(n);
        for k in 0..n {
            let next = if k + 1 < n {
                self.sample(frame(k + 1), times[k + 1], true)
            } else {
                // Held: the same pose one interval later.
                let h = (now.t - before.t).max(1e-3);
                Sample {
                    t: now.t + h,
                    ..now.clone()
                }
            };
            let (force, moment) = self.wrench(&before, &now, &next);
            wrenches.push((force, moment, ((next.t - before.t) / 2.0).max(1e-9)));
            out.push(self.row(&mut now, force, moment));
            before = now;
            now = next;
        }
        // Averaged over the servos' response time where frames are closer than it.
        let (mut lo, mut hi) = (0, 0);
        for row in &mut out {
            let t = row.time_s;
            while times[lo] < t - SERVO_RESPONSE_S {
                lo += 1;
            }
            while hi + 1 < n && times[hi + 1] <= t + SERVO_RESPONSE_S {
                hi += 1;
            }
            if lo == hi {
                continue;
            }
            let (mut f, mut m, mut w) = ([0.0; 3], [0.0; 3], 0.0);
            for (fj, mj, wj) in &wrenches[lo..=hi] {
                f = math::add(f, math::scale(*fj, *wj));
                m = math::add(m, math::scale(*mj, *wj));
                w += wj;
            }
            let (f, m) = (math::scale(f, 1.0 / w), math::scale(m, 1.0 / w));
            let (zmp_margin, zmp_edge, zmp) = self.zmp_of(row.com_ground, &row.support, f, m);
            row.zmp = zmp;
            row.zmp_margin = zmp_margin;
            row.zmp_edge = zmp_edge;
        }
        out
    }

    /// The gravito-inertial force and the rate of angular momentum about the centre of mass at
    /// `b`, from its neighbours `a` and `c`.
    fn wrench(&self, a: &Sample, b: &Sample, c: &Sample) -> (V3, V3) {
        let (h1, h2) = ((b.t - a.t).max(1e-6), (c.t - b.t).max(1e-6));
        let mid = (h1 + h2) / 2.0;
        let mut force = [0.0; 3];
        let mut moment = [0.0; 3];
        for (i, l) in self.links.iter().enumerate() {
            if l.mass == 0.0 {
                continue;
            }
            let v1 = math::scale(math::sub(b.x[i], a.x[i]), 1.0 / h1);
            let v2 = math::scale(math::sub(c.x[i], b.x[i]), 1.0 / h2);
            let acc = math::scale(math::sub(v2, v1), 1.0 / mid);
            let gravito = math::sub(acc, [0.0, 0.0, -GRAVITY]);
            force = math::add(force, math::scale(gravito, l.mass));
            moment = math::add(
                moment,
                math::scale(math::cross(math::sub(b.x[i], b.com), acc), l.mass),
            );
            // ω on each side, in the ground frame: log(R_next · R_nowᵀ) / h.
            let w1 = math::scale(
                math::log(&math::mul(&b.r[i], &math::transpose(&a.r[i]))),
                1.0 / h1,
            );
            let w2 = math::scale(
                math::log(&math::mul(&c.r[i], &math::transpose(&b.r[i]))),
                1.0 / h2,
            );
            let dw = math::scale(math::sub(w2, w1), 1.0 / mid);
            let w = math::scale(math::add(w1, w2), 0.5);
            // I in the ground frame: R I Rᵀ.
            let inertia = math::mul(&b.r[i], &math::mul(&l.inertia, &math::transpose(&b.r[i])));
            let spin = math::add(
                math::mul_v(&inertia, dw),
                math::cross(w, math::mul_v(&inertia, w)),
            );
            moment = math::add(moment, spin);
        }
        (force, moment)
    }

    /// A frame's row from its sample (whose support it takes: the differences after it need
    /// only the links) and its wrench.
    fn row(&self, b: &mut Sample, force: V3, moment: V3) -> FrameBalance {
        let support = std::mem::replace(
            &mut b.support,
            Support {
                polygon: crate::support::Polygon {
                    corners: Vec::new(),
                },
                feet: Vec::new(),
                single_at: None,
            },
        );
        let c0 = b.com;
        let com = support.polygon.margin([c0[0], c0[1]]);
        let (zmp_margin, zmp_edge, zmp) = self.zmp_of(c0, &support, force, moment);
        FrameBalance {
            time_s: b.t,
            com_root: b.com_root,
            com_ground: c0,
            zmp,
            com_edge: self.edge(&support, &com),
            zmp_edge,
            com,
            zmp_margin,
            support,
        }
    }

    /// The zero-moment point of a wrench about centre of mass `c0`, and its margin and edge.
    fn zmp_of(&self, c0: V3, support: &Support, force: V3, moment: V3) -> (Margin, Edge, P2) {
        let zmp = if force[2] > 1e-9 {
            [
                c0[0] - (moment[1] + c0[2] * force[0]) / force[2],
                c0[1] + (moment[0] - c0[2] * force[1]) / force[2],
            ]
        } else {
            [f64::NAN, f64::NAN]
        };
        let polygon = &support.polygon;
        let zmp_margin = if zmp[0].is_finite() {
            polygon.margin(zmp)
        } else {
            Margin {
                distance: f64::NEG_INFINITY,
                ..polygon.margin([c0[0], c0[1]])
            }
        };
        let edge = self.edge(support, &zmp_margin);
        (zmp_margin, edge, zmp)
    }
}
