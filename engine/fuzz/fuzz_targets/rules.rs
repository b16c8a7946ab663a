//! `cargo +nightly fuzz run rules` (from engine/): see `adverb_fuzz::rules_toml`.
#![no_main]

libfuzzer_sys::fuzz_target!(init: adverb_fuzz::warm_up(), |data: &[u8]| adverb_fuzz::rules_toml(data));
