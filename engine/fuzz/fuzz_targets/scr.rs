//! `cargo +nightly fuzz run scr` (from engine/): see `adverb_fuzz::scr_motion`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::scr_motion(data));
