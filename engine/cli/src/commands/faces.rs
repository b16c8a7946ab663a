//! `adverb faces`: detection, enrolment and recognition from the command line (the `vision`
//! feature).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use adverb_cognition::Memory;
use adverb_vision::{
    DetectParams, Detector, Embedder, Frames, Gallery, Lbph, Method, Preparer, Recogniser,
    RecogniserConfig, Source, Thresholds, Watch, annotate, watch,
};

/// Detection options shared by every `faces` command.
#[derive(Args, Clone)]
pub struct DetectArgs {
    /// The Haar cascade [default: $ADVERB_CASCADE, else Debian's opencv-data frontal face].
    #[arg(long, value_name = "XML", global = true)]
    pub cascade: Option<PathBuf>,
    /// How much the image shrinks per pyramid level.
    #[arg(long, default_value_t = 1.1, global = true)]
    pub scale_factor: f64,
    /// How many overlapping detections a face needs.
    #[arg(long, default_value_t = 5, global = true)]
    pub min_neighbors: i32,
    /// The smallest face, pixels.
    #[arg(long, default_value_t = 30, global = true)]
    pub min_size: i32,
    /// Detect on frames shrunk by this factor (boxes scaled back) [default: 1 for detect, enroll
    /// and who, so OpenCV's boxes are exact; 2 for watch, four times less work on live video].
    #[arg(long, value_name = "K", global = true)]
    pub downscale: Option<f64>,
}

impl DetectArgs {
    pub fn detector(&self, live: bool) -> Result<Detector> {
        let downscale = self.downscale.unwrap_or(if live { 2.0 } else { 1.0 });
        if !(downscale.is_finite() && downscale >= 1.0) {
            bail!("--downscale must be at least 1");
        }
        let params = DetectParams {
            scale_factor: self.scale_factor,
            min_neighbors: self.min_neighbors,
            min_size: self.min_size,
            downscale,
        };
        Ok(Detector::new(self.cascade.as_deref(), params)?)
    }
}

/// Recognition options.
#[derive(Args, Clone)]
pub struct RecogniseArgs {
    /// The data folder: enrolled faces in DIR/faces, the person memory in DIR/memory.sqlite
    /// [default: $ADVERB_DATA_DIR, else ~/.local/share/adverb].
    #[arg(long, value_name = "DIR", default_value_os_t = adverb_cognition::default_data_dir(), hide_default_value = true)]
    pub data: PathBuf,
    /// The recogniser.
    #[arg(long, value_parser = super::choice(&Method::ALL, Method::name, Method::summary), default_value = "embedding")]
    pub method: Method,
    /// Embedding: at or under this distance to the nearest enrolled photo, that person.
    #[arg(long, default_value_t = Embedder::THRESHOLD)]
    pub embedding_threshold: f64,
    /// PCA: eigenfaces to keep.
    #[arg(long, default_value_t = 20)]
    pub components: usize,
    /// PCA: above this distance from face space (RMS grey levels), not a face.
    #[arg(long, default_value_t = Thresholds::default().face)]
    pub face_threshold: f64,
    /// PCA: above this distance to the nearest person (RMS grey levels), not them.
    #[arg(long, default_value_t = Thresholds::default().person)]
    pub person_threshold: f64,
    /// LBPH: above this distance, not the nearest person.
    #[arg(long, default_value_t = Lbph::DEFAULT_THRESHOLD)]
    pub lbph_threshold: f64,
}

impl RecogniseArgs {
    /// The library's settings from these options.
    pub fn config(&self) -> RecogniserConfig {
        RecogniserConfig {
            method: self.method,
            embedding_threshold: self.embedding_threshold,
            components: self.components,
            thresholds: Thresholds {
                face: self.face_threshold,
                person: self.person_threshold,
            },
            lbph_threshold: self.lbph_threshold,
        }
    }

    /// A recogniser trained on the enrolled faces.
    pub fn recogniser(&self) -> Result<Recogniser> {
        Ok(Recogniser::train(&self.data, &self.config())?)
    }
}

/// `adverb faces …`
#[derive(Subcommand)]
pub enum FacesCommand {
    /// Print one line per face, `x y w h`, largest first (per frame for a video or folder).
    Detect {
        /// An image, a video, an image sequence (`frames/%03d.png`) or a folder of images.
        input: PathBuf,
        /// Write the (first) image with the faces drawn on it.
        #[arg(short, long, value_name = "PNG")]
        output: Option<PathBuf>,
    },
    /// Enrol a person from photos (the largest face of each).
    Enroll {
        name: String,
        #[arg(required = true)]
        images: Vec<PathBuf>,
        /// The data folder [default: $ADVERB_DATA_DIR, else ~/.local/share/adverb].
        #[arg(long, value_name = "DIR", default_value_os_t = adverb_cognition::default_data_dir(), hide_default_value = true)]
        data: PathBuf,
    },
    /// Say who the largest face in a photo is.
    Who {
        image: PathBuf,
        #[command(flatten)]
        recognise: RecogniseArgs,
    },
    /// Print face events (appeared, gone, count changed, recognised) frame by frame.
    Watch {
        /// A camera index.
        #[arg(long, conflicts_with_all = ["video", "faces"])]
        camera: Option<i32>,
        /// A video file or image sequence.
        #[arg(long, conflicts_with = "faces")]
        video: Option<PathBuf>,
        /// A folder of images, in name order.
        #[arg(long)]
        faces: Option<PathBuf>,
        /// Recognise the largest face (needs enrolled people in --data).
        #[arg(long)]
        recognise: bool,
        #[command(flatten)]
        options: RecogniseArgs,
    },
}

