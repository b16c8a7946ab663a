//! Perception: face detection (Viola-Jones Haar cascades) and recognition (dlib's ResNet face
//! descriptors by default; PCA eigenfaces, as the thesis did, or LBPH with OpenCV), from a camera, a video, an image sequence or images.
//! The whole crate needs its `opencv` feature (turned on by `adverb`'s `vision` feature);
//! without it the crate is empty, so the workspace builds on a machine without OpenCV.
//!
//! | item | does |
//! |---|---|
//! | [`Detector`] | gray + cascade detection, faces largest first |
//! | [`Frames`] | frames from a camera index, a video file, an image sequence or a folder |
//! | [`Tracker`] | face events for the cognition layer: appeared, gone, count changed, recognised |
//! | [`Gallery`] | enrolled face crops on disk, beside the person memory |
//! | [`Embedder`], [`Embeddings`] | dlib's ResNet face descriptors (the default recogniser) |
//! | [`FaceSpace`], [`Lbph`] | the thesis's eigenfaces and OpenCV's LBPH; [`Outcome`] is the thesis's four outcomes |

#![cfg(feature = "opencv")]

mod detect;
mod embed;
mod recognize;
mod source;
mod watch;

pub use detect::{DetectParams, Detector, Face, annotate, find_cascade};
pub use embed::{
    Descriptor, Embedder, Embeddings, LANDMARKS_MODEL, MODELS_PACKAGE, NETWORK_MODEL, find_models,
    install_command,
};
/// The OpenCV bindings this crate is built with, so callers name the same `Mat`.
pub use opencv;
pub use recognize::{CROP, Distances, FaceSpace, Gallery, Lbph, Outcome, Preparer, Thresholds};
pub use source::{Frames, Source};
pub use watch::{Method, Recogniser, RecogniserConfig, Watch, watch};

/// A vision failure, naming what it was working on.
#[derive(Debug, thiserror::Error)]
pub enum VisionError {
    /// OpenCV refused (a bad image, a missing codec…).
    #[error("{what}: {source}")]
    OpenCv {
        what: String,
        #[source]
        source: opencv::Error,
    },
    /// No Haar cascade file was found.
    #[error(
        "no face cascade found: install Debian's opencv-data, set ADVERB_CASCADE, or pass --cascade"
    )]
    NoCascade,
    /// An input that gives no frames.
    #[error("{0}: no frames (not an image, a video or a folder of images)")]
    NoFrames(String),
    /// A camera that did not open.
    #[error("camera {0} did not open (no such camera on this machine?)")]
    CameraClosed(i32),
    /// No face to enrol or recognise.
    #[error("{0}: no face found")]
    NoFace(String),
    /// The face-embedding models are not where adverb looks.
    #[error(
        "the face-embedding models ({}, {}) are not in {looked}: install them with `{install}`, or set ADVERB_FACE_MODELS to their folder (docs/vision.md)",
        embed::LANDMARKS_MODEL,
        embed::NETWORK_MODEL
    )]
    NoModels {
        /// The folders searched.
        looked: String,
        /// The command that installs them there.
        install: String,
    },
    /// A model file dlib could not read.
    #[error("{0}: not a dlib model ({1}); reinstall the models (docs/vision.md)")]
    BadModel(String, String),
    /// Nobody is enrolled.
    #[error("nobody is enrolled in {0} (use `adverb faces enroll NAME IMAGES…`)")]
    Empty(String),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

pub(crate) fn cv<T>(what: impl FnOnce() -> String, r: opencv::Result<T>) -> Result<T, VisionError> {
    r.map_err(|source| VisionError::OpenCv {
        what: what(),
        source,
    })
}

/// A face event for the cognition layer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FaceEvent {
    /// Faces are seen where there were none.
    Appeared(usize),
    /// Every face has gone.
    Gone,
    /// The number of faces changed (neither from nor to zero).
    CountChanged { from: usize, to: usize },
    /// The largest face is a known person, first seen now.
    Recognised(String),
}

impl std::fmt::Display for FaceEvent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FaceEvent::Appeared(n) => write!(f, "appeared {n}"),
            FaceEvent::Gone => write!(f, "gone"),
            FaceEvent::CountChanged { from, to } => write!(f, "count {from} -> {to}"),
            FaceEvent::Recognised(name) => write!(f, "recognised {name}"),
        }
    }
}

/// Turns per-frame face counts (and who the largest face is) into events.
#[derive(Debug, Clone, Default)]
pub struct Tracker {
    faces: usize,
    person: Option<String>,
}

impl Tracker {
    /// The events of a frame with `faces` faces, the largest recognised as `person`.
    pub fn update(&mut self, faces: usize, person: Option<&str>) -> Vec<FaceEvent> {
        let mut events = Vec::new();
        match (self.faces, faces) {
            (0, 0) => {}
            (0, n) => events.push(FaceEvent::Appeared(n)),
            (_, 0) => events.push(FaceEvent::Gone),
            (a, b) if a != b => events.push(FaceEvent::CountChanged { from: a, to: b }),
            _ => {}
        }
        self.faces = faces;
        if faces == 0 {
            self.person = None;
        } else if let Some(p) = person
            && self.person.as_deref() != Some(p)
        {
            events.push(FaceEvent::Recognised(p.to_string()));
            self.person = Some(p.to_string());
        }
        events
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracker_events() {
        let mut t = Tracker::default();
        assert_eq!(t.update(0, None), vec![]);
        assert_eq!(t.update(1, None), vec![FaceEvent::Appeared(1)]);
        assert_eq!(
            t.update(1, Some("ada")),
            vec![FaceEvent::Recognised("ada".into())]
        );
        assert_eq!(t.update(1, Some("ada")), vec![]);
        assert_eq!(
            t.update(2, Some("ada")),
            vec![FaceEvent::CountChanged { from: 1, to: 2 }]
        );
        assert_eq!(t.update(0, None), vec![FaceEvent::Gone]);
        assert_eq!(
            t.update(1, Some("ada")),
            vec![FaceEvent::Appeared(1), FaceEvent::Recognised("ada".into())]
        );
    }
}
