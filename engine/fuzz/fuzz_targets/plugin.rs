//! `cargo +nightly fuzz run plugin` (from engine/): see `adverb_fuzz::plugin_wasm`.
#![no_main]

libfuzzer_sys::fuzz_target!(init: adverb_fuzz::warm_up(), |data: &[u8]| adverb_fuzz::plugin_wasm(data));
