//! Face recognition: enrolled crops on disk, PCA eigenfaces (the thesis's method, our own PCA in
//! nalgebra so both of the thesis's distances are available) and OpenCV's LBPH.

use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector};
use opencv::core::{Mat, Size, Vector};
use opencv::face::LBPHFaceRecognizer;
use opencv::objdetect::CascadeClassifier;
use opencv::prelude::*;
use opencv::{core, imgcodecs, imgproc};

use super::detect::{Face, crop, gray};
use super::embed::{Descriptor, Embedder};
use super::{VisionError, cv};

/// The side of a prepared face crop, pixels.
pub const CROP: i32 = 100;

/// Turns detected faces into crops ready for recognition: gray, [`CROP`] × [`CROP`], the eyes
/// level and at fixed places when an eye cascade finds them (alignment matters more than
/// anything else for pixel-based recognition), histogram equalised (so lighting matters less).
pub struct Preparer {
    eyes: Option<CascadeClassifier>,
}

/// A point in pixels, x then y.
type Point = (f64, f64);

/// Where the eyes go in a prepared crop, as fractions of its side.
const EYE_Y: f64 = 0.38;
const EYE_LEFT_X: f64 = 0.3;
const EYE_RIGHT_X: f64 = 0.7;

impl Preparer {
    /// With the eye cascade beside the face cascade (`haarcascade_eye.xml`) if there is one.
    pub fn new(face_cascade: Option<&Path>) -> Preparer {
        let dir = face_cascade
            .map(Path::to_path_buf)
            .or_else(super::find_cascade)
            .and_then(|p| p.parent().map(Path::to_path_buf));
        let eyes = dir
            .map(|d| d.join("haarcascade_eye.xml"))
            .filter(|p| p.is_file())
            .and_then(|p| CascadeClassifier::new(p.display().to_string()).ok())
            .filter(|c| !c.empty().unwrap_or(true));
        Preparer { eyes }
    }

    /// True when crops are aligned on the eyes.
    pub fn aligns(&self) -> bool {
        self.eyes.is_some()
    }

    /// The eye centres in face-crop coordinates (left, right in the image), if both are found.
    fn find_eyes(&mut self, face_gray: &Mat) -> Result<Option<(Point, Point)>, VisionError> {
        let Some(eyes) = &mut self.eyes else {
            return Ok(None);
        };
        let (w, h) = (face_gray.cols(), face_gray.rows());
        let upper = cv(
            || "eye region".into(),
            Mat::roi(face_gray, core::Rect::new(0, 0, w, h * 6 / 10)),
        )?;
        let mut found = Vector::<core::Rect>::new();
        cv(
            || "detecting eyes".into(),
            eyes.detect_multi_scale(
                &upper,
                &mut found,
                1.1,
                3,
                0,
                Size::new(w / 10, w / 10),
                Size::new(w / 2, w / 2),
            ),
        )?;
        let centre = |r: &core::Rect| {
            (
                r.x as f64 + r.width as f64 / 2.0,
                r.y as f64 + r.height as f64 / 2.0,
            )
        };
        let pick = |left: bool| {
            found
                .iter()
                .filter(|r| (centre(r).0 < w as f64 / 2.0) == left)
                .max_by_key(|r| r.width * r.height)
                .map(|r| centre(&r))
        };
        Ok(pick(true).zip(pick(false)))
    }

    /// The prepared crop of `face` in `image`.
    pub fn prepare(&mut self, image: &Mat, face: Face) -> Result<Mat, VisionError> {
        let g = gray(&crop(image, face)?)?;
        let c = f64::from(CROP);
        let mut aligned = Mat::default();
        match self.find_eyes(&g)? {
            Some((l, r)) => {
                let (dx, dy) = (r.0 - l.0, r.1 - l.1);
                let angle = dy.atan2(dx).to_degrees();
                let scale = (EYE_RIGHT_X - EYE_LEFT_X) * c / dx.hypot(dy);
                let mid = ((l.0 + r.0) / 2.0, (l.1 + r.1) / 2.0);
                let centre = core::Point2f::new(mid.0 as f32, mid.1 as f32);
                let mut m = cv(
                    || "aligning".into(),
                    imgproc::get_rotation_matrix_2d(centre, angle, scale),
                )?;
                *cv(|| "aligning".into(), m.at_2d_mut::<f64>(0, 2))? += c / 2.0 - mid.0;
                *cv(|| "aligning".into(), m.at_2d_mut::<f64>(1, 2))? += EYE_Y * c - mid.1;
                cv(
                    || "aligning".into(),
                    imgproc::warp_affine(
                        &g,
                        &mut aligned,
                        &m,
                        Size::new(CROP, CROP),
                        imgproc::INTER_LINEAR,
                        core::BORDER_REPLICATE,
                        core::Scalar::default(),
                    ),
                )?;
            }
            None => {
                cv(
                    || "resizing the face".into(),
                    imgproc::resize(
                        &g,
                        &mut aligned,
                        Size::new(CROP, CROP),
                        0.0,
                        0.0,
                        imgproc::INTER_AREA,
                    ),
                )?;
            }
        }
        let mut out = Mat::default();
        cv(
            || "equalising the face".into(),
            imgproc::equalize_hist(&aligned, &mut out),
        )?;
        Ok(out)
    }
}

