//! `cargo +nightly fuzz run rcb1_reply` (from engine/): see `adverb_fuzz::rcb1_reply`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::rcb1_reply(data));
