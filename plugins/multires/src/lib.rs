//! `multires`: Bruderlin-Williams multiresolution filtering.
//!
//! A channel is split into ⌊log₂ m⌋ frequency bands by repeatedly low-passing it with the 5-tap
//! kernel [1/16, 1/4, 3/8, 1/4, 1/16] expanded by zero insertion (spacing 2^k at level k);
//! each band's gain then exaggerates or damps the motion at that level of detail. Band 0 is
//! the highest frequency. All gains 1 give back the input. Contract: EFFECTS.md.

use adverb_plugin::{Motion, Params};

const KERNEL: [f32; 5] = [1.0 / 16.0, 1.0 / 4.0, 3.0 / 8.0, 1.0 / 4.0, 1.0 / 16.0];

/// What lies beyond the ends of a channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Boundary {
    /// The end samples held.
    Clamp,
    /// Mirrored about the end samples without repeating them (…, p2, p1, p0, p1, p2, …).
    Reflect,
}

impl Boundary {
    fn index(self, q: isize, m: usize) -> usize {
        let last = m as isize - 1;
        match self {
            Boundary::Clamp => q.clamp(0, last) as usize,
            Boundary::Reflect if last == 0 => 0,
            Boundary::Reflect => {
                let period = 2 * last;
                let r = q.rem_euclid(period);
                (if r > last { period - r } else { r }) as usize
            }
        }
    }
}

/// The number of bands of an `m`-frame channel: ⌊log₂ m⌋ (0 for m < 2).
pub fn band_count(m: usize) -> usize {
    if m < 2 { 0 } else { m.ilog2() as usize }
}

/// Extends `g` by `2 * spacing` samples on each side by the boundary rule, into `padded`, so
/// that the level's loop is one uniform multiply-add that vectorises, with no boundary test.
fn pad(g: &[f32], spacing: usize, boundary: Boundary, padded: &mut Vec<f32>) {
    let (m, reach) = (g.len(), 2 * spacing);
    padded.clear();
    match boundary {
        Boundary::Clamp => padded.resize(reach, g[0]),
        Boundary::Reflect => {
            padded.extend((0..reach).map(|k| g[boundary.index(k as isize - reach as isize, m)]))
        }
    }
    padded.extend_from_slice(g);
    match boundary {
        Boundary::Clamp => padded.resize(reach + m + reach, g[m - 1]),
        Boundary::Reflect => {
            padded.extend((0..reach).map(|k| g[boundary.index((m + k) as isize, m)]))
        }
    }
}

/// The five taps of a padded level, each a slice of `m` samples: `[i - 2s, i - s, i, i + s, i + 2s]`.
fn taps(padded: &[f32], spacing: usize, m: usize) -> [&[f32]; 5] {
    std::array::from_fn(|j| &padded[j * spacing..j * spacing + m])
}

/// One low-pass level: the kernel with its taps `spacing` frames apart.
fn smooth(
    g: &[f32],
    spacing: usize,
    boundary: Boundary,
    padded: &mut Vec<f32>,
    out: &mut Vec<f32>,
) {
    pad(g, spacing, boundary, padded);
    let [t0, t1, t2, t3, t4] = taps(padded, spacing, g.len());
    out.clear();
    out.extend((0..g.len()).map(|i| {
        KERNEL[0] * t0[i]
            + KERNEL[1] * t1[i]
            + KERNEL[2] * t2[i]
            + KERNEL[3] * t3[i]
            + KERNEL[4] * t4[i]
    }));
}

/// The band decomposition of a channel: `bands[k] = G_k − G_{k+1}` for k = 0..fb−1 (band 0 is
/// the finest detail), and the residual low-pass `G_fb`. Their sum is the channel.
pub fn decompose(p: &[f32], boundary: Boundary) -> (Vec<Vec<f32>>, Vec<f32>) {
    let fb = band_count(p.len());
    let mut g = p.to_vec();
    let (mut next, mut padded) = (Vec::with_capacity(p.len()), Vec::new());
    let mut bands = Vec::with_capacity(fb);
    for k in 0..fb {
        smooth(&g, 1 << k, boundary, &mut padded, &mut next);
        bands.push(g.iter().zip(&next).map(|(a, b)| a - b).collect());
        std::mem::swap(&mut g, &mut next);
    }
    (bands, g)
}

