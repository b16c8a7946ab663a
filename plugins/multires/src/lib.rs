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

/// One low-pass level: the kernel with its taps `spacing` frames apart.
fn smooth(g: &[f32], spacing: usize, boundary: Boundary, out: &mut Vec<f32>) {
    let m = g.len();
    out.clear();
    out.resize(m, 0.0);
    let reach = 2 * spacing;
    // The interior needs no boundary rule; it is the hot loop and vectorises.
    let (start, end) = (reach.min(m), m.saturating_sub(reach).max(reach.min(m)));
    for i in start..end {
        out[i] = KERNEL[0] * g[i - reach]
            + KERNEL[1] * g[i - spacing]
            + KERNEL[2] * g[i]
            + KERNEL[3] * g[i + spacing]
            + KERNEL[4] * g[i + reach];
    }
    let edge = |i: usize| {
        (0..5)
            .map(|j| {
                KERNEL[j] * g[boundary.index(i as isize + (j as isize - 2) * spacing as isize, m)]
            })
            .sum::<f32>()
    };
    for i in (0..start).chain(end..m) {
        out[i] = edge(i);
    }
}

/// The band decomposition of a channel: `bands[k] = G_k − G_{k+1}` for k = 0..fb−1 (band 0 is
/// the finest detail), and the residual low-pass `G_fb`. Their sum is the channel.
pub fn decompose(p: &[f32], boundary: Boundary) -> (Vec<Vec<f32>>, Vec<f32>) {
    let fb = band_count(p.len());
    let mut g = p.to_vec();
    let mut next = Vec::with_capacity(p.len());
    let mut bands = Vec::with_capacity(fb);
    for k in 0..fb {
        smooth(&g, 1 << k, boundary, &mut next);
        bands.push(g.iter().zip(&next).map(|(a, b)| a - b).collect());
        std::mem::swap(&mut g, &mut next);
    }
    (bands, g)
}

/// Filters one channel: `G_fb + Σ gains[k]·L_k`, missing gains 1.
pub fn filter(p: &[f32], gains: &[f32], boundary: Boundary) -> Vec<f32> {
    let fb = band_count(p.len());
    let mut g = p.to_vec();
    let mut next = Vec::with_capacity(p.len());
    let mut out = vec![0.0f32; p.len()];
    for k in 0..fb {
        smooth(&g, 1 << k, boundary, &mut next);
        let gain = gains.get(k).copied().unwrap_or(1.0);
        for ((o, a), b) in out.iter_mut().zip(&g).zip(&next) {
            *o += gain * (a - b);
        }
        std::mem::swap(&mut g, &mut next);
    }
    for (o, r) in out.iter_mut().zip(&g) {
        *o += r;
    }
    out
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
    if gains.iter().all(|&g| g == 1.0) {
        return Ok(motion);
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
    fn band_counts() {
        assert_eq!([0, 1, 2, 3, 4, 7, 8].map(band_count), [0, 0, 1, 1, 2, 2, 3]);
    }
}
