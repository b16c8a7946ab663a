//! Whether a robot stands, and keeping it standing.
//!
//! A [`Model`] is a robot's links (each with its joint, mass, centre of mass and inertia) and its
//! feet's soles. Posed from joint values, it is planted on the ground the way `adverb figure`
//! plants the stance foot: the lowest foot stays where it is at home, its sole flat on the
//! ground, "up" the sole's normal. [`Model::analyse`] gives, frame by frame, the centre of mass,
//! the zero-moment point from the whole body's accelerations, and their signed distances to the
//! support polygon (the convex hull of the soles on the ground). [`keep_balanced`] is the
//! `balance` effect's correction: the least change of the joints it may move that keeps both
//! inside by a margin.
//!
//! Plain `f64` arithmetic without dependencies: the host's checks and the WebAssembly plugin
//! run this same code. docs/balance.md has the conventions.

mod analysis;
mod encode;
pub mod math;
mod model;
mod solve;
pub mod support;

pub use analysis::FrameBalance;
pub use encode::{DecodeError, LinkUse, decode, encode};
pub use model::{Foot, GRAVITY, Kind, Link, Model, ModelError, ON_GROUND_M, Pose, Support};
pub use solve::{Balanced, Goal, Limits, keep_balanced};
pub use support::{Edge, Margin, P2, Polygon};

#[cfg(test)]
mod tests {
    use super::math::{Frame, IDENTITY};
    use super::*;

    /// A foot 10 cm square (x, y in ±0.05 m) as the root, and a body above it on a joint at
    /// 5 cm: `kind` about or along x-forward's axis, its 1 kg point mass 0.5 m above the joint.
    fn stick(kind: Kind, axis: [f64; 3]) -> Model {
        let foot = Link {
            parent: None,
            origin: Frame::IDENTITY,
            axis: [1.0, 0.0, 0.0],
            kind: Kind::Fixed,
            channel: None,
            rest: 0.0,
            mass: 0.0,
            com: [0.0; 3],
            inertia: [[0.0; 3]; 3],
        };
        let body = Link {
            parent: Some(0),
            origin: Frame {
                r: IDENTITY,
                t: [0.0, 0.0, 0.05],
            },
            axis,
            kind,
            channel: Some(0),
            rest: 0.0,
            mass: 1.0,
            com: [0.0, 0.0, 0.5],
            inertia: [[0.0; 3]; 3],
        };
        let sole = vec![
            [-0.05, -0.05, 0.0],
            [0.05, -0.05, 0.0],
            [0.05, 0.05, 0.0],
            [-0.05, 0.05, 0.0],
        ];
        Model::new(
            vec![foot, body],
            vec![Foot { link: 0, sole }],
            &[0.0],
            [1.0, 0.0, 0.0],
        )
        .unwrap()
    }

    /// Leaning θ about y puts the mass at x = 0.5 sin θ: the static margin is 0.05 − 0.5 sin θ
    /// to the toe edge, worked by hand.
    #[test]
    fn a_leaning_stick_has_the_margin_worked_by_hand() {
        let model = stick(Kind::Revolute, [0.0, 1.0, 0.0]);
        for theta in [0.0f64, 0.05, 0.1, 0.2] {
            let rows = model.analyse(&[theta], 1, &[1e3], &[theta]);
            let want = 0.05 - 0.5 * theta.sin();
            assert!(
                (rows[0].com.distance - want).abs() < 1e-12,
                "{theta}: {:?}",
                rows[0].com
            );
            if theta > 0.0 {
                assert_eq!(rows[0].com_edge, Edge::Toe);
            }
        }
    }

    /// A mass sliding forward along x at 0, 0.01, 0.03 m (frames 0.1 s apart, from rest at 0):
    /// at the middle frame its acceleration is (0.03 − 2·0.01 + 0) / 0.1² = 1 m/s², so the ZMP
    /// is at 0.01 − 0.55 · 1 / 9.81 (the mass is 0.55 m up), worked by hand.
    #[test]
    fn a_sliding_mass_moves_the_zmp_as_worked_by_hand() {
        let model = stick(Kind::Prismatic, [1.0, 0.0, 0.0]);
        let rows = model.analyse(&[0.0, 0.01, 0.03], 1, &[0.1, 0.2, 0.3], &[0.0]);
        let want = 0.01 - 0.55 * 1.0 / GRAVITY;
        assert!((rows[1].zmp[0] - want).abs() < 1e-12, "{:?}", rows[1].zmp);
        assert!((rows[1].zmp_margin.distance - (want + 0.05)).abs() < 1e-12);
        assert_eq!(rows[1].zmp_edge, Edge::Heel);
        // The static margin is the mass's place: 0.05 - 0.01 to the toe.
        assert!((rows[1].com.distance - 0.04).abs() < 1e-12);
    }

