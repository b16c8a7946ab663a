//! `cargo +nightly fuzz run h2h` (from engine/): see `adverb_fuzz::h2h_motion`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::h2h_motion(data));
