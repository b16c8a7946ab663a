//! `kb-interp`: Kochanek-Bartels (TCB) spline interpolation between keyframes.
//!
//! Inserts `steps` frames between each pair of keyframes along a Hermite curve whose tangents
//! are shaped by tension, continuity and bias (the thesis, section 9.1.1.1; exact contract in
//! EFFECTS.md). The frame rate is kept, so the motion lasts `steps + 1` times longer, unless
//! `keep_duration` raises the rate instead.

use adverb_plugin::{Motion, Params};

/// The TCB shape parameters.
#[derive(Debug, Clone, Copy)]
pub struct Tcb {
    /// Tension t: -1 loose/overshooting .. 1 tight.
    pub tension: f32,
    /// Continuity c: -1 sharp corners .. 1 inverted corners.
    pub continuity: f32,
    /// Bias b: negative leads (anticipation), positive lags (follow-through).
    pub bias: f32,
}

/// Interpolates one channel: `(n-1)(steps+1)+1` samples for `n >= 2`, the input otherwise.
pub fn interpolate(p: &[f32], steps: usize, tcb: Tcb) -> Vec<f32> {
    let n = p.len();
    if n < 2 {
        return p.to_vec();
    }
    let Tcb {
        tension: t,
        continuity: c,
        bias: b,
    } = tcb;
    // Tangent weights (thesis 9.1.1.1): incoming and outgoing differences.
    let a1 = (1.0 - t) * (1.0 - c) * (1.0 + b) / 2.0;
    let b1 = (1.0 - t) * (1.0 + c) * (1.0 - b) / 2.0;
    let a2 = (1.0 - t) * (1.0 + c) * (1.0 + b) / 2.0;
    let b2 = (1.0 - t) * (1.0 - c) * (1.0 - b) / 2.0;
    // The Hermite basis depends only on k: compute it once, as four arrays so that the inner
    // loop below is four multiply-adds over contiguous lanes (it vectorises).
    let per = steps + 1;
    let s = |k: usize| k as f32 / per as f32;
    let basis = |f: fn(f32) -> f32| (0..per).map(|k| f(s(k))).collect::<Vec<f32>>();
    let h = [
        basis(|s| 2.0 * s * s * s - 3.0 * s * s + 1.0),
        basis(|s| -2.0 * s * s * s + 3.0 * s * s),
        basis(|s| s * s * s - 2.0 * s * s + s),
        basis(|s| s * s * s - s * s),
    ];
    let mut out = vec![0.0f32; (n - 1) * per + 1];
    let segments = &mut out[..(n - 1) * per];
    // The common step counts get a fixed-size inner loop, unrolled into straight SIMD code.
    match per {
        4 => fill::<4>(segments, p, &h, [a1, b1, a2, b2]),
        8 => fill::<8>(segments, p, &h, [a1, b1, a2, b2]),
        _ => fill::<0>(segments, p, &h, [a1, b1, a2, b2]),
    }
    out[(n - 1) * per] = p[n - 1];
    out
}
/// Writes every segment's `per` frames. `N` is `per` when known at compile time, 0 otherwise.
fn fill<const N: usize>(out: &mut [f32], p: &[f32], h: &[Vec<f32>; 4], [a1, b1, a2, b2]: [f32; 4]) {
    let n = p.len();
    let per = h[0].len();
    let at = |i: usize| p[i.min(n - 1)];
    for (i, segment) in out.chunks_exact_mut(per).enumerate() {
        let (prev, p0, p1, next) = (p[i.saturating_sub(1)], p[i], at(i + 1), at(i + 2));
        let t1 = a1 * (p0 - prev) + b1 * (p1 - p0);
        let t2 = a2 * (p1 - p0) + b2 * (next - p1);
        if N > 0 {
            let segment: &mut [f32; N] = segment.try_into().expect("chunks of N");
            let hs: [&[f32; N]; 4] =
                std::array::from_fn(|j| h[j].as_slice().try_into().expect("N basis values"));
            for k in 0..N {
                segment[k] = hs[0][k] * p0 + hs[1][k] * p1 + hs[2][k] * t1 + hs[3][k] * t2;
            }
        } else {
            for ((((o, h1), h2), h3), h4) in segment
                .iter_mut()
                .zip(&h[0])
                .zip(&h[1])
                .zip(&h[2])
                .zip(&h[3])
            {
                *o = h1 * p0 + h2 * p1 + h3 * t1 + h4 * t2;
            }
        }
    }
}

/// The effect: every channel interpolated; each in-between frame takes the speed byte of the
/// keyframe it leaves.
pub fn apply(params: &Params, mut motion: Motion) -> Result<Motion, String> {
    let steps = usize::try_from(params.int("steps")?).map_err(|_| "steps must be >= 0")?;
    let tcb = Tcb {
        tension: params.float("tension")? as f32,
        continuity: params.float("continuity")? as f32,
        bias: params.float("bias")? as f32,
    };
    let frames = motion.frames();
    if frames < 2 {
        return Ok(motion);
    }
    for channel in &mut motion.channels {
        channel.samples = interpolate(&channel.samples, steps, tcb);
    }
    if let Some(speed) = &mut motion.speed {
        let last = speed[frames - 1];
        let mut expanded: Vec<u8> = speed[..frames - 1]
            .iter()
            .flat_map(|&s| std::iter::repeat_n(s, steps + 1))
            .collect();
        expanded.push(last);
        *speed = expanded;
    }
    if params.bool("keep_duration")? {
        motion.rate_hz *= (steps + 1) as f64;
    }
    Ok(motion)
}

adverb_plugin::export_effect! {
    apply: apply,
    spec: include_str!("../../../effect-specs/kb-interp.toml"),
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLAIN: Tcb = Tcb {
        tension: 0.0,
        continuity: 0.0,
        bias: 0.0,
    };

    #[test]
    fn keeps_keyframes_and_has_the_thesis_length() {
        // Thesis figure 9.5: 5 keyframes, steps 7 -> 33 frames.
        let out = interpolate(&[0.0, 10.0, 5.0, 20.0, 0.0], 7, PLAIN);
        assert_eq!(out.len(), 33);
        // Table 10.1: keyframes stay at indices 0, 4, 8, 12 with steps 3.
        let out = interpolate(&[10.0, 20.0, 15.0, 25.0], 3, PLAIN);
        assert_eq!(out.len(), 13);
        for (i, key) in [(0, 10.0), (4, 20.0), (8, 15.0), (12, 25.0)] {
            assert!((out[i] - key).abs() < 1e-5, "{i}: {}", out[i]);
        }
    }

    #[test]
    fn midpoint_by_hand() {
        // P = [0, 10], ends duplicated: T1 = 0.5*(0) + 0.5*(10) = 5, T2 = 0.5*10 + 0.5*0 = 5.
        // s = 1/2: h1 = 1/2, h2 = 1/2, h3 = 1/8, h4 = -1/8 -> 5 + 5/8 - 5/8 = 5.
        assert_eq!(interpolate(&[0.0, 10.0], 1, PLAIN), vec![0.0, 5.0, 10.0]);
    }
}
