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

/// Where output frame k reads: the two input frames around position k·rate and the weight of
/// the second. A position within `SNAP` of a whole frame reads that frame alone (weight 0).
/// Computed once per call and shared by every channel, so the per-sample work is one
/// multiply-add without branches.
fn taps(xs: &[f64], n: usize) -> Vec<(u32, u32, f32)> {
    xs.iter()
        .map(|&x| {
            let nearest = (x + 0.5) as usize; // x >= 0: round half up without libm
            if (x - nearest as f64).abs() <= SNAP {
                return (nearest as u32, nearest as u32, 0.0);
            }
            let i = x as usize;
            (i as u32, (i + 1).min(n - 1) as u32, (x - i as f64) as f32)
        })
        .collect()
}

/// The effect.
pub fn apply(params: &Params, mut motion: Motion) -> Result<Motion, String> {
    let n = motion.frames();
    let xs = positions(n, params.float("rate")?, params.bool("keep_last")?);
    let taps = taps(&xs, n);
    for channel in &mut motion.channels {
        let p = &channel.samples;
        channel.samples = taps
            .iter()
            .map(|&(i0, i1, w)| {
                let (a, b) = (p[i0 as usize], p[i1 as usize]);
                a + w * (b - a)
            })
            .collect();
    }
    if let Some(speed) = &mut motion.speed {
        *speed = xs.iter().map(|&x| speed[(x + SNAP) as usize]).collect();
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
        assert_eq!(
            taps(&[0.25, 1.0 - 1e-12], 2),
            vec![(0, 1, 0.25), (1, 1, 0.0)]
        );
    }
}
