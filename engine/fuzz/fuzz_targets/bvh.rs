//! `cargo +nightly fuzz run bvh` (from engine/): see `adverb_fuzz::bvh_motion`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::bvh_motion(data));
