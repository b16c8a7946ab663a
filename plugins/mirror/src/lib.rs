//! `mirror`: left ↔ right. The host fills `map` from the robot profile's mirror pairs (and
//! first gives the motion each channel's missing partner, at home); the plugin reads, for each
//! channel, which channel it takes its motion from and how the angle maps (`a + b · x`), and
//! applies it to the channels the `side` asks for, all from the input (a swap reads both sides
//! before either is written).

use adverb_plugin::Motion;

/// The effect.
pub fn apply(params: &MirrorParams, mut motion: Motion) -> Result<Motion, String> {
    let map = &params.map;
    if map.is_empty() {
        return Ok(motion);
    }
    let n = motion.channels.len();
    if map.len() != 4 * n {
        return Err(format!(
            "`map` has {} numbers for {n} channels (four per channel, which the host fills from \
             the robot profile: leave it empty)",
            map.len()
        ));
    }
    let input: Vec<Vec<f32>> = motion.channels.iter().map(|c| c.samples.clone()).collect();
    for (i, channel) in motion.channels.iter_mut().enumerate() {
        let [from, a, b, side] = [map[4 * i], map[4 * i + 1], map[4 * i + 2], map[4 * i + 3]];
        let wanted = match params.side {
            Side::Swap => true,
            Side::LeftToRight => side > 0.5,
            Side::RightToLeft => side < -0.5,
        };
        if !wanted || from < 0.0 {
            continue;
        }
        let from = from as usize;
        let Some(source) = input.get(from) else {
            return Err(format!("`map` names channel {from} of {n}"));
        };
        for (out, x) in channel.samples.iter_mut().zip(source) {
            *out = (a + b * f64::from(*x)) as f32;
        }
    }
    Ok(motion)
}

// The typed parameters (`MirrorParams`, `Side`), `run` and the plugin's exports, from the
// spec.
adverb_plugin::effect! {
    spec: "../../effect-specs/mirror.toml",
    apply: apply,
}
