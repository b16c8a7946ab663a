//! `posture`: posture superposition — a constant offset per joint, added to every frame.
//!
//! The physical state (tired: slouch; energetic: upright) shows in every motion. The host turns
//! a posture name (`posture = "tired"`) into `offsets` (posture angle − home angle per joint);
//! the plugin adds `weight · offset` to each channel.

use adverb_plugin::Motion;

/// The effect.
pub fn apply(params: &PostureParams, mut motion: Motion) -> Result<Motion, String> {
    let (offsets, weight) = (&params.offsets, params.weight);
    if offsets.is_empty() {
        return Ok(motion);
    }
    if offsets.len() != motion.channels.len() {
        return Err(format!(
            "{} offsets given for {} channels (one per channel, in order)",
            offsets.len(),
            motion.channels.len()
        ));
    }
    for (channel, offset) in motion.channels.iter_mut().zip(offsets) {
        let add = (weight * offset) as f32;
        channel.samples.iter_mut().for_each(|s| *s += add);
    }
    Ok(motion)
}

// The typed parameters (`PostureParams`), `run` and the plugin's exports, from the spec.
adverb_plugin::effect! {
    spec: "../../effect-specs/posture.toml",
    apply: apply,
}
