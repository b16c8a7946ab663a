//! The support polygon: the convex hull of the soles on the ground, and how far a point is
//! inside it.

/// A point on the ground: x forward, y to the robot's left, metres.
pub type P2 = [f64; 2];

/// Which side of the support polygon an edge is on, seen from the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edge {
    /// In front (the edge's outward normal points forward).
    Toe,
    /// Behind.
    Heel,
    /// To the side, toward the other foot (single support only).
    Inner,
    /// To the side, away from the robot's middle.
    Outer,
}

impl Edge {
    /// `toe`, `heel`, `inner`, `outer`.
    pub fn name(self) -> &'static str {
        match self {
            Edge::Toe => "toe",
            Edge::Heel => "heel",
            Edge::Inner => "inner",
            Edge::Outer => "outer",
        }
    }
}

/// A convex polygon, counter-clockwise seen from above.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    /// The corners, counter-clockwise.
    pub corners: Vec<P2>,
}

/// Where a point is against a polygon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margin {
    /// The distance to the nearest edge, positive inside, negative outside (metres).
    pub distance: f64,
    /// The nearest edge, by its index (edge `i` runs from corner `i` to corner `i + 1`).
    pub edge: usize,
    /// That edge's outward normal.
    pub normal: P2,
}

fn cross(o: P2, a: P2, b: P2) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

impl Polygon {
    /// The convex hull of `points` (Andrew's monotone chain); collinear points are dropped.
    pub fn hull(points: &[P2]) -> Polygon {
        let mut p: Vec<P2> = points.to_vec();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        p.dedup();
        if p.len() < 3 {
            return Polygon { corners: p };
        }
        let mut hull: Vec<P2> = Vec::with_capacity(2 * p.len());
        for pass in 0..2 {
            let start = hull.len();
            let points: Box<dyn Iterator<Item = &P2>> = if pass == 0 {
                Box::new(p.iter())
            } else {
                Box::new(p.iter().rev())
            };
            for &q in points {
                while hull.len() >= start + 2
                    && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
                {
                    hull.pop();
                }
                hull.push(q);
            }
            hull.pop();
        }
        Polygon { corners: hull }
    }

    /// Each edge with a length: its index, first corner, direction (not unit), length and
    /// outward unit normal.
    fn edges(&self) -> impl Iterator<Item = (usize, P2, P2, f64, P2)> + '_ {
        let n = self.corners.len();
        (0..n).filter_map(move |i| {
            let a = self.corners[i];
            let b = self.corners[(i + 1) % n];
            let d = [b[0] - a[0], b[1] - a[1]];
            let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
            (len > 0.0).then(|| (i, a, d, len, [d[1] / len, -d[0] / len]))
        })
    }

    /// The signed distance from `p` to the nearest edge, positive inside. A polygon of fewer
    /// than three corners has no inside: every point is outside it.
    pub fn margin(&self, p: P2) -> Margin {
        let n = self.corners.len();
        let mut inside = n >= 3;
        let mut best_line = (f64::INFINITY, 0, [0.0, 0.0]);
        let mut best_segment = (f64::INFINITY, 0, [0.0, 0.0]);
        for (i, a, [dx, dy], len, normal) in self.edges() {
            // Outward along the normal is positive: outside this edge's line.
            let out = (p[0] - a[0]) * normal[0] + (p[1] - a[1]) * normal[1];
            if out > 0.0 {
                inside = false;
            }
            if -out < best_line.0 {
                best_line = (-out, i, normal);
            }
            let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (len * len)).clamp(0.0, 1.0);
            let (ex, ey) = (p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
            let d = (ex * ex + ey * ey).sqrt();
            if d < best_segment.0 {
                best_segment = (d, i, normal);
            }
        }
        if inside {
            Margin {
                distance: best_line.0,
                edge: best_line.1,
                normal: best_line.2,
            }
        } else {
            Margin {
                distance: -best_segment.0,
                edge: best_segment.1,
                normal: best_segment.2,
            }
        }
    }

    /// The nearest point to `p` that is at least `margin` inside, as far as the polygon is wide
    /// enough: the edges' lines moved in by `margin`, projected onto in turn.
    pub fn pull_inside(&self, p: P2, margin: f64) -> P2 {
        let mut q = p;
        let n = self.corners.len();
        if n < 3 {
            return q;
        }
        for _ in 0..8 {
            let mut moved = false;
            for (_, a, _, _, normal) in self.edges() {
                let out = (q[0] - a[0]) * normal[0] + (q[1] - a[1]) * normal[1] + margin;
                if out > 1e-12 {
                    q = [q[0] - out * normal[0], q[1] - out * normal[1]];
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
        q
    }

    /// Which side edge `edge` is on: by its outward normal, forward (toe) or back (heel) where
    /// that is its larger part, else a side; a side edge is inner when it faces `middle_y` (the
    /// robot's middle, only for single support).
    pub fn edge_kind(
        &self,
        margin: &Margin,
        single_support_at: Option<f64>,
        middle_y: f64,
    ) -> Edge {
        let [nx, ny] = margin.normal;
        if nx.abs() >= ny.abs() {
            return if nx > 0.0 { Edge::Toe } else { Edge::Heel };
        }
        match single_support_at {
            // A foot left of the middle: its left edge is outer.
            Some(foot_y) if (foot_y - middle_y) * ny < 0.0 => Edge::Inner,
            _ => Edge::Outer,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Polygon {
        Polygon::hull(&[
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
            [0.5, 0.0],
        ])
    }

    #[test]
    fn the_hull_of_a_square_and_points_inside_it_is_its_four_corners() {
        let p = square();
        assert_eq!(p.corners.len(), 4);
        // Counter-clockwise: positive area.
        let area: f64 = (0..4)
            .map(|i| {
                let (a, b) = (p.corners[i], p.corners[(i + 1) % 4]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum::<f64>()
            / 2.0;
        assert!((area - 1.0).abs() < 1e-15);
    }

    #[test]
    fn a_margin_is_the_distance_to_the_nearest_edge_signed_by_inside() {
        let p = square();
        let m = p.margin([0.9, 0.5]);
        assert!((m.distance - 0.1).abs() < 1e-15);
        assert_eq!(m.normal, [1.0, 0.0]);
        let out = p.margin([1.3, 0.5]);
        assert!((out.distance + 0.3).abs() < 1e-15);
        // Past a corner: the distance to the corner.
        let corner = p.margin([1.3, 1.4]);
        assert!((corner.distance + 0.5).abs() < 1e-15);
        assert_eq!(p.edge_kind(&m, None, 0.5), Edge::Toe);
        let side = p.margin([0.5, 0.95]);
        assert_eq!(p.edge_kind(&side, None, 0.5), Edge::Outer);
        // A foot right of the middle: its left edge faces the other foot.
        assert_eq!(p.edge_kind(&side, Some(0.5), 2.0), Edge::Inner);
    }

    #[test]
    fn pulled_inside_a_point_ends_at_the_margin() {
        let p = square();
        let q = p.pull_inside([1.5, 1.5], 0.1);
        assert!(
            (q[0] - 0.9).abs() < 1e-12 && (q[1] - 0.9).abs() < 1e-12,
            "{q:?}"
        );
        assert!((p.margin(q).distance - 0.1).abs() < 1e-12);
        assert_eq!(p.pull_inside([0.5, 0.5], 0.1), [0.5, 0.5]);
    }
}
