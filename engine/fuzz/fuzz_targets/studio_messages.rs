//! `cargo +nightly fuzz run studio_messages` (from engine/): see `adverb_fuzz::studio_messages`.
#![no_main]

libfuzzer_sys::fuzz_target!(init: adverb_fuzz::warm_up(), |data: &[u8]| adverb_fuzz::studio_messages(data));