/// Enrolled faces: `<dir>/<name>/<n>.png`, prepared crops. It lives with the person memory,
/// never in the repository.
pub struct Gallery {
    dir: PathBuf,
}

impl Gallery {
    /// The gallery in `dir` (created when someone is enrolled).
    pub fn new(dir: &Path) -> Gallery {
        Gallery {
            dir: dir.to_path_buf(),
        }
    }

    /// Where it is.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Adds prepared crops of `name`; returns their files.
    pub fn enrol(&self, name: &str, crops: &[Mat]) -> Result<Vec<PathBuf>, VisionError> {
        if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
            return Err(VisionError::Io {
                path: name.into(),
                source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a usable name"),
            });
        }
        let person = self.dir.join(name);
        let io = |source| VisionError::Io {
            path: person.display().to_string(),
            source,
        };
        std::fs::create_dir_all(&person).map_err(io)?;
        let start = std::fs::read_dir(&person).map_err(io)?.count();
        let mut files = Vec::new();
        for (i, c) in crops.iter().enumerate() {
            let file = person.join(format!("{}.png", start + i));
            let shown = file.display().to_string();
            let ok = cv(
                || shown.clone(),
                imgcodecs::imwrite(&shown, c, &Vector::new()),
            )?;
            if !ok {
                return Err(VisionError::NoFrames(shown));
            }
            files.push(file);
        }
        Ok(files)
    }

    /// Keeps `descriptor` beside the enrolled crop `file` (`N.png` → `N.descriptor`).
    pub fn save_descriptor(&self, file: &Path, descriptor: &Descriptor) -> Result<(), VisionError> {
        let path = file.with_extension("descriptor");
        std::fs::write(&path, descriptor.to_text()).map_err(|source| VisionError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    /// Every enrolled person's descriptors, one per crop, in name then file order. A crop
    /// without one (a gallery enrolled before adverb kept them, or without the models) gets it
    /// now, from the crop itself, and keeps it: the crop is grey and tight, so such a
    /// descriptor is a little less sharp than one from the photo (enrol again for that).
    pub fn descriptors(
        &self,
        embedder: &Embedder,
    ) -> Result<Vec<(String, Descriptor)>, VisionError> {
        let mut out = Vec::new();
        for (name, file, crop) in self.crops()? {
            let path = file.with_extension("descriptor");
            let kept = std::fs::read_to_string(&path)
                .ok()
                .and_then(|t| Descriptor::from_text(&t));
            let d = match kept {
                Some(d) => d,
                None => {
                    let whole = Face {
                        x: 0,
                        y: 0,
                        w: crop.cols(),
                        h: crop.rows(),
                    };
                    let d = embedder.describe(&crop, whole)?;
                    self.save_descriptor(&file, &d)?;
                    d
                }
            };
            out.push((name, d));
        }
        Ok(out)
    }

    /// Every enrolled crop with its person's name, in name then file order.
    pub fn load(&self) -> Result<Vec<(String, Mat)>, VisionError> {
        Ok(self.crops()?.into_iter().map(|(n, _, m)| (n, m)).collect())
    }

    /// Every enrolled crop with its person's name and file, in name then file order.
    fn crops(&self) -> Result<Vec<(String, PathBuf, Mat)>, VisionError> {
        let mut people: Vec<PathBuf> = match std::fs::read_dir(&self.dir) {
            Ok(entries) => entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.is_dir())
                .collect(),
            Err(_) => Vec::new(),
        };
        people.sort();
        let mut out = Vec::new();
        for person in people {
            let name = person
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .to_string();
            let mut files: Vec<PathBuf> = std::fs::read_dir(&person)
                .map_err(|source| VisionError::Io {
                    path: person.display().to_string(),
                    source,
                })?
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|e| e == "png"))
                .collect();
            files.sort();
            for f in files {
                let shown = f.display().to_string();
                let m = cv(
                    || shown.clone(),
                    imgcodecs::imread(&shown, imgcodecs::IMREAD_GRAYSCALE),
                )?;
                if m.rows() != CROP || m.cols() != CROP {
                    return Err(VisionError::NoFrames(format!(
                        "{shown} (not a {CROP}x{CROP} crop)"
                    )));
                }
                out.push((name.clone(), f, m));
            }
        }
        if out.is_empty() {
            return Err(VisionError::Empty(self.dir.display().to_string()));
        }
        Ok(out)
    }
}

