//! `resample`: change a motion's speed by reading it at a new spacing.
//!
//! Output frame k is the channel at position k·rate (k = 0, 1, … while k·rate ≤ n−1), linearly
//! interpolated; an integer rate takes every rate-th frame (thesis figure 9.6). `keep_last`
//! appends the final pose when the spacing skips it.

use adverb_plugin::{Motion, Params};

/// Positions closer than this to a whole frame count as that frame, so that decimal rates
/// (0.3 x 10 = 3.0000000000000004) land where a person expects.
const SNAP: f64 = 1e-9;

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
        .map(|x| x.min(end))
        .collect();
    if keep_last && xs.last().is_some_and(|&x| x < end - SNAP) {
        xs.push(end);
    }
    xs
}

/// The sample at fractional position `x >= 0` (linear interpolation). Truncation stands in for
/// `floor` (x is never negative), which natively is a libm call on baseline x86-64.
fn sample_at(p: &[f32], x: f64) -> f32 {
    let i = x as usize;
    let frac = x - i as f64;
    if frac <= SNAP {
        return p[i];
    }
    if frac >= 1.0 - SNAP {
        return p[i + 1];
    }
    p[i] + frac as f32 * (p[i + 1] - p[i])
}

/// The effect.
pub fn apply(params: &Params, mut motion: Motion) -> Result<Motion, String> {
    let xs = positions(
        motion.frames(),
        params.float("rate")?,
        params.bool("keep_last")?,
    );
    for channel in &mut motion.channels {
        channel.samples = xs.iter().map(|&x| sample_at(&channel.samples, x)).collect();
    }
    if let Some(speed) = &mut motion.speed {
        *speed = xs
            .iter()
            .map(|&x| speed[(x + SNAP).floor() as usize])
            .collect();
    }
    Ok(motion)
}

adverb_plugin::export_effect! {
    apply: apply,
    spec: include_str!("../../../effect-specs/resample.toml"),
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
        assert_eq!(sample_at(&[0.0, 10.0], 0.25), 2.5);
    }
}
