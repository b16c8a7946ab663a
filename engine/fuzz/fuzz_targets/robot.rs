//! `cargo +nightly fuzz run robot` (from engine/): see `adverb_fuzz::robot_toml`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::robot_toml(data));
