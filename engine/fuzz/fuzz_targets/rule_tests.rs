//! `cargo +nightly fuzz run rule_tests` (from engine/): see `adverb_fuzz::rule_tests`.
#![no_main]

libfuzzer_sys::fuzz_target!(init: adverb_fuzz::warm_up(), |data: &[u8]| adverb_fuzz::rule_tests(data));
