//! `cargo +nightly fuzz run aiml_load` (from engine/): see `adverb_fuzz::aiml_load`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::aiml_load(data));
