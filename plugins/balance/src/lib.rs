//! `balance`: keeps the robot standing. The host fills `model` with the robot's mass model and
//! soles (adverb-balance's list, by the motion's channels), so the plugin knows no robot by
//! name; the plugin times the frames as the motion says, and moves only the joints it may (the
//! `joints` named, else the robot file's [balance] joints) by adverb-balance's least-squares
//! correction, so that the centre of mass and the zero-moment point stay `margin` inside the
//! support polygon. Every other channel leaves exactly as it came.

use adverb_balance::{Goal, decode, keep_balanced};
use adverb_plugin::Motion;

/// The effect.
pub fn apply(params: &BalanceParams, mut motion: Motion) -> Result<Motion, String> {
    if params.model.is_empty() || motion.frames() == 0 {
        return Ok(motion);
    }
    let width = motion.channels.len();
    let (model, defaults, limits) = decode(&params.model, width).map_err(|e| e.to_string())?;
    let allowed: Vec<bool> = if params.joints.trim().is_empty() {
        defaults
    } else {
        let named: Vec<&str> = params.joints.split(',').map(str::trim).collect();
        motion
            .channels
            .iter()
            .map(|c| named.contains(&c.name.as_str()))
            .collect()
    };
    // Where each channel rests before the motion: the robot's home for its joints.
    let mut start: Vec<f64> = motion
        .channels
        .iter()
        .map(|c| f64::from(c.samples[0]).to_radians())
        .collect();
    for l in &model.links {
        if let Some(c) = l.channel {
            start[c] = l.rest;
        }
    }
    let n = motion.frames();
    let mut frames = vec![0.0; n * width];
    for (c, channel) in motion.channels.iter().enumerate() {
        for (k, s) in channel.samples.iter().enumerate() {
            frames[k * width + c] = f64::from(*s).to_radians();
        }
    }
    let given = frames.clone();
    let mut t = 0.0;
    let times: Vec<f64> = (0..n)
        .map(|k| {
            t += motion.frame_s(k);
            t
        })
        .collect();
    keep_balanced(
        &model,
        &mut frames,
        width,
        &times,
        &start,
        Goal {
            allowed: &allowed,
            limits: &limits,
            margin: params.margin,
        },
    );
    for (c, channel) in motion.channels.iter_mut().enumerate() {
        if !allowed[c] {
            continue;
        }
        for (k, s) in channel.samples.iter_mut().enumerate() {
            // A sample the correction left alone leaves exactly as it came.
            let i = k * width + c;
            let v = frames[i].to_degrees() as f32;
            if frames[i] != given[i] && v.is_finite() {
                *s = v;
            }
        }
    }
    Ok(motion)
}

// The typed parameters (`BalanceParams`), `run` and the plugin's exports, from the spec.
adverb_plugin::effect! {
    spec: "../../effect-specs/balance.toml",
    apply: apply,
}
