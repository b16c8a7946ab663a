//! `cargo +nightly fuzz run aiml_input` (from engine/): see `adverb_fuzz::aiml_input`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::aiml_input(data));
