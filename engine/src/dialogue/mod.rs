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

pub use aiml::{AimlWarning, Category, Elem, Node};
pub use bot::{Bot, HISTORY, MAX_DEPTH, Session, aiml_files, parse_properties};
pub use speech::{Backend, Speaker, SpeechError, wav_duration};

/// Replays `inputs` through `bot` as a transcript: each input line sent as is and printed as
/// `> input`, then `< response` (a bare `<` for an empty response; newlines as `\n`). Lines
/// starting with `#` are copied and not sent (`#@session NAME` also starts a fresh
/// conversation); blank lines are kept.
pub fn transcript(bot: &mut Bot, inputs: &str) -> String {
    let mut out = String::new();
    let mut session = Session::new("default");
    for line in inputs.lines() {
        if line.starts_with('#') {
            if let Some(name) = line.strip_prefix("#@session") {
                session = Session::new(name.trim());
            }
            out.push_str(line);
            out.push('\n');
            continue;
        }
        if line.trim().is_empty() {
            out.push('\n');
            continue;
        }
        let reply = bot.respond(&mut session, line).replace('\n', "\\n");
        out.push_str(&format!("> {line}\n"));
        if reply.is_empty() {
            out.push_str("<\n");
        } else {
            out.push_str(&format!("< {reply}\n"));
        }
    }
    out
}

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
    fn transcript_format() {
        let mut bot = Bot::new(Default::default(), 1);
        bot.add_text(
            "<aiml><category><pattern>HI</pattern><template>Hello!<br/>Again.</template></category></aiml>",
            std::path::Path::new("t.aiml"),
        );
        let t = transcript(
            &mut bot,
            "# a comment\nhi\n\nnothing matches\n#@session two\n#@nocompare\nhi\n",
        );
        assert_eq!(
            t,
            "# a comment\n> hi\n< Hello!\\nAgain.\n\n> nothing matches\n<\n#@session two\n#@nocompare\n> hi\n< Hello!\\nAgain.\n"
        );
    }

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
