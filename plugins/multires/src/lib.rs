//! `multires`: Bruderlin-Williams multiresolution filtering.
//!
//! A channel is split into ⌊log₂ m⌋ frequency bands by repeatedly low-passing it with the 5-tap
//! kernel [1/16, 1/4, 3/8, 1/4, 1/16] expanded by zero insertion (spacing 2^k at level k);
//! each band's gain then exaggerates or damps the motion at that level of detail. Band 0 is
//! the highest frequency. All gains 1 give back the input. Contract: docs/effects.md.

use adverb_plugin::Motion;

/// The kernel [1/16, 1/4, 3/8, 1/4, 1/16] on its five taps, term by term in the order docs/effects.md
/// and the NumPy reference write it. (Adding the symmetric taps first would save two multiplies:
/// measured 6 % faster natively, 3 % as WebAssembly.)
#[inline(always)]
fn kernel(t0: f32, t1: f32, t2: f32, t3: f32, t4: f32) -> f32 {
    (1.0 / 16.0) * t0 + (1.0 / 4.0) * t1 + (3.0 / 8.0) * t2 + (1.0 / 4.0) * t3 + (1.0 / 16.0) * t4
}

// `Boundary` (what lies beyond the ends of a channel: `Clamp` holds the end samples, `Reflect`
// mirrors about them without repeating them: …, p2, p1, p0, p1, p2, …) is generated from the
// spec's `boundary` values by `effect!` below.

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
    out.extend((0..g.len()).map(|i| kernel(t0[i], t1[i], t2[i], t3[i], t4[i])));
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
        // The spacing as a constant where it is small, so the five taps of a block are constant
        // offsets from the block's address: the loop carries three pointers, not seven (which
        // Cranelift, short of registers, spilled: WebAssembly 1.5x -> 1.4x native).
        let pass = match k {
            0 => level::<1>,
            1 => level::<2>,
            2 => level::<4>,
            3 => level::<8>,
            4 => level::<16>,
            5 => level::<32>,
            6 => level::<64>,
            7 => level::<128>,
            _ => level_any,
        };
        pass(&padded, 1 << k, &mut out, &mut next, gain - 1.0);
        std::mem::swap(&mut g, &mut next);
    }
    out
}

/// Frames per block of [`level_with`].
const BLOCK: usize = 32;

/// One level at spacing `S`: see [`level_with`].
fn level<const S: usize>(padded: &[f32], _: usize, acc: &mut [f32], lower: &mut [f32], extra: f32) {
    level_with(padded, S, acc, lower, extra);
}

/// One level at any spacing: see [`level_with`].
fn level_any(padded: &[f32], spacing: usize, acc: &mut [f32], lower: &mut [f32], extra: f32) {
    level_with(padded, spacing, acc, lower, extra);
}

/// One level: `lower = smooth(G_k)` and `acc += extra * (G_k - lower)`, where `padded` is G_k
/// padded by `2 * spacing` on each side (so its middle tap is G_k itself).
#[inline(always)]
fn level_with(padded: &[f32], spacing: usize, acc: &mut [f32], lower: &mut [f32], extra: f32) {
    let m = acc.len();
    let reach = 4 * spacing;
    assert!(padded.len() == m + reach && lower.len() == m);
    // Blocks of BLOCK frames make a long straight-line loop body: it vectorises, and the
    // sandbox's fuel accounting (charged per loop iteration) costs less per frame.
    let body = m / BLOCK * BLOCK;
    let blocks = acc[..body]
        .chunks_exact_mut(BLOCK)
        .zip(lower[..body].chunks_exact_mut(BLOCK));
    for (b, (acc, lower)) in blocks.enumerate() {
        // One bounds check per block: the window holds every tap of the block's frames.
        let window = &padded[b * BLOCK..b * BLOCK + BLOCK + reach];
        let taps: [&[f32; BLOCK]; 5] = std::array::from_fn(|j| {
            window[j * spacing..j * spacing + BLOCK]
                .try_into()
                .expect("inside the window")
        });
        let acc: &mut [f32; BLOCK] = acc.try_into().expect("exact chunks");
        let lower: &mut [f32; BLOCK] = lower.try_into().expect("exact chunks");
        for i in 0..BLOCK {
            let [t0, t1, t2, t3, t4] = taps.map(|t| t[i]);
            let smooth = kernel(t0, t1, t2, t3, t4);
            acc[i] += extra * (t2 - smooth);
            lower[i] = smooth;
        }
    }
    let [t0, t1, t2, t3, t4] = taps(padded, spacing, m);
    for i in body..m {
        let smooth = kernel(t0[i], t1[i], t2[i], t3[i], t4[i]);
        acc[i] += extra * (t2[i] - smooth);
        lower[i] = smooth;
    }
}

/// The effect.
pub fn apply(params: &MultiresParams, mut motion: Motion) -> Result<Motion, String> {
    let gains: Vec<f32> = params.gains.iter().map(|&g| g as f32).collect();
    let boundary = params.boundary;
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

// The typed parameters (`MultiresParams`), `run` and the plugin's exports, from the spec.
adverb_plugin::effect! {
    spec: "../../effect-specs/multires.toml",
    apply: apply,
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
    fn every_spacing_equals_the_decomposition() {
        // 1000 frames: 9 bands, so levels 0..=7 take the constant-spacing passes and level 8
        // the general one; 1000 is not a multiple of BLOCK, so every pass has a tail.
        let p: Vec<f32> = (0..1000).map(|i| ((i * 37) % 101) as f32 - 50.0).collect();
        let gains = [0.5, 1.5, 0.8, 1.2, 1.4, 0.7, 1.3, 0.9, 1.6];
        assert_eq!(band_count(p.len()), gains.len());
        for boundary in [Boundary::Clamp, Boundary::Reflect] {
            let (bands, rest) = decompose(&p, boundary);
            let fast = filter(&p, &gains, boundary);
            for i in 0..p.len() {
                let slow = rest[i] + bands.iter().zip(&gains).map(|(b, g)| g * b[i]).sum::<f32>();
                assert!((fast[i] - slow).abs() < 1e-3, "{i}: {} vs {slow}", fast[i]);
            }
        }
    }

    #[test]
    fn band_counts() {
        assert_eq!([0, 1, 2, 3, 4, 7, 8].map(band_count), [0, 0, 1, 1, 2, 2, 3]);
    }
}