/// Filters one channel: `G_fb + Σ gains[k]·L_k`, missing gains 1.
///
/// Since the bands telescope (`G_fb + Σ L_k = p`), this equals `p + Σ (gains[k] − 1)·L_k`: only
/// the levels up to the last gain that is not 1 need computing, not all ⌊log₂ m⌋ of them.
pub fn filter(p: &[f32], gains: &[f32], boundary: Boundary) -> Vec<f32> {
    let m = p.len();
    let levels = gains
        .iter()
        .rposition(|&g| g != 1.0)
        .map_or(0, |k| k + 1)
        .min(band_count(m));
    let mut out = p.to_vec();
    let mut g = p.to_vec();
    let (mut next, mut padded) = (vec![0.0f32; m], Vec::new());
    for (k, &gain) in gains.iter().enumerate().take(levels) {
        pad(&g, 1 << k, boundary, &mut padded);
        let [t0, t1, t2, t3, t4] = taps(&padded, 1 << k, m);
        let extra = gain - 1.0;
        // G_{k+1} and the output's band term in one pass; t2 is G_k itself. Blocks of BLOCK
        // frames make a long straight-line loop body: it vectorises, and the sandbox's fuel
        // accounting (charged per loop iteration) costs less per frame.
        let body = m / BLOCK * BLOCK;
        let blocks = out[..body]
            .chunks_exact_mut(BLOCK)
            .zip(next[..body].chunks_exact_mut(BLOCK))
            .zip(
                blocks_of(t0, body)
                    .zip(blocks_of(t1, body))
                    .zip(blocks_of(t2, body))
                    .zip(blocks_of(t3, body))
                    .zip(blocks_of(t4, body)),
            );
        for ((acc, lower), ((((b0, b1), b2), b3), b4)) in blocks {
            let acc: &mut [f32; BLOCK] = acc.try_into().expect("exact");
            let lower: &mut [f32; BLOCK] = lower.try_into().expect("exact");
            level(&[b0, b1, b2, b3, b4], acc, lower, extra);
        }
        for i in body..m {
            let smooth = KERNEL[0] * t0[i]
                + KERNEL[1] * t1[i]
                + KERNEL[2] * t2[i]
                + KERNEL[3] * t3[i]
                + KERNEL[4] * t4[i];
            out[i] += extra * (t2[i] - smooth);
            next[i] = smooth;
        }
        std::mem::swap(&mut g, &mut next);
    }
    out
}

/// The first `body` samples as `BLOCK`-sized arrays (exact chunks: the views cost no checks).
fn blocks_of(t: &[f32], body: usize) -> impl Iterator<Item = &[f32; BLOCK]> {
    t[..body]
        .chunks_exact(BLOCK)
        .map(|c| c.try_into().expect("exact chunks"))
}

/// Frames per block of [`level`].
const BLOCK: usize = 32;

/// One block of one level: `lower = smooth(G_k)`, `acc += extra * (G_k - lower)`.
#[inline(always)]
fn level(t: &[&[f32; BLOCK]; 5], acc: &mut [f32; BLOCK], lower: &mut [f32; BLOCK], extra: f32) {
    for i in 0..BLOCK {
        let smooth = KERNEL[0] * t[0][i]
            + KERNEL[1] * t[1][i]
            + KERNEL[2] * t[2][i]
            + KERNEL[3] * t[3][i]
            + KERNEL[4] * t[4][i];
        acc[i] += extra * (t[2][i] - smooth);
        lower[i] = smooth;
    }
}

/// The effect.
pub fn apply(params: &Params, mut motion: Motion) -> Result<Motion, String> {
    let gains: Vec<f32> = params
        .float_list("gains")?
        .into_iter()
        .map(|g| g as f32)
        .collect();
    let boundary = match params.text("boundary")?.as_str() {
        "clamp" => Boundary::Clamp,
        "reflect" => Boundary::Reflect,
        other => return Err(format!("boundary `{other}` is not clamp or reflect")),
    };
    let m = motion.frames();
    let fb = band_count(m);
    if gains.len() > fb {
        return Err(format!(
            "{} gains given, but a {m}-frame motion has {fb} bands (⌊log₂ {m}⌋)",
            gains.len()
        ));
    }
    for channel in &mut motion.channels {
        channel.samples = filter(&channel.samples, &gains, boundary);
    }
    Ok(motion)
}

adverb_plugin::export_effect! {
    apply: apply,
    spec: include_str!("../../../effect-specs/multires.toml"),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_sum_to_the_input() {
        let p: Vec<f32> = (0..37).map(|i| ((i * 7) % 11) as f32).collect();
        for boundary in [Boundary::Clamp, Boundary::Reflect] {
            let (bands, rest) = decompose(&p, boundary);
            assert_eq!(bands.len(), 5);
            for i in 0..p.len() {
                let sum: f32 = rest[i] + bands.iter().map(|b| b[i]).sum::<f32>();
                assert!((sum - p[i]).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn reflect_mirrors_without_repeating() {
        let idx: Vec<usize> = (-4..8).map(|q| Boundary::Reflect.index(q, 4)).collect();
        assert_eq!(idx, vec![2, 3, 2, 1, 0, 1, 2, 3, 2, 1, 0, 1]);
        assert_eq!(Boundary::Clamp.index(-3, 4), 0);
    }

    #[test]
    fn filter_equals_the_contract_formula() {
        let p: Vec<f32> = (0..50).map(|i| ((i * 13) % 17) as f32).collect();
        let gains = [0.5, 1.0, 2.0];
        for boundary in [Boundary::Clamp, Boundary::Reflect] {
            let (bands, rest) = decompose(&p, boundary);
            let fast = filter(&p, &gains, boundary);
            for i in 0..p.len() {
                let slow: f32 = rest[i]
                    + bands
                        .iter()
                        .enumerate()
                        .map(|(k, b)| gains.get(k).unwrap_or(&1.0) * b[i])
                        .sum::<f32>();
                assert!((fast[i] - slow).abs() < 1e-4, "{i}: {} vs {slow}", fast[i]);
            }
        }
    }

    #[test]
    fn band_counts() {
        assert_eq!([0, 1, 2, 3, 4, 7, 8].map(band_count), [0, 0, 1, 1, 2, 2, 3]);
    }
}