    /// The two-link inverted pendulum of the golden case: an ankle (the effect may move it) and
    /// a hip (it may not) on one sole. Hip bent 0.3 rad forward: the effect leans the ankle back
    /// until the centre of mass is 2 cm inside the toe edge, the hip untouched. The ankle angle
    /// that does it is found here by bisection on the hand formula
    /// x = (m1 l1/2 sin a + m2 (l1 sin a + r2 sin(a + h))) / (m1 + m2).
    #[test]
    fn the_balance_correction_leans_an_inverted_pendulum_back_to_the_margin() {
        let (m1, l1, m2, r2, hip) = (1.0, 0.4, 2.0, 0.3, 0.3f64);
        let link = |parent, z: f64, mass, com: f64, channel| Link {
            parent: Some(parent),
            origin: Frame {
                r: IDENTITY,
                t: [0.0, 0.0, z],
            },
            axis: [0.0, 1.0, 0.0],
            kind: Kind::Revolute,
            channel: Some(channel),
            rest: 0.0,
            mass,
            com: [0.0, 0.0, com],
            inertia: [[0.0; 3]; 3],
        };
        let foot = Link {
            kind: Kind::Fixed,
            parent: None,
            channel: None,
            origin: Frame::IDENTITY,
            mass: 0.0,
            ..link(0, 0.0, 0.0, 0.0, 0)
        };
        let sole = vec![
            [-0.05, -0.05, 0.0],
            [0.05, -0.05, 0.0],
            [0.05, 0.05, 0.0],
            [-0.05, 0.05, 0.0],
        ];
        let model = Model::new(
            vec![foot, link(0, 0.0, m1, l1 / 2.0, 0), link(1, l1, m2, r2, 1)],
            vec![Foot { link: 0, sole }],
            &[0.0, 0.0],
            [1.0, 0.0, 0.0],
        )
        .unwrap();
        let x = |a: f64| {
            (m1 * l1 / 2.0 * a.sin() + m2 * (l1 * a.sin() + r2 * (a + hip).sin())) / (m1 + m2)
        };
        let (mut lo, mut hi) = (-0.5, 0.0);
        for _ in 0..100 {
            let mid = (lo + hi) / 2.0;
            if x(mid) > 0.03 { hi = mid } else { lo = mid }
        }
        // A held pose: frames a second apart, so the accelerations are small.
        let mut frames = vec![0.0, hip, 0.0, hip, 0.0, hip];
        let limits = [Limits {
            lower: -1.0,
            upper: 1.0,
        }; 2];
        let done = keep_balanced(
            &model,
            &mut frames,
            2,
            &[1.0, 2.0, 3.0],
            &[0.0, hip],
            Goal {
                allowed: &[true, false],
                limits: &limits,
                margin: 0.02,
            },
        );
        assert_eq!(done.short, 0, "{done:?}");
        for k in 0..3 {
            assert_eq!(
                frames[2 * k + 1],
                hip,
                "the hip is not the effect's to move"
            );
        }
        // The middle frame is held on both sides: static, so the COM is at the margin.
        assert!((frames[2] - lo).abs() < 2e-3, "ankle {} vs {lo}", frames[2]);
        assert!(done.worst_com >= 0.02 - 1e-4, "{done:?}");
    }

    #[test]
    fn a_model_list_reads_back_as_the_same_model() {
        let model = stick(Kind::Revolute, [0.0, 1.0, 0.0]);
        let uses = [
            LinkUse {
                balance: false,
                limits: Limits {
                    lower: 0.0,
                    upper: 0.0,
                },
            },
            LinkUse {
                balance: true,
                limits: Limits {
                    lower: -0.5,
                    upper: 0.25,
                },
            },
        ];
        let list = encode(&model, &uses, [1.0, 0.0, 0.0]);
        let (back, allowed, limits) = decode(&list, 1).unwrap();
        assert_eq!(back, model);
        assert_eq!(allowed, vec![true]);
        assert_eq!(
            limits,
            vec![Limits {
                lower: -0.5,
                upper: 0.25
            }]
        );
        assert!(
            decode(&list[..list.len() - 1], 1)
                .unwrap_err()
                .0
                .contains("ends early")
        );
        assert!(
            decode(&list, 0)
                .unwrap_err()
                .0
                .contains("channel the motion lacks")
        );
    }
}
