//! `displace`: Bruderlin-Williams displacement mapping — a local, smooth edit.
//!
//! A natural cubic spline through the knots (0, 0), the given (frame, delta) points, and
//! (n−1, 0) is added to the named channels: the motion is reshaped around those frames, stays
//! continuous, and keeps its first and last pose.

use adverb_plugin::Motion;

/// The natural cubic spline through `(xs, ys)` (x strictly ascending), sampled at 0..n.
pub fn natural_spline(xs: &[f64], ys: &[f64], n: usize) -> Vec<f64> {
    let k = xs.len();
    if k < 2 {
        return vec![ys.first().copied().unwrap_or(0.0); n];
    }
    // Second derivatives M, natural ends M0 = Mk-1 = 0; tridiagonal system (Thomas algorithm).
    let h: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
    let mut m = vec![0.0; k];
    if k > 2 {
        let size = k - 2;
        let (mut diag, mut rhs) = (vec![0.0; size], vec![0.0; size]);
        let mut upper = vec![0.0; size];
        for i in 0..size {
            diag[i] = 2.0 * (h[i] + h[i + 1]);
            upper[i] = h[i + 1];
            rhs[i] = 6.0 * ((ys[i + 2] - ys[i + 1]) / h[i + 1] - (ys[i + 1] - ys[i]) / h[i]);
        }
        for i in 1..size {
            let w = h[i] / diag[i - 1];
            diag[i] -= w * upper[i - 1];
            rhs[i] -= w * rhs[i - 1];
        }
        m[size] = rhs[size - 1] / diag[size - 1];
        for i in (0..size - 1).rev() {
            m[i + 1] = (rhs[i] - upper[i] * m[i + 2]) / diag[i];
        }
    }
    // The frames ascend, so the segment index only moves forward.
    let mut j = 0;
    (0..n)
        .map(|f| {
            let x = f as f64;
            while j + 2 < k && xs[j + 1] <= x {
                j += 1;
            }
            let (x0, x1, hj) = (xs[j], xs[j + 1], h[j]);
            let (a, b) = ((x1 - x) / hj, (x - x0) / hj);
            a * ys[j]
                + b * ys[j + 1]
                + ((a * a * a - a) * m[j] + (b * b * b - b) * m[j + 1]) * hj * hj / 6.0
        })
        .collect()
}

/// The effect.
pub fn apply(params: &DisplaceParams, mut motion: Motion) -> Result<Motion, String> {
    let Some(table) = &params.points else {
        return Ok(motion);
    };
    let n = motion.frames();
    let last = n.saturating_sub(1) as f64;
    if let Some(&x) = table.xs().iter().find(|&&x| x <= 0.0 || x >= last) {
        return Err(format!(
            "point at frame {x} is not strictly inside the motion's frames 0..{last}"
        ));
    }
    let mut xs = vec![0.0];
    xs.extend_from_slice(table.xs());
    xs.push(last);
    let mut ys = vec![0.0];
    ys.extend_from_slice(table.ys());
    ys.push(0.0);
    let offset: Vec<f32> = natural_spline(&xs, &ys, n)
        .into_iter()
        .map(|d| d as f32)
        .collect();
    let picked = motion.pick(&params.channels)?;
    for (channel, _) in motion.channels.iter_mut().zip(picked).filter(|(_, p)| *p) {
        for (s, d) in channel.samples.iter_mut().zip(&offset) {
            *s += d;
        }
    }
    Ok(motion)
}

// The typed parameters (`DisplaceParams`), `run` and the plugin's exports, from the spec.
adverb_plugin::effect! {
    spec: "../../effect-specs/displace.toml",
    apply: apply,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spline_passes_through_its_knots() {
        let s = natural_spline(&[0.0, 3.0, 6.0, 10.0], &[0.0, 5.0, -2.0, 0.0], 11);
        for (x, y) in [(0, 0.0), (3, 5.0), (6, -2.0), (10, 0.0)] {
            assert!((s[x] - y).abs() < 1e-12, "{x}: {}", s[x]);
        }
    }

    #[test]
    fn one_bump_by_hand() {
        // Knots (0,0), (2,4), (4,0): symmetric, M1 from 2*(2+2)*M1 = 6*((0-4)/2 - (4-0)/2) = -24
        // -> M1 = -3. At x = 1: a = b = 1/2 on [0,2]: 0.5*0 + 0.5*4 + ((1/8-1/2)*0 + (1/8-1/2)*(-3))*4/6 = 2.75.
        let s = natural_spline(&[0.0, 2.0, 4.0], &[0.0, 4.0, 0.0], 5);
        assert!((s[1] - 2.75).abs() < 1e-12, "{}", s[1]);
    }
}
