//! `cargo +nightly fuzz run urdf` (from engine/): see `adverb_fuzz::urdf`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::urdf(data));
