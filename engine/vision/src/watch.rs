//! Watching a camera or a clip: every frame's faces detected, the largest recognised, and the
//! changes as [`FaceEvent`]s. `adverb faces watch` prints them; `adverb chat --camera` turns
//! them into greetings. One loop for both.

use std::path::Path;
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use opencv::core::Mat;

use crate::{
    Detector, Embedder, Embeddings, Face, FaceEvent, FaceSpace, Frames, Gallery, Lbph, Outcome,
    Preparer, Source, Thresholds, Tracker, VisionError,
};

/// How faces are told apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// dlib's ResNet face descriptors (the `face_recognition` model): known or unknown by the
    /// distance to the nearest enrolled photo. Needs the models (docs/vision.md).
    Embedding,
    /// PCA eigenfaces with the thesis's four outcomes.
    Pca,
    /// OpenCV's local binary pattern histograms: known or unknown.
    Lbph,
}

impl Method {
    /// Every method.
    pub const ALL: [Method; 3] = [Method::Embedding, Method::Pca, Method::Lbph];

    /// The name the command line takes.
    pub fn name(self) -> &'static str {
        match self {
            Method::Embedding => "embedding",
            Method::Pca => "pca",
            Method::Lbph => "lbph",
        }
    }

    /// One line on what it is.
    pub fn summary(self) -> &'static str {
        match self {
            Method::Embedding => "dlib's ResNet face descriptors (needs the models)",
            Method::Pca => "PCA eigenfaces with the thesis's four outcomes",
            Method::Lbph => "OpenCV's local binary pattern histograms",
        }
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Method, String> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("`{s}` is not a method (embedding, pca, lbph)"))
    }
}

/// A recogniser's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecogniserConfig {
    pub method: Method,
    /// Embedding: at or under this distance to the nearest enrolled photo, that person.
    pub embedding_threshold: f64,
    /// PCA: eigenfaces to keep.
    pub components: usize,
    /// PCA: the face-space and person thresholds.
    pub thresholds: Thresholds,
    /// LBPH: above this distance, not the nearest person.
    pub lbph_threshold: f64,
}

impl Default for RecogniserConfig {
    fn default() -> Self {
        RecogniserConfig {
            method: Method::Embedding,
            embedding_threshold: Embedder::THRESHOLD,
            components: 20,
            thresholds: Thresholds::default(),
            lbph_threshold: Lbph::DEFAULT_THRESHOLD,
        }
    }
}

/// A recogniser trained on the faces enrolled in a data folder.
pub enum Recogniser {
    Embedding(Box<Embedder>, Embeddings, f64),
    Pca(FaceSpace, Thresholds),
    Lbph(Lbph, f64),
}

impl Recogniser {
    /// Trains `config`'s method on the faces enrolled in `data/faces` (the embedding's models
    /// are found from `data` too). Nobody enrolled is [`VisionError::Empty`].
    pub fn train(data: &Path, config: &RecogniserConfig) -> Result<Recogniser, VisionError> {
        let gallery = Gallery::new(&data.join("faces"));
        let faces = gallery.load()?;
        Ok(match config.method {
            Method::Embedding => {
                let embedder = Embedder::open(data)?;
                let people = Embeddings::new(gallery.descriptors(&embedder)?);
                Recogniser::Embedding(Box::new(embedder), people, config.embedding_threshold)
            }
            Method::Pca => Recogniser::Pca(
                FaceSpace::train(&faces, config.components)?,
                config.thresholds,
            ),
            Method::Lbph => Recogniser::Lbph(Lbph::train(&faces)?, config.lbph_threshold),
        })
    }

    /// The outcome for `face` in `image`, and a note of the distances.
    pub fn who(
        &self,
        image: &Mat,
        face: Face,
        preparer: &mut Preparer,
    ) -> Result<(Outcome, String), VisionError> {
        Ok(match self {
            Recogniser::Embedding(embedder, people, threshold) => {
                let d = embedder.describe(image, face)?;
                let (name, distance) = people.nearest(&d);
                let outcome = match distance <= *threshold {
                    true => Outcome::Known(name.clone()),
                    false => Outcome::Unknown,
                };
                let all: Vec<String> = people
                    .distances(&d)
                    .iter()
                    .map(|(n, x)| format!("{n} {x:.2}"))
                    .collect();
                (outcome, format!("embedding distance to {}", all.join(", ")))
            }
            Recogniser::Pca(space, t) => {
                let d = space.distances(&preparer.prepare(image, face)?)?;
                let note = format!(
                    "distance from face space {:.1}, to nearest ({}) {:.1}",
                    d.from_face_space, d.nearest, d.to_nearest
                );
                (Outcome::from_distances(&d, *t), note)
            }
            Recogniser::Lbph(model, threshold) => {
                let (name, distance) = model.predict(&preparer.prepare(image, face)?)?;
                let outcome = if distance <= *threshold {
                    Outcome::Known(name.clone())
                } else {
                    Outcome::Unknown
                };
                (
                    outcome,
                    format!("LBPH distance to nearest ({name}) {distance:.1}"),
                )
            }
        })
    }
}

/// What to watch and how.
pub struct Watch<'a> {
    pub source: &'a Source,
    pub detector: &'a mut Detector,
    /// Who the largest face is, when asked (none: faces are counted, not named).
    pub recogniser: Option<&'a Recogniser>,
    pub preparer: &'a mut Preparer,
    /// At most this many frames a second (a clip played at its pace); none: as fast as they
    /// come (a camera paces itself).
    pub pace: Option<Duration>,
}

/// Runs `watch` until its frames end, `stop` is set or `on_event` returns false. Each frame's
/// events go to `on_event` with the frame's label, the recognition first, so that a greeting
/// the faces cause is for the person. A frame that cannot be read or searched ends it with
/// the error.
pub fn watch(
    watch: Watch<'_>,
    stop: &AtomicBool,
    mut on_event: impl FnMut(&str, FaceEvent) -> bool,
) -> Result<(), VisionError> {
    let mut tracker = Tracker::default();
    for frame in Frames::open(watch.source)? {
        if stop.load(Ordering::Relaxed) {
            return Ok(());
        }
        let started = Instant::now();
        let (label, image) = frame?;
        let found = watch.detector.detect(&image)?;
        // A face that cannot be recognised in this frame is still counted, just not named:
        // one bad crop must not end a live watch (`faces who` shows the error itself).
        let person = match (watch.recogniser, found.first()) {
            (Some(r), Some(&face)) => match r.who(&image, face, watch.preparer) {
                Ok((Outcome::Known(name), _)) => Some(name),
                _ => None,
            },
            _ => None,
        };
        let mut events = tracker.update(found.len(), person.as_deref());
        events.sort_by_key(|e| !matches!(e, FaceEvent::Recognised(_)));
        for e in events {
            if !on_event(&label, e) {
                return Ok(());
            }
        }
        if let Some(period) = watch.pace {
            std::thread::sleep(period.saturating_sub(started.elapsed()));
        }
    }
    Ok(())
}
