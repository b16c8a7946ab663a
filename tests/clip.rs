//! A 640 × 480 test clip from the stills in `../shared/data/faces`: 10 frames of camera.png (no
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
    for i in 0..30 {
        let frame = if (10..20).contains(&i) { &face } else { &empty };
        let file = seq.join(format!("{i:03}.png"));
        let written = adverb_vision::opencv::imgcodecs::imwrite(
            file.to_str().unwrap(),
            frame,
            &adverb_vision::opencv::core::Vector::new(),
        );
        assert!(written.unwrap());
    }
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
