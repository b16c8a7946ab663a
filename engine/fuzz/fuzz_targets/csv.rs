//! `cargo +nightly fuzz run csv` (from engine/): see `adverb_fuzz::csv_motion`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::csv_motion(data));
