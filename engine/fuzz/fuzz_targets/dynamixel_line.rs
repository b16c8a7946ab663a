//! `cargo +nightly fuzz run dynamixel_line` (from engine/): see `adverb_fuzz::dynamixel_line`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| adverb_fuzz::dynamixel_line(data));
