//! `cargo +nightly fuzz run rules_turns` (from engine/): see `adverb_fuzz::rules_turns`.
#![no_main]

libfuzzer_sys::fuzz_target!(init: adverb_fuzz::warm_up(), |data: &[u8]| adverb_fuzz::rules_turns(data));
