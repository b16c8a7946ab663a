//! Viola-Jones face detection with an OpenCV Haar cascade.

use std::path::{Path, PathBuf};

use opencv::core::{Mat, Rect, Size, Vector};
use opencv::objdetect::CascadeClassifier;
use opencv::prelude::*;
use opencv::{imgproc, objdetect};

use super::{VisionError, cv};

/// The cascade Debian's `opencv-data` installs.
const CASCADE_PATHS: &[&str] = &[
    "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml",
    "/usr/share/opencv/haarcascades/haarcascade_frontalface_default.xml",
    "/usr/local/share/opencv4/haarcascades/haarcascade_frontalface_default.xml",
];

/// The frontal-face cascade: `$ADVERB_CASCADE`, else where Debian's opencv-data puts it.
pub fn find_cascade() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("ADVERB_CASCADE") {
        return Some(PathBuf::from(p));
    }
    CASCADE_PATHS
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file())
}

/// The detector's parameters (OpenCV's `detectMultiScale`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectParams {
    /// How much the image shrinks per pyramid level.
    pub scale_factor: f64,
    /// How many overlapping detections a face needs.
    pub min_neighbors: i32,
    /// The smallest face, pixels (square).
    pub min_size: i32,
    /// Detect on the frame shrunk by this factor (≥ 1), boxes scaled back: 2 is four times
    /// less work, for live video; 1 keeps OpenCV's boxes exactly.
    pub downscale: f64,
}

impl Default for DetectParams {
    /// The thesis's and OpenCV's usual values: 1.1, 5, 30 × 30.
    fn default() -> Self {
        DetectParams {
            scale_factor: 1.1,
            min_neighbors: 5,
            min_size: 30,
            downscale: 1.0,
        }
    }
}

/// A face rectangle in image pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Face {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
}

impl Face {
    fn rect(self) -> Rect {
        Rect::new(self.x, self.y, self.w, self.h)
    }
}

impl std::fmt::Display for Face {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {} {} {}", self.x, self.y, self.w, self.h)
    }
}

/// A loaded cascade with its parameters.
pub struct Detector {
    cascade: CascadeClassifier,
    params: DetectParams,
}

impl Detector {
    /// Loads the cascade at `path`, or the one [`find_cascade`] finds.
    pub fn new(path: Option<&Path>, params: DetectParams) -> Result<Detector, VisionError> {
        let path = match path {
            Some(p) => p.to_path_buf(),
            None => find_cascade().ok_or(VisionError::NoCascade)?,
        };
        let shown = path.display().to_string();
        let cascade = cv(
            || format!("loading {shown}"),
            CascadeClassifier::new(&shown),
        )?;
        if cv(|| shown.clone(), cascade.empty())? {
            return Err(VisionError::OpenCv {
                what: format!("{shown}: not a cascade"),
                source: opencv::Error::new(0, "the classifier is empty"),
            });
        }
        Ok(Detector { cascade, params })
    }

    /// The faces in a BGR (or gray) image, largest first.
    pub fn detect(&mut self, image: &Mat) -> Result<Vec<Face>, VisionError> {
        let p = self.params;
        let k = p.downscale.max(1.0);
        let mut gray = gray(image)?;
        if k > 1.0 {
            let mut small = Mat::default();
            let size = Size::new(
                (gray.cols() as f64 / k).round() as i32,
                (gray.rows() as f64 / k).round() as i32,
            );
            cv(
                || "shrinking the frame".into(),
                imgproc::resize(&gray, &mut small, size, 0.0, 0.0, imgproc::INTER_AREA),
            )?;
            gray = small;
        }
        let min = ((p.min_size as f64 / k).round() as i32).max(1);
        let mut found = Vector::<Rect>::new();
        cv(
            || "detecting faces".into(),
            self.cascade.detect_multi_scale(
                &gray,
                &mut found,
                p.scale_factor,
                p.min_neighbors,
                objdetect::CASCADE_SCALE_IMAGE,
                Size::new(min, min),
                Size::new(0, 0),
            ),
        )?;
        let back = |v: i32| (v as f64 * k).round() as i32;
        let mut faces: Vec<Face> = found
            .iter()
            .map(|r| Face {
                x: back(r.x),
                y: back(r.y),
                w: back(r.width),
                h: back(r.height),
            })
            .collect();
        faces.sort_by_key(|f| (std::cmp::Reverse(f.w * f.h), f.x, f.y));
        Ok(faces)
    }
}

/// The image in gray (a gray image is returned as it is).
pub fn gray(image: &Mat) -> Result<Mat, VisionError> {
    if image.channels() == 1 {
        return Ok(image.clone());
    }
    let mut out = Mat::default();
    cv(
        || "converting to gray".into(),
        imgproc::cvt_color(image, &mut out, imgproc::COLOR_BGR2GRAY, 0),
    )?;
    Ok(out)
}

/// Draws `faces` on `image` (the largest green, the rest yellow).
pub fn annotate(image: &mut Mat, faces: &[Face]) -> Result<(), VisionError> {
    for (i, f) in faces.iter().enumerate() {
        let colour = if i == 0 {
            opencv::core::Scalar::new(0.0, 200.0, 0.0, 0.0)
        } else {
            opencv::core::Scalar::new(0.0, 200.0, 220.0, 0.0)
        };
        cv(
            || "drawing".into(),
            imgproc::rectangle(image, f.rect(), colour, 3, imgproc::LINE_8, 0),
        )?;
    }
    Ok(())
}

pub(crate) fn crop(image: &Mat, face: Face) -> Result<Mat, VisionError> {
    let roi = cv(|| "cropping the face".into(), Mat::roi(image, face.rect()))?;
    cv(|| "cropping the face".into(), roi.try_clone())
}
