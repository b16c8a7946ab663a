//! `kb-interp`: Kochanek-Bartels (TCB) spline interpolation between keyframes.
//!
//! Inserts `steps` frames between each pair of keyframes along a Hermite curve whose tangents
//! are shaped by tension, continuity and bias (the thesis, section 9.1.1.1; exact contract in
//! docs/effects.md). The frame rate is kept, so the motion lasts `steps + 1` times longer, unless
//! `keep_duration` raises the rate instead.

use adverb_plugin::Motion;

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
    // Reserved, not zero-filled: every sample is written once (on wasm32 a zero fill is a
    // `memory.fill` over the whole output, which a native calloc gets from fresh pages for
    // free). Pushing whole segments also keeps LLVM from vectorising across segments, which
    // needs gathers; a segment's own lanes vectorise with the basis in registers.
    let mut out = Vec::with_capacity((n - 1) * per + 1);
    // The common step counts get a fixed-size segment, unrolled into straight SIMD code.
    match per {
        4 => fill::<4>(&mut out, p, &h, [a1, b1, a2, b2]),
        8 => fill::<8>(&mut out, p, &h, [a1, b1, a2, b2]),
        _ => fill::<0>(&mut out, p, &h, [a1, b1, a2, b2]),
    }
    out.push(p[n - 1]);
    out
}

/// Appends every segment's `per` frames. `N` is `per` when known at compile time, 0 otherwise.
// Not inlined: as a small function of its own the loop needs fewer registers, and Cranelift
// spills less of it to the stack (measured: 16 % faster as WebAssembly, 19 % natively).
#[inline(never)]
fn fill<const N: usize>(
    out: &mut Vec<f32>,
    p: &[f32],
    h: &[Vec<f32>; 4],
    [a1, b1, a2, b2]: [f32; 4],
) {
    let n = p.len();
    let at = |i: usize| p[i.min(n - 1)];
    let basis: Option<[[f32; N]; 4]> = (N > 0)
        .then(|| std::array::from_fn(|j| h[j].as_slice().try_into().expect("N basis values")));
    for i in 0..n - 1 {
        let (prev, p0, p1, next) = (p[i.saturating_sub(1)], p[i], at(i + 1), at(i + 2));
        let t1 = a1 * (p0 - prev) + b1 * (p1 - p0);
        let t2 = a2 * (p1 - p0) + b2 * (next - p1);
        match &basis {
            Some([h0, h1, h2, h3]) => {
                let segment: [f32; N] =
                    std::array::from_fn(|k| h0[k] * p0 + h1[k] * p1 + h2[k] * t1 + h3[k] * t2);
                out.extend_from_slice(&segment);
            }
            None => out.extend(
                h[0].iter()
                    .zip(&h[1])
                    .zip(&h[2])
                    .zip(&h[3])
                    .map(|(((h0, h1), h2), h3)| h0 * p0 + h1 * p1 + h2 * t1 + h3 * t2),
            ),
        }
    }
}