/// A crop, its mirror image and four shifted copies: one photo of a person is too little to
/// span a face space, and a face is never found at exactly the same offset twice.
fn variants(crop: &Mat) -> Result<Vec<Mat>, VisionError> {
    let mut out = vec![crop.clone()];
    let mut mirror = Mat::default();
    cv(|| "mirroring".into(), core::flip(crop, &mut mirror, 1))?;
    out.push(mirror);
    let inner = CROP - 8;
    for (x, y) in [(0, 0), (8, 0), (0, 8), (8, 8)] {
        let roi = cv(
            || "shifting".into(),
            Mat::roi(crop, core::Rect::new(x, y, inner, inner)),
        )?;
        let mut m = Mat::default();
        cv(
            || "shifting".into(),
            imgproc::resize(
                &roi,
                &mut m,
                Size::new(CROP, CROP),
                0.0,
                0.0,
                imgproc::INTER_LINEAR,
            ),
        )?;
        out.push(m);
    }
    Ok(out)
}

fn pixels(m: &Mat) -> Result<DVector<f64>, VisionError> {
    let bytes = cv(|| "reading pixels".into(), m.data_bytes())?;
    Ok(DVector::from_iterator(
        bytes.len(),
        bytes.iter().map(|&b| f64::from(b)),
    ))
}

/// How far a face is from the face space and from the nearest enrolled person.
#[derive(Debug, Clone, PartialEq)]
pub struct Distances {
    /// Distance from face space (reconstruction error), RMS grey levels per pixel.
    pub from_face_space: f64,
    /// Distance in face space to the nearest enrolled crop, RMS grey levels per pixel.
    pub to_nearest: f64,
    /// Whose crop that is.
    pub nearest: String,
}

/// The thresholds of the thesis's four outcomes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// Above this distance from face space, the crop is not a face.
    pub face: f64,
    /// Above this distance to the nearest person, the face is not theirs.
    pub person: f64,
}

impl Default for Thresholds {
    /// Set on the photos in `tests/fixtures/faces`, so weak (docs/vision.md has the measured
    /// distances): set them for your own camera and people.
    fn default() -> Self {
        Thresholds {
            face: 100.0,
            person: 48.0,
        }
    }
}

/// The thesis's four outcomes of recognition.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Far from face space and from everyone.
    NotAFace,
    /// Far from face space, but near a person (a poor view of them, perhaps).
    NearPerson(String),
    /// A face, of nobody enrolled.
    Unknown,
    /// A known person.
    Known(String),
}

impl Outcome {
    /// Classifies by the two distances.
    pub fn from_distances(d: &Distances, t: Thresholds) -> Outcome {
        match (d.from_face_space <= t.face, d.to_nearest <= t.person) {
            (true, true) => Outcome::Known(d.nearest.clone()),
            (true, false) => Outcome::Unknown,
            (false, true) => Outcome::NearPerson(d.nearest.clone()),
            (false, false) => Outcome::NotAFace,
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::NotAFace => write!(f, "not a face"),
            Outcome::NearPerson(n) => write!(f, "not a face, but near {n}"),
            Outcome::Unknown => write!(f, "unknown"),
            Outcome::Known(n) => write!(f, "{n}"),
        }
    }
}

/// PCA eigenfaces over the enrolled crops.
pub struct FaceSpace {
    mean: DVector<f64>,
    /// One eigenface per row.
    basis: DMatrix<f64>,
    /// Every training crop's projection, with its person.
    samples: Vec<(String, DVector<f64>)>,
}

