//! `cargo +nightly fuzz run chain` (from engine/): see `adverb_fuzz::chain_toml`.
#![no_main]

libfuzzer_sys::fuzz_target!(init: adverb_fuzz::warm_up(), |data: &[u8]| adverb_fuzz::chain_toml(data));
