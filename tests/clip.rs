//! A 640 × 480 test clip from the stills in `tests/fixtures/faces`: 10 frames of camera.png (no
//! face), 10 of astronaut.png, 10 of camera.png, as a PNG sequence (`seq/%03d.png`) and an
//! MPEG-4 video (`clip.avi`, letterboxed by ffmpeg). Shared by the vision tests and benchmark.

use std::path::{Path, PathBuf};
use std::process::Command;

use adverb_vision::{Frames, Source};

/// Writes the clip into `dir`; returns the video's path.
pub fn make_clip(faces: &Path, dir: &Path) -> PathBuf {
    let seq = dir.join("seq");
    std::fs::create_dir_all(&seq).unwrap();
    let load = |name: &str| {
        let source = Source::Path(faces.join(name));
        Frames::open(&source).unwrap().next().unwrap().unwrap().1
    };
    // Every frame as 3-channel BGR: a sequence reader keeps the first frame's pixel format.
    let (empty, face) = (load("camera.png"), load("astronaut.png"));
    write_frames(&seq, |i| if (10..20).contains(&i) { &face } else { &empty });
    let clip = dir.join("clip.avi");
    let status = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-framerate", "10", "-i"])
        .arg(seq.join("%03d.png"))
        .args([
            "-vf",
            "scale=480:480,pad=640:480:80:0",
            "-c:v",
            "mpeg4",
            "-q:v",
            "2",
        ])
        .arg(&clip)
        .status()
        .expect("ffmpeg (Debian package ffmpeg) makes the test clip");
    assert!(status.success());
    clip
}

/// A 640 × 480 PNG sequence (`named/%03d.png`) of 10 frames of camera.png (no face), then 20 of
/// `photo` letterboxed into the frame: someone arriving, for the recognition tests. Returns its
/// pattern.
pub fn make_arrival(faces: &Path, photo: &Path, dir: &Path) -> PathBuf {
    use adverb_vision::opencv::core::{self, Mat, Size};
    use adverb_vision::opencv::imgproc;
    use adverb_vision::opencv::prelude::*;
    let seq = dir.join("named");
    std::fs::create_dir_all(&seq).unwrap();
    let fit = |path: &Path| -> Mat {
        let image = Frames::open(&Source::Path(path.to_path_buf()))
            .unwrap()
            .next()
            .unwrap()
            .unwrap()
            .1;
        let scale = (640.0 / image.cols() as f64).min(480.0 / image.rows() as f64);
        let (w, h) = (
            (image.cols() as f64 * scale) as i32,
            (image.rows() as f64 * scale) as i32,
        );
        let mut small = Mat::default();
        imgproc::resize(
            &image,
            &mut small,
            Size::new(w, h),
            0.0,
            0.0,
            imgproc::INTER_AREA,
        )
        .unwrap();
        let mut framed = Mat::default();
        let (left, top) = ((640 - w) / 2, (480 - h) / 2);
        core::copy_make_border(
            &small,
            &mut framed,
            top,
            480 - h - top,
            left,
            640 - w - left,
            core::BORDER_CONSTANT,
            core::Scalar::default(),
        )
        .unwrap();
        framed
    };
    let (empty, face) = (fit(&faces.join("camera.png")), fit(photo));
    write_frames(&seq, |i| if i >= 10 { &face } else { &empty });
    seq.join("%03d.png")
}

/// Writes 30 frames, `frame(i)` for each, as `dir/000.png` … `dir/029.png`.
fn write_frames<'a>(dir: &Path, frame: impl Fn(usize) -> &'a adverb_vision::opencv::core::Mat) {
    for i in 0..30 {
        let file = dir.join(format!("{i:03}.png"));
        let written = adverb_vision::opencv::imgcodecs::imwrite(
            file.to_str().unwrap(),
            frame(i),
            &adverb_vision::opencv::core::Vector::new(),
        );
        assert!(written.unwrap());
    }
}
