//! `passthrough`: the template effect. It returns the motion it is given, unchanged.
//!
//! Copy this crate to write a new effect; every line below says why it is there.
//! The full walk-through (spec, golden cases, test command) is `docs/plugins.md`.

// `Motion` is the engine's own motion type: named channels of joint angles in degrees, one
// sample per frame (and, for keyframe motions, each frame's duration).
use adverb_plugin::Motion;

// Reads the spec when the plugin compiles and generates, from its `[[param]]` tables:
// `PassthroughParams`, one typed field per parameter (a spec `amount` of type float becomes
// `params.amount: f64`; a misspelt field does not compile); `run`, the effect on the host's
// untyped parameters, which native tests and benchmarks call; and the WebAssembly exports
// (`describe` and `apply` of the `adverb:effect@0.2.0` world) when built for wasm32. The spec
// text is stamped into the plugin, so the host can tell when the plugin was built against a
// different spec than the one it loads. The path is from this crate's Cargo.toml.
adverb_plugin::effect! {
    spec: "../../effect-specs/passthrough.toml",
    apply: apply,
}

/// The effect. The host calls it once per chain stage with the *whole* motion (all channels,
/// all frames), so it may look ahead and behind in time freely.
///
/// Rules the host enforces on what you return (a broken rule is reported with your plugin's name
/// and the stage is skipped):
/// - the same channel names in the same order (you may change the number of frames);
/// - every channel the same length, and `speed` and `durations` (if `Some`) that length too;
/// - the same `rate_hz`, unless your spec says `changes_rate = true`;
/// - finite samples only (no NaN or infinity).
///
/// Return `Err(message)` for a problem the user can fix; the message is shown with your plugin's
/// name, so say what is wrong in their terms ("3 gains given but the motion has 2 bands").
pub fn apply(_params: &PassthroughParams, motion: Motion) -> Result<Motion, String> {
    // A real effect reads its parameters here, e.g. `let gain = params.gain as f32;`, and
    // transforms `motion.channels[i].samples`.
    Ok(motion)
}

#[cfg(test)]
mod tests {
    use super::*;
    use adverb_plugin::Channel;

    // Unit tests run natively with `cargo test -p passthrough`; golden cases under
    // `tests/golden/passthrough/` check the built plugin through the engine.
    #[test]
    fn returns_the_input() {
        let motion = Motion::new(20.0, vec![Channel::new("neck", vec![90.0, 95.0, 100.0])]);
        assert_eq!(apply(&PassthroughParams {}, motion.clone()), Ok(motion));
    }
}
