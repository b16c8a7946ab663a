//! The AIML loader on arbitrary text: it must report, never panic, and what it loaded must
//! answer. `cargo fuzz run aiml_load -s none` (from engine/; stable Rust needs `-s none`).
#![no_main]

use std::path::Path;

use adverb_dialogue::{Bot, Session};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut bot = Bot::new(Default::default(), 1);
    let _ = bot.add_text(text, Path::new("fuzz.aiml"));
    let mut session = Session::new("fuzz");
    let _ = bot.respond(&mut session, "hello there. how are you");
});
