//! `cargo +nightly fuzz run spec` (from engine/): see `adverb_fuzz::spec_toml`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::spec_toml(data));
