//! The little 3D arithmetic balance needs: vectors, rotation matrices and rigid transforms,
//! in plain `f64` arrays (no dependency, so the WebAssembly plugin stays small).

/// A vector or point.
pub type V3 = [f64; 3];
/// A 3×3 matrix, row by row.
pub type M3 = [[f64; 3]; 3];

/// `a + b`.
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a − b`.
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `k · a`.
pub fn scale(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// `a · b`.
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`.
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `|a|`.
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// The identity matrix.
pub const IDENTITY: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// `m · v`.
pub fn mul_v(m: &M3, v: V3) -> V3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

/// `mᵀ · v`.
pub fn tmul_v(m: &M3, v: V3) -> V3 {
    [
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    ]
}

/// `a · b`.
pub fn mul(a: &M3, b: &M3) -> M3 {
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
        }
    }
    m
}

/// `mᵀ`.
pub fn transpose(m: &M3) -> M3 {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

/// The rotation by `angle` radians about the unit `axis`.
pub fn axis_angle(axis: V3, angle: f64) -> M3 {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let [x, y, z] = axis;
    [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ]
}

/// URDF's fixed-axis roll, pitch, yaw: `Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn rpy(roll: f64, pitch: f64, yaw: f64) -> M3 {
    let rx = axis_angle([1.0, 0.0, 0.0], roll);
    let ry = axis_angle([0.0, 1.0, 0.0], pitch);
    let rz = axis_angle([0.0, 0.0, 1.0], yaw);
    mul(&rz, &mul(&ry, &rx))
}

/// The rotation vector (axis × angle) of rotation `m`: the inverse of [`axis_angle`].
pub fn log(m: &M3) -> V3 {
    let v = [m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1]];
    let trace = m[0][0] + m[1][1] + m[2][2];
    // A small turn (a frame to the next): θ / sin θ by its series in sin² θ, which is |v|² / 4,
    // good to 1e-9 below 0.1 rad; no acos on the hot path.
    let s2 = dot(v, v) / 4.0;
    if trace > 0.0 && s2 < 0.01 {
        return scale(
            v,
            0.5 * (1.0 + s2 / 6.0 + 3.0 * s2 * s2 / 40.0 + 5.0 * s2 * s2 * s2 / 112.0),
        );
    }
    let cos = ((trace - 1.0) / 2.0).clamp(-1.0, 1.0);
    let angle = cos.acos();
    let sin = angle.sin();
    if sin.abs() < 1e-9 {
        if angle < 1.0 {
            // Small angles: the skew part is the rotation vector.
            return scale(v, 0.5);
        }
        // Near a half turn: the axis from the diagonal.
        let axis = [
            ((m[0][0] + 1.0) / 2.0).max(0.0).sqrt(),
            ((m[1][1] + 1.0) / 2.0)
                .max(0.0)
                .sqrt()
                .copysign(m[0][1] + m[1][0]),
            ((m[2][2] + 1.0) / 2.0)
                .max(0.0)
                .sqrt()
                .copysign(m[0][2] + m[2][0]),
        ];
        return scale(axis, angle);
    }
    scale(v, angle / (2.0 * sin))
}

/// A rigid transform: `p ↦ r · p + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The rotation.
    pub r: M3,
    /// The translation.
    pub t: V3,
}

impl Frame {
    /// The identity.
    pub const IDENTITY: Frame = Frame {
        r: IDENTITY,
        t: [0.0; 3],
    };

    /// `self ∘ other`: `other` first, then `self`.
    pub fn then(&self, other: &Frame) -> Frame {
        Frame {
            r: mul(&self.r, &other.r),
            t: add(mul_v(&self.r, other.t), self.t),
        }
    }

    /// The point `p` mapped.
    pub fn apply(&self, p: V3) -> V3 {
        add(mul_v(&self.r, p), self.t)
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Frame {
        let r = transpose(&self.r);
        Frame {
            t: scale(mul_v(&r, self.t), -1.0),
            r,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_about_z_takes_x_to_y_and_logs_back() {
        let r = axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2);
        let y = mul_v(&r, [1.0, 0.0, 0.0]);
        assert!(norm(sub(y, [0.0, 1.0, 0.0])) < 1e-15);
        let w = log(&r);
        assert!(norm(sub(w, [0.0, 0.0, std::f64::consts::FRAC_PI_2])) < 1e-12);
        let small = axis_angle([0.6, 0.0, 0.8], 1e-6);
        assert!(norm(sub(log(&small), [0.6e-6, 0.0, 0.8e-6])) < 1e-15);
        // Either side of the series' reach, the same as the exact form.
        for angle in [0.05, 0.0999, 0.1001, 0.3] {
            let r = axis_angle([0.0, 0.6, 0.8], angle);
            assert!(
                norm(sub(log(&r), [0.0, 0.6 * angle, 0.8 * angle])) < 1e-9 * angle,
                "{angle}"
            );
        }
        let half = axis_angle([0.0, 1.0, 0.0], std::f64::consts::PI);
        assert!(norm(sub(log(&half), [0.0, std::f64::consts::PI, 0.0])) < 1e-6);
    }

    #[test]
    fn a_frame_and_its_inverse_cancel() {
        let f = Frame {
            r: rpy(0.3, -0.2, 1.1),
            t: [0.1, -2.0, 0.5],
        };
        let p = [0.4, 0.5, -0.6];
        let back = f.inverse().apply(f.apply(p));
        assert!(norm(sub(back, p)) < 1e-14);
        let both = f.then(&f.inverse());
        assert!(norm(both.t) < 1e-14);
    }
}
