//! `timewarp`: a true time-domain edit — slow down here, hurry there, same overall length.
//!
//! A piecewise-linear warp maps normalised output time u to normalised input time W(u); output
//! frame i reads the input at W(i/(n−1))·(n−1), linearly interpolated. The identity table
//! changes nothing; W must not run backwards.

use adverb_plugin::{FrameReader, Motion, PiecewiseLinear};

/// The input position (in frames) each output frame reads.
pub fn positions(n: usize, warp: &PiecewiseLinear) -> Vec<f64> {
    let last = n.saturating_sub(1) as f64;
    (0..n)
        .map(|i| {
            if n == 1 {
                0.0
            } else {
                (warp.eval(i as f64 / last) * last).clamp(0.0, last)
            }
        })
        .collect()
}

/// The effect.
pub fn apply(params: &TimewarpParams, mut motion: Motion) -> Result<Motion, String> {
    let warp = &params.table;
    if warp.ys().windows(2).any(|w| w[1] < w[0]) {
        return Err("the warp table runs backwards: its input times must not decrease".into());
    }
    let n = motion.frames();
    FrameReader::new(&positions(n, warp), n).apply(&mut motion);
    Ok(motion)
}

// The typed parameters (`TimewarpParams`), `run` and the plugin's exports, from the spec.
adverb_plugin::effect! {
    spec: "../../effect-specs/timewarp.toml",
    apply: apply,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_and_a_slow_start() {
        let id = PiecewiseLinear::from_flat(&[0.0, 0.0, 1.0, 1.0]).unwrap();
        assert_eq!(positions(5, &id), vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        // First half of the output covers the first quarter of the input.
        let slow = PiecewiseLinear::from_flat(&[0.0, 0.0, 0.5, 0.25, 1.0, 1.0]).unwrap();
        assert_eq!(positions(5, &slow), vec![0.0, 0.5, 1.0, 2.5, 4.0]);
    }
}
