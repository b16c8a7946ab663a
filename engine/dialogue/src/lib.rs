//! Dialogue: an AIML 1.0.1 interpreter in Rust (the thesis's robot talked through ALICE on
//! PyAIML).
//!
//! [`Bot::load_dir`] reads every `*.aiml` under a folder (sorted path order, later wins);
//! [`Bot::respond`] answers one input in a [`Session`]. [`transcript`] replays an inputs file in
//! the conformance-test format. The bundled personality is `effect-specs/aiml/`.

use std::collections::BTreeMap;

mod aiml;
mod bot;
mod graph;
mod speech;
mod subs;
mod transcript;

/// The bundled personality, compiled in from `effect-specs/aiml/`.
pub mod bundled {
    include!(concat!(env!("OUT_DIR"), "/bundled.rs"));
}

pub use aiml::{AimlWarning, Category, Elem, Node};
pub use bot::{Bot, HISTORY, MAX_DEPTH, Session, UtcTime, aiml_files, parse_properties};
pub use speech::{Backend, Speaker, SpeechError, wav_duration};
pub use transcript::{Comparison, Disagreement, TranscriptError, compare, transcript};

/// The bundled personality: its AIML files, and its bot properties with `overrides` on top.
pub fn bundled_bot(seed: u64, overrides: BTreeMap<String, String>) -> (Bot, Vec<AimlWarning>) {
    let mut properties: BTreeMap<String, String> = BTreeMap::new();
    for (_, text) in crate::bundled::AIML_PROPERTIES {
        properties.extend(parse_properties(text));
    }
    properties.extend(overrides);
    let mut bot = Bot::new(properties, seed);
    let mut warnings = Vec::new();
    for (name, text) in crate::bundled::AIML {
        warnings.extend(bot.add_text(text, &std::path::Path::new("effect-specs/aiml").join(name)));
    }
    (bot, warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_personality_loads_and_talks() {
        let (mut bot, warnings) = bundled_bot(1, BTreeMap::new());
        assert!(warnings.is_empty(), "{warnings:?}");
        assert!(bot.size() > 30);
        let mut s = Session::new("t");
        assert!(
            bot.respond(&mut s, "what is your name")
                .contains(bot.property("name"))
        );
        assert!(!bot.respond(&mut s, "do you like to dance").is_empty());
        assert!(
            !bot.respond(&mut s, "qwertyuiop asdf").is_empty(),
            "the catch-all answers"
        );
    }
}