impl FaceSpace {
    /// Trains on `faces` (prepared crops and names), each widened by [`variants`], keeping at
    /// most `components` eigenfaces.
    pub fn train(faces: &[(String, Mat)], components: usize) -> Result<FaceSpace, VisionError> {
        let mut names = Vec::new();
        let mut columns = Vec::new();
        for (name, crop) in faces {
            for v in variants(crop)? {
                names.push(name.clone());
                columns.push(pixels(&v)?);
            }
        }
        let n = columns.len();
        let d = columns[0].len();
        let data = DMatrix::from_columns(&columns);
        let mean = data.column_mean();
        let centred = DMatrix::from_fn(d, n, |r, c| data[(r, c)] - mean[r]);
        // The snapshot method: the eigenvectors of the small n × n matrix AᵀA give those of AAᵀ.
        let small = centred.transpose() * &centred;
        let eig = nalgebra::SymmetricEigen::new(small);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let keep: Vec<usize> = order
            .into_iter()
            .filter(|&i| eig.eigenvalues[i] > 1e-6 * eig.eigenvalues.max().max(1.0))
            .take(components.max(1))
            .collect();
        let mut basis = DMatrix::zeros(keep.len(), d);
        for (row, &i) in keep.iter().enumerate() {
            let u = &centred * eig.eigenvectors.column(i);
            let u = u.normalize();
            basis.set_row(row, &u.transpose());
        }
        let samples = names
            .into_iter()
            .zip(columns)
            .map(|(name, x)| (name, &basis * (x - &mean)))
            .collect();
        Ok(FaceSpace {
            mean,
            basis,
            samples,
        })
    }

    /// How many eigenfaces it kept.
    pub fn components(&self) -> usize {
        self.basis.nrows()
    }

    /// The thesis's two distances for a prepared crop.
    pub fn distances(&self, crop: &Mat) -> Result<Distances, VisionError> {
        let x = pixels(crop)? - &self.mean;
        let w = &self.basis * &x;
        let rebuilt = self.basis.transpose() * &w;
        let per_pixel = (x.len() as f64).sqrt();
        let from_face_space = (&x - rebuilt).norm() / per_pixel;
        let (nearest, dist) = self
            .samples
            .iter()
            .map(|(name, p)| (name, (p - &w).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("at least one sample");
        Ok(Distances {
            from_face_space,
            to_nearest: dist / per_pixel,
            nearest: nearest.clone(),
        })
    }
}

/// OpenCV's local binary pattern histograms recogniser: known or unknown by a distance threshold.
pub struct Lbph {
    model: core::Ptr<LBPHFaceRecognizer>,
    names: Vec<String>,
}

impl Lbph {
    /// The threshold on OpenCV's LBPH distance below which a face is the nearest person's (set
    /// on the photos in `tests/fixtures/faces`; see docs/vision.md).
    pub const DEFAULT_THRESHOLD: f64 = 110.0;

    /// Trains on prepared crops (widened by [`variants`] like the face space).
    pub fn train(faces: &[(String, Mat)]) -> Result<Lbph, VisionError> {
        let mut names: Vec<String> = Vec::new();
        let mut images = Vector::<Mat>::new();
        let mut labels = Vector::<i32>::new();
        for (name, crop) in faces {
            let label = match names.iter().position(|n| n == name) {
                Some(i) => i,
                None => {
                    names.push(name.clone());
                    names.len() - 1
                }
            };
            for v in variants(crop)? {
                images.push(v);
                labels.push(label as i32);
            }
        }
        let mut model = cv(
            || "LBPH".into(),
            LBPHFaceRecognizer::create(1, 8, 8, 8, f64::MAX),
        )?;
        cv(|| "training LBPH".into(), model.train(&images, &labels))?;
        Ok(Lbph { model, names })
    }

    /// The nearest person and OpenCV's distance to them.
    pub fn predict(&self, crop: &Mat) -> Result<(String, f64), VisionError> {
        let (mut label, mut distance) = (-1, 0.0);
        cv(
            || "LBPH".into(),
            self.model.predict(crop, &mut label, &mut distance),
        )?;
        let name = usize::try_from(label)
            .ok()
            .and_then(|i| self.names.get(i))
            .cloned()
            .unwrap_or_default();
        Ok((name, distance))
    }
}
