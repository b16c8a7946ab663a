//! `cargo bench --bench vision --features vision`: face detection frames per second on a
//! 640 × 480 clip made from the stills in `../shared/data/faces` (camera.png, astronaut.png,
//! camera.png; letterboxed, MPEG-4 via ffmpeg), on one core and on all, release build.
//! Target: ≥ 15 fps on one core.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use adverb_vision::opencv::core::Mat;
use adverb_vision::opencv::prelude::*;
use adverb_vision::{DetectParams, Detector, Frames, Source};

#[path = "../../../tests/clip.rs"]
mod clip;

fn faces_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/faces")
}

fn fps(frames: &[Mat], seconds: f64, downscale: f64) -> (usize, f64) {
    let params = DetectParams {
        downscale,
        ..DetectParams::default()
    };
    let mut d = Detector::new(None, params).unwrap();
    let t = Instant::now();
    let mut n = 0;
    while t.elapsed() < Duration::from_secs_f64(seconds) {
        for f in frames {
            std::hint::black_box(d.detect(f).unwrap());
            n += 1;
        }
    }
    (n, n as f64 / t.elapsed().as_secs_f64())
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let seconds = if quick { 1.0 } else { 5.0 };
    let dir = tempfile::tempdir().unwrap();
    let frames: Vec<Mat> = Frames::open(&Source::Path(clip::make_clip(&faces_dir(), dir.path())))
        .unwrap()
        .map(|f| f.unwrap().1)
        .collect();
    assert_eq!((frames[0].cols(), frames[0].rows()), (640, 480));
    println!(
        "## Face detection, 640 x 480 clip ({} frames, looped for {seconds} s)\n",
        frames.len()
    );
    println!("| detection | threads | frames | fps | vs the 15 fps target |");
    println!("|---|---:|---:|---:|---:|");
    let all = adverb_vision::opencv::core::get_num_threads().unwrap();
    for (name, downscale, threads) in [
        ("full resolution (detect, who)", 1.0, 1),
        ("full resolution (detect, who)", 1.0, all),
        ("downscale 2 (watch)", 2.0, 1),
        ("downscale 2 (watch)", 2.0, all),
    ] {
        adverb_vision::opencv::core::set_num_threads(threads).unwrap();
        let (n, f) = fps(&frames, seconds, downscale);
        println!("| {name} | {threads} | {n} | {f:.1} | {:.2}x |", f / 15.0);
    }
}