/// Runs one `adverb faces` command.
pub fn faces(detect: &DetectArgs, command: &FacesCommand) -> Result<()> {
    let mut detector = detect.detector(matches!(command, FacesCommand::Watch { .. }))?;
    let mut preparer = Preparer::new(detect.cascade.as_deref());
    match command {
        FacesCommand::Detect { input, output } => {
            let frames: Vec<_> =
                Frames::open(&Source::Path(input.clone()))?.collect::<Result<_, _>>()?;
            let many = frames.len() > 1;
            for (i, (label, mut image)) in frames.into_iter().enumerate() {
                let found = detector.detect(&image)?;
                if many {
                    println!("# {label}");
                }
                for f in &found {
                    println!("{f}");
                }
                if i == 0
                    && let Some(out) = output
                {
                    annotate(&mut image, &found)?;
                    write_png(out, &image)?;
                }
            }
        }
        FacesCommand::Enroll { name, images, data } => {
            let gallery = Gallery::new(&data.join("faces"));
            // The descriptor from the photo itself, when the models are installed (else each
            // is made from its crop when the embedding method first needs it).
            let embedder = match Embedder::open(data) {
                Ok(e) => Some(e),
                Err(e) => {
                    eprintln!("note: {e}; enrolling the photos only");
                    None
                }
            };
            let (mut crops, mut descriptors) = (Vec::new(), Vec::new());
            for path in images {
                let (_, image) = Frames::open(&Source::Path(path.clone()))?
                    .next()
                    .with_context(|| format!("{}: no image", path.display()))??;
                let Some(&face) = detector.detect(&image)?.first() else {
                    bail!("{}: no face found", path.display());
                };
                crops.push(preparer.prepare(&image, face)?);
                if let Some(e) = &embedder {
                    descriptors.push(e.describe(&image, face)?);
                }
            }
            let files = gallery.enrol(name, &crops)?;
            for (file, d) in files.iter().zip(&descriptors) {
                gallery.save_descriptor(file, d)?;
            }
            adverb_limits::private_dir(data).with_context(|| data.display().to_string())?;
            let mut memory = Memory::open(&data.join("memory.sqlite"))?;
            memory.enrol(name, &gallery.dir().join(name).display().to_string())?;
            println!(
                "enrolled {name}: {} face(s) in {}",
                files.len(),
                gallery.dir().join(name).display()
            );
        }
        FacesCommand::Who { image, recognise } => {
            let recogniser = recognise.recogniser()?;
            let (_, frame) = Frames::open(&Source::Path(image.clone()))?
                .next()
                .with_context(|| format!("{}: no image", image.display()))??;
            let Some(&face) = detector.detect(&frame)?.first() else {
                println!("no face");
                return Ok(());
            };
            let (outcome, note) = recogniser.who(&frame, face, &mut preparer)?;
            println!("{outcome}");
            eprintln!("face {face}; {note}");
        }
        FacesCommand::Watch {
            camera,
            video,
            faces,
            recognise,
            options,
        } => {
            let source = match (camera, video, faces) {
                (Some(i), _, _) => Source::Camera(*i),
                (_, Some(v), _) => Source::Path(v.clone()),
                (_, _, Some(d)) => Source::Path(d.clone()),
                _ => bail!("say where to watch: --camera N, --video FILE or --faces DIR"),
            };
            let recogniser = if *recognise {
                Some(options.recogniser()?)
            } else {
                None
            };
            let watching = Watch {
                source: &source,
                detector: &mut detector,
                recogniser: recogniser.as_ref(),
                preparer: &mut preparer,
                pace: None,
            };
            watch(watching, &AtomicBool::new(false), |label, event| {
                println!("{label}: {event}");
                true
            })?;
        }
    }
    Ok(())
}

fn write_png(path: &Path, image: &adverb_vision::opencv::core::Mat) -> Result<()> {
    let ok = adverb_vision::opencv::imgcodecs::imwrite(
        path.display().to_string(),
        image,
        &adverb_vision::opencv::core::Vector::new(),
    )
    .with_context(|| path.display().to_string())?;
    if !ok {
        bail!("{}: could not write the image", path.display());
    }
    println!("wrote {}", path.display());
    Ok(())
}
