//! `cargo bench --bench vision --features vision`: face detection frames per second on a
//! 640 × 480 clip made from the stills in `tests/fixtures/faces` (camera.png, astronaut.png,
//! camera.png; letterboxed, MPEG-4 via ffmpeg), on one core and on all, release build.
//! Target: ≥ 15 fps on one core. Then recognition time per face (one detected face in, an
//! answer out) for the three methods, with obama and biden enrolled from one photo each: the
//! embedding needs the models (`$ADVERB_FACE_MODELS`, docs/vision.md).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use adverb_vision::opencv::core::Mat;
use adverb_vision::opencv::prelude::*;
use adverb_vision::{
    DetectParams, Detector, Embedder, Embeddings, FaceSpace, Frames, Lbph, Preparer, Source,
};

// The tests' clip maker; the bench uses only the detection clip, not the arrival one.
#[allow(dead_code)]
#[path = "../../../tests/clip.rs"]
mod clip;

fn faces_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/faces")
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
    adverb_vision::opencv::core::set_num_threads(1).unwrap();
    recognition(seconds);
}

/// Mean time of `f` over repeated calls for about `seconds`.
fn per_call(seconds: f64, mut f: impl FnMut()) -> (usize, f64) {
    let t = Instant::now();
    let mut n = 0;
    while n < 3 || t.elapsed() < Duration::from_secs_f64(seconds) {
        f();
        n += 1;
    }
    (n, t.elapsed().as_secs_f64() / n as f64)
}

fn recognition(seconds: f64) {
    let load = |name: &str| {
        Frames::open(&Source::Path(faces_dir().join(name)))
            .unwrap()
            .next()
            .unwrap()
            .unwrap()
            .1
    };
    let mut detector = Detector::new(None, DetectParams::default()).unwrap();
    let mut preparer = Preparer::new(None);
    let mut enrolled = Vec::new();
    let mut descriptors = Vec::new();
    let embedder = Embedder::open(&std::env::temp_dir()).ok();
    for (name, file) in [("obama", "obama.jpg"), ("biden", "biden.jpg")] {
        let image = load(file);
        let face = detector.detect(&image).unwrap()[0];
        enrolled.push((name.to_string(), preparer.prepare(&image, face).unwrap()));
        if let Some(e) = &embedder {
            descriptors.push((name.to_string(), e.describe(&image, face).unwrap()));
        }
    }
    let probe = load("obama2.jpg");
    let face = detector.detect(&probe).unwrap()[0];
    let space = FaceSpace::train(&enrolled, 20).unwrap();
    let lbph = Lbph::train(&enrolled).unwrap();
    println!("\n## Recognition per face (obama2.jpg, its face found; one thread)\n");
    println!("| method | calls | ms per face | vs PCA |");
    println!("|---|---:|---:|---:|");
    let (n, pca) = per_call(seconds, || {
        let crop = preparer.prepare(&probe, face).unwrap();
        std::hint::black_box(space.distances(&crop).unwrap());
    });
    println!(
        "| PCA eigenfaces (crop + project) | {n} | {:.2} | 1.00x |",
        pca * 1e3
    );
    let (n, t) = per_call(seconds, || {
        let crop = preparer.prepare(&probe, face).unwrap();
        std::hint::black_box(lbph.predict(&crop).unwrap());
    });
    println!(
        "| LBPH (crop + histogram) | {n} | {:.2} | {:.2}x |",
        t * 1e3,
        t / pca
    );
    match embedder {
        Some(e) => {
            let people = Embeddings::new(descriptors);
            let (n, t) = per_call(seconds, || {
                std::hint::black_box(people.nearest(&e.describe(&probe, face).unwrap()));
            });
            println!(
                "| dlib embedding (landmarks + ResNet + nearest) | {n} | {:.2} | {:.2}x |",
                t * 1e3,
                t / pca
            );
        }
        None => println!("| dlib embedding | - | models not installed (docs/vision.md) | - |"),
    }
}
