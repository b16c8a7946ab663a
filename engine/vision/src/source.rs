//! Where frames come from: a camera, a video file, an image sequence, a folder of images, or one
//! image.

use std::path::{Path, PathBuf};

use opencv::core::Mat;
use opencv::prelude::*;
use opencv::{imgcodecs, videoio};

use super::{VisionError, cv};

/// What to read frames from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// A camera by index (0 is the first).
    Camera(i32),
    /// A video file, an image sequence pattern (`frames/%03d.png`), a folder of images, or one
    /// image.
    Path(PathBuf),
}

const IMAGE_EXTENSIONS: &[&str] = &["png", "jpg", "jpeg", "bmp", "pgm", "ppm", "tif", "tiff"];

fn is_image(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// Frames in order, each with a label (the file name, or `frame N`).
pub enum Frames {
    /// A camera or a video (or image sequence) through OpenCV's VideoCapture.
    Capture {
        capture: videoio::VideoCapture,
        n: usize,
        what: String,
    },
    /// Image files, read one by one.
    Images { files: Vec<PathBuf>, next: usize },
}

impl Frames {
    /// Opens `source`. A camera that does not open is an error that says so (OpenCV reports
    /// success and a closed device on a machine without one).
    pub fn open(source: &Source) -> Result<Frames, VisionError> {
        match source {
            Source::Camera(i) => {
                let capture = cv(
                    || format!("camera {i}"),
                    videoio::VideoCapture::new(*i, videoio::CAP_ANY),
                )?;
                if !cv(|| format!("camera {i}"), capture.is_opened())? {
                    return Err(VisionError::CameraClosed(*i));
                }
                Ok(Frames::Capture {
                    capture,
                    n: 0,
                    what: format!("camera {i}"),
                })
            }
            Source::Path(p) if p.is_dir() => {
                let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                    .map_err(|source| VisionError::Io {
                        path: p.display().to_string(),
                        source,
                    })?
                    .flatten()
                    .map(|e| e.path())
                    .filter(|p| is_image(p))
                    .collect();
                files.sort();
                if files.is_empty() {
                    return Err(VisionError::NoFrames(p.display().to_string()));
                }
                Ok(Frames::Images { files, next: 0 })
            }
            Source::Path(p) if is_image(p) && !p.to_string_lossy().contains('%') => {
                if !p.is_file() {
                    return Err(VisionError::Io {
                        path: p.display().to_string(),
                        source: std::io::Error::from(std::io::ErrorKind::NotFound),
                    });
                }
                Ok(Frames::Images {
                    files: vec![p.clone()],
                    next: 0,
                })
            }
            Source::Path(p) => {
                let shown = p.display().to_string();
                let capture = cv(
                    || shown.clone(),
                    videoio::VideoCapture::from_file(&shown, videoio::CAP_ANY),
                )?;
                if !cv(|| shown.clone(), capture.is_opened())? {
                    return Err(VisionError::NoFrames(shown));
                }
                Ok(Frames::Capture {
                    capture,
                    n: 0,
                    what: shown,
                })
            }
        }
    }

    /// The frames per second the source declares (videos and cameras), if any.
    pub fn fps(&self) -> Option<f64> {
        match self {
            Frames::Capture { capture, .. } => {
                capture.get(videoio::CAP_PROP_FPS).ok().filter(|f| *f > 0.0)
            }
            Frames::Images { .. } => None,
        }
    }
}

impl Iterator for Frames {
    type Item = Result<(String, Mat), VisionError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self {
            Frames::Capture { capture, n, what } => {
                let mut frame = Mat::default();
                match capture.read(&mut frame) {
                    Ok(true) if !frame.empty() => {
                        *n += 1;
                        Some(Ok((format!("frame {}", *n - 1), frame)))
                    }
                    Ok(_) => None,
                    Err(source) => Some(Err(VisionError::OpenCv {
                        what: what.clone(),
                        source,
                    })),
                }
            }
            Frames::Images { files, next } => {
                let path = files.get(*next)?.clone();
                *next += 1;
                let shown = path.display().to_string();
                Some(match imgcodecs::imread(&shown, imgcodecs::IMREAD_COLOR) {
                    Ok(m) if !m.empty() => Ok((shown, m)),
                    Ok(_) => Err(VisionError::NoFrames(shown)),
                    Err(source) => Err(VisionError::OpenCv {
                        what: shown,
                        source,
                    }),
                })
            }
        }
    }
}
