//! `waveshape`: shaping a joint's signal through a piecewise-linear function.
//!
//! - `transfer` (Bruderlin-Williams): each sample, normalised to the channel's range, goes
//!   through the table — caps, exaggerates or compresses the range of motion.
//! - `add` (the thesis's superposition): the table, read over normalised time, is added
//!   (scaled by the half-range) — envelopes and undulations at the start, middle or end.
//! - `gain`: the table over time scales the excursion from the mean — a time-varying range.
//!
//! `mix` blends the shaped signal with the original. Presets (`sine`, `bell`) expand to
//! tables. Contract: docs/effects.md.

use adverb_plugin::{Motion, PiecewiseLinear};

/// How many points a preset's table has.
const PRESET_POINTS: usize = 65;

// `Mode` (how the table is applied: `Transfer` over the normalised value, `Add` over normalised
// time, added, `Gain` over normalised time, scaling the excursion from the mean) and `Preset`
// are generated from the spec by `effect!` below.

/// Shapes one channel; `mix` 1 gives the shaped signal, 0 the input.
pub fn shape(p: &[f32], mode: Mode, f: &PiecewiseLinear, mix: f64) -> Vec<f32> {
    let n = p.len();
    if n == 0 {
        return Vec::new();
    }
    let (lo, hi) = adverb_plugin::extent(p);
    let (lo, hi) = (f64::from(lo), f64::from(hi));
    let (mid, half) = ((lo + hi) / 2.0, (hi - lo) / 2.0);
    let blend = |s: f64, shaped: f64| (s + mix * (shaped - s)) as f32;
    match mode {
        Mode::Transfer if half == 0.0 => p.to_vec(),
        Mode::Transfer => {
            let per_half = 1.0 / half;
            p.iter()
                .map(|&s| {
                    let s = f64::from(s);
                    blend(s, mid + half * f.eval((s - mid) * per_half))
                })
                .collect()
        }
        Mode::Add => {
            let over_time = f.eval_over_unit(n);
            p.iter()
                .zip(over_time)
                .map(|(&s, y)| blend(s.into(), f64::from(s) + half * y))
                .collect()
        }
        Mode::Gain => {
            let mean = p.iter().map(|&s| f64::from(s)).sum::<f64>() / n as f64;
            let over_time = f.eval_over_unit(n);
            p.iter()
                .zip(over_time)
                .map(|(&s, y)| blend(s.into(), mean + (f64::from(s) - mean) * (1.0 + y)))
                .collect()
        }
    }
}

/// A preset's table over normalised time [0, 1].
pub fn preset(
    params: &WaveshapeParams,
    duration_s: f64,
) -> Result<Option<PiecewiseLinear>, String> {
    let amplitude = params.amplitude;
    let curve: Box<dyn Fn(f64) -> f64> = match params.preset {
        Preset::None => return Ok(None),
        Preset::Sine => {
            // Per second of the motion, first frame to last, when asked; else over the motion.
            let cycles = if params.cycles_per_second > 0.0 {
                params.cycles_per_second * duration_s
            } else {
                params.cycles
            };
            Box::new(move |x| amplitude * (std::f64::consts::TAU * cycles * x).sin())
        }
        Preset::Bell => {
            let (center, width) = (params.center, params.width);
            Box::new(move |x| amplitude * (-0.5 * ((x - center) / width).powi(2)).exp())
        }
    };
    let flat: Vec<f64> = (0..PRESET_POINTS)
        .flat_map(|i| {
            let x = i as f64 / (PRESET_POINTS - 1) as f64;
            [x, curve(x)]
        })
        .collect();
    PiecewiseLinear::from_flat(&flat).map(Some)
}

/// The effect.
pub fn apply(params: &WaveshapeParams, mut motion: Motion) -> Result<Motion, String> {
    let mode = params.mode;
    let table = match preset(params, motion.duration_s())? {
        Some(table) => table,
        None => params.table.clone(),
    };
    let mix = params.mix;
    let picked = motion.pick(&params.channels)?;
    for (channel, _) in motion.channels.iter_mut().zip(picked).filter(|(_, p)| *p) {
        channel.samples = shape(&channel.samples, mode, &table, mix);
    }
    Ok(motion)
}

// The typed parameters (`WaveshapeParams`), `run` and the plugin's exports, from the spec.
adverb_plugin::effect! {
    spec: "../../effect-specs/waveshape.toml",
    apply: apply,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn identity() -> PiecewiseLinear {
        PiecewiseLinear::from_flat(&[-1.0, -1.0, 1.0, 1.0]).unwrap()
    }

    #[test]
    fn identity_transfer_changes_nothing() {
        let p = [10.0, 30.0, 20.0, 50.0];
        assert_eq!(shape(&p, Mode::Transfer, &identity(), 1.0), p.to_vec());
    }

    #[test]
    fn a_flat_table_caps_the_range() {
        // lo 0, hi 100: mid 50, half 50. Table flat beyond ±0.6 -> values capped to 20..80.
        let cap = PiecewiseLinear::from_flat(&[-0.6, -0.6, 0.6, 0.6]).unwrap();
        assert_eq!(
            shape(&[0.0, 50.0, 100.0, 60.0], Mode::Transfer, &cap, 1.0),
            vec![20.0, 50.0, 80.0, 60.0]
        );
        assert_eq!(
            shape(&[0.0, 100.0], Mode::Transfer, &cap, 0.5),
            vec![10.0, 90.0]
        );
    }

    #[test]
    fn add_and_gain_work_over_time() {
        // half = 5; the table ramps 0 -> 1 over time: add 0, 2.5, 5.
        let ramp = PiecewiseLinear::from_flat(&[0.0, 0.0, 1.0, 1.0]).unwrap();
        assert_eq!(
            shape(&[0.0, 10.0, 0.0], Mode::Add, &ramp, 1.0),
            vec![0.0, 12.5, 5.0]
        );
        // mean 10/3; gain 1 + tau.
        let g = shape(&[0.0, 10.0, 0.0], Mode::Gain, &ramp, 1.0);
        assert!((g[1] - (10.0 / 3.0 + (20.0 / 3.0) * 1.5) as f32).abs() < 1e-5);
    }

    #[test]
    fn channels_limit_the_shaping_and_an_unknown_one_is_named() {
        use adverb_plugin::Channel;
        let params = WaveshapeParams {
            mode: Mode::Add,
            table: PiecewiseLinear::from_flat(&[0.0, 1.0, 1.0, 1.0]).unwrap(),
            mix: 1.0,
            preset: Preset::None,
            amplitude: 0.5,
            cycles: 2.0,
            cycles_per_second: 0.0,
            channels: "b".into(),
            center: 0.5,
            width: 0.15,
        };
        let m = Motion::new(
            20.0,
            vec![
                Channel::new("a", vec![0.0, 10.0]),
                Channel::new("b", vec![0.0, 10.0]),
            ],
        );
        let out = apply(&params, m.clone()).unwrap();
        // half = 5: the table adds 1 x 5 to b only.
        assert_eq!(out.channels[0].samples, [0.0, 10.0]);
        assert_eq!(out.channels[1].samples, [5.0, 15.0]);
        let tail = WaveshapeParams {
            channels: "b, tail".into(),
            ..params
        };
        assert_eq!(
            apply(&tail, m.clone()),
            Err("no channel `tail` in the motion (it has: a, b)".into())
        );
        let near = WaveshapeParams {
            channels: "bb".into(),
            ..tail
        };
        let e = apply(&near, m).unwrap_err();
        assert!(e.ends_with("did you mean `b`?"), "{e}");
    }
}
