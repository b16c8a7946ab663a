//! `resample`: change a motion's speed by reading it at a new spacing.
//!
//! Output frame k is the channel at position k·rate (k = 0, 1, … while k·rate ≤ n−1), linearly
//! interpolated; an integer rate takes every rate-th frame (thesis figure 9.6). `keep_last`
//! appends the final pose when the spacing skips it.

use adverb_plugin::frames::SNAP;
use adverb_plugin::{FrameReader, Motion};

/// The input positions read: `k·rate` for every k with `k·rate <= n-1`, plus `n-1` when
/// `keep_last` and it was skipped.
pub fn positions(n: usize, rate: f64, keep_last: bool) -> Vec<f64> {
    if n == 0 {
        return Vec::new();
    }
    let end = (n - 1) as f64;
    let mut xs: Vec<f64> = (0..)
        .map(|k| k as f64 * rate)
        .take_while(|&x| x <= end + SNAP)
        // A compare, not `f64::min`: on wasm32 that is a libm call (IEEE minNum semantics).
        .map(|x| if x > end { end } else { x })
        .collect();
    if keep_last && xs.last().is_some_and(|&x| x < end - SNAP) {
        xs.push(end);
    }
    xs
}

/// The effect.
pub fn apply(params: &ResampleParams, mut motion: Motion) -> Result<Motion, String> {
    let n = motion.frames();
    let xs = positions(n, params.rate, params.keep_last);
    FrameReader::new(&xs, n).apply(&mut motion);
    Ok(motion)
}

// The typed parameters (`ResampleParams`), `run` and the plugin's exports, from the spec.
adverb_plugin::effect! {
    spec: "../../effect-specs/resample.toml",
    apply: apply,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_figure_9_6() {
        let xs = positions(33, 3.0, false);
        assert_eq!(xs, (0..=10).map(|k| (3 * k) as f64).collect::<Vec<_>>());
        assert_eq!(positions(33, 3.0, true).last(), Some(&32.0));
    }

    #[test]
    fn decimal_rates_reach_the_end() {
        assert_eq!(positions(4, 0.3, false).len(), 11);
    }
}