/// The effect: every channel interpolated; each in-between frame takes the speed byte of the
/// keyframe it leaves.
pub fn apply(params: &KbInterpParams, mut motion: Motion) -> Result<Motion, String> {
    let steps = usize::try_from(params.steps).map_err(|_| "steps must be >= 0")?;
    let tcb = Tcb {
        tension: params.tension as f32,
        continuity: params.continuity as f32,
        bias: params.bias as f32,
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
    let per = steps + 1;
    let keep_duration = params.keep_duration;
    if let Some(durations) = &mut motion.durations {
        *durations = spread(durations, per, keep_duration);
    }
    if keep_duration {
        motion.rate_hz *= per as f64;
    }
    Ok(motion)
}

/// The durations of the interpolated frames: the move into keyframe `i + 1` took `d[i + 1]`, and
/// each of the `per` frames that now make that move (the in-betweens and the keyframe) lasts as
/// long, so the motion slows down `per` times as at an even rate; with `keep_duration` they share
/// it. The move into the first keyframe (from wherever the robot is) is not interpolated.
fn spread(d: &[f32], per: usize, keep_duration: bool) -> Vec<f32> {
    let scale = if keep_duration { 1.0 / per as f32 } else { 1.0 };
    let mut out = Vec::with_capacity((d.len() - 1) * per + 1);
    out.push(d[0]);
    for &next in &d[1..] {
        out.extend(std::iter::repeat_n(next * scale, per));
    }
    out
}

// The typed parameters (`KbInterpParams`), `run` and the plugin's exports, from the spec.
adverb_plugin::effect! {
    spec: "../../effect-specs/kb-interp.toml",
    apply: apply,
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
    fn a_slow_keyframe_stays_slow() {
        // Keyframes lasting 0.1, 0.5 and 0.2 s, steps 1: the in-between on the way to the slow
        // keyframe lasts as long as it does.
        assert_eq!(
            spread(&[0.1, 0.5, 0.2], 2, false),
            [0.1, 0.5, 0.5, 0.2, 0.2]
        );
        assert_eq!(spread(&[0.2, 0.6], 2, true), [0.2, 0.3, 0.3]);
    }

    #[test]
    fn midpoint_by_hand() {
        // P = [0, 10], ends duplicated: T1 = 0.5*(0) + 0.5*(10) = 5, T2 = 0.5*10 + 0.5*0 = 5.
        // s = 1/2: h1 = 1/2, h2 = 1/2, h3 = 1/8, h4 = -1/8 -> 5 + 5/8 - 5/8 = 5.
        assert_eq!(interpolate(&[0.0, 10.0], 1, PLAIN), vec![0.0, 5.0, 10.0]);
    }

    /// Six keyframes, so that every segment but the ends has distinct neighbours on both sides:
    /// a tangent taking the wrong neighbour (`i + 3`, `i - 2`, or the ends not duplicated)
    /// changes a midpoint. By hand at s = 1/2 (h1 = h2 = 1/2, h3 = 1/8, h4 = -1/8):
    /// mid = (p0 + p1)/2 + (T1 - T2)/8 with T1 = a1 (p0 - prev) + b1 (p1 - p0) and
    /// T2 = a2 (p1 - p0) + b2 (next - p1).
    #[test]
    fn midpoints_of_six_keyframes_by_hand() {
        let keys = [0.0, 10.0, 5.0, 20.0, 0.0, 8.0];
        // Plain (all weights 1/2): mid = (p0 + p1)/2 + ((p1 - prev) - (next - p0))/16.
        // 0→10: 5 + (10 - 5)/16; 10→5: 7.5 + (5 - 10)/16; 5→20: 12.5 + (10 + 5)/16;
        // 20→0: 10 + (-5 + 12)/16; 0→8 (next is 8 again): 4 + (-12 - 8)/16.
        let plain = [5.3125, 7.1875, 13.4375, 10.4375, 2.75];
        // Bias 1/2: a1 = a2 = 3/4, b1 = b2 = 1/4. 0→10: T1 = 0 + 2.5, T2 = 7.5 - 1.25,
        // mid = 5 - 3.75/8; the others likewise.
        let biased = [4.53125, 8.28125, 11.71875, 12.40625, 1.625];
        let bias = Tcb { bias: 0.5, ..PLAIN };
        // Steps 1, 3 and 7 (the generic loop and both fixed-size ones): the midpoint of segment
        // i is at i·(steps + 1) + (steps + 1)/2.
        for steps in [1, 3, 7] {
            for (tcb, want) in [(PLAIN, plain), (bias, biased)] {
                let out = interpolate(&keys, steps, tcb);
                let per = steps + 1;
                for (i, mid) in want.iter().enumerate() {
                    let got = out[i * per + per / 2];
                    assert!(
                        (got - mid).abs() < 1e-5,
                        "steps {steps}, segment {i}: {got}"
                    );
                    assert_eq!(out[i * per], keys[i], "steps {steps}: keyframe {i} kept");
                }
            }
        }
    }
}
