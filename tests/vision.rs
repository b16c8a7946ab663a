//! Perception with OpenCV (`--features vision`): the golden detections of
//! `tests/fixtures/SOURCES.md`, enrolment and recognition across photos, and face events
//! on a real video clip made from the stills.

use std::path::{Path, PathBuf};

use adverb_vision::{
    DetectParams, Detector, Embedder, Embeddings, FaceEvent, FaceSpace, Frames, Gallery, Lbph,
    Outcome, Preparer, Source, Thresholds, Tracker,
};

use crate::support::{fixtures, repo};

/// A photo from `tests/fixtures/faces`.
fn photo(name: &str) -> PathBuf {
    fixtures().join("faces").join(name)
}

/// The face-embedding models: `$ADVERB_FACE_MODELS` (`.ci/run` installs them and sets it), else
/// an error naming the command that installs them.
fn embedder() -> Embedder {
    let nowhere = tempfile::tempdir().unwrap();
    Embedder::open(nowhere.path()).unwrap_or_else(|e| panic!("{e}"))
}

/// The distances Python dlib gives (tests/reference/face_embeddings.py): photo → (obama, biden).
fn reference_distances() -> Vec<(String, f64, f64)> {
    let text = std::fs::read_to_string(repo().join("tests/fixtures/faces/embedding-distances.csv"))
        .unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[0].to_string(),
                v[1].parse().unwrap(),
                v[2].parse().unwrap(),
            )
        })
        .collect()
}

fn first_frame(path: &Path) -> adverb_vision::opencv::core::Mat {
    Frames::open(&Source::Path(path.to_path_buf()))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .1
}

/// The boxes SOURCES.md gives for OpenCV 4.6's default frontal cascade, gray, 1.1, 5, 30 × 30.
#[test]
fn detection_reproduces_the_golden_boxes() {
    let mut d = Detector::new(None, DetectParams::default()).unwrap();
    for (file, want) in [
        ("astronaut.png", Some((177, 66, 95, 95))),
        ("obama.jpg", Some((342, 95, 300, 300))),
        ("obama2.jpg", Some((139, 243, 343, 343))),
        ("biden.jpg", Some((433, 211, 314, 314))),
        ("camera.png", None),
        ("obama_partial_face.jpg", None),
    ] {
        let faces = d.detect(&first_frame(&photo(file))).unwrap();
        let largest = faces.first().map(|f| (f.x, f.y, f.w, f.h));
        assert_eq!(largest, want, "{file}: {faces:?}");
    }
}

/// Enrols `people` (name, photo) into a fresh gallery; returns the crops.
fn enrolled(
    people: &[(&str, &str)],
) -> (
    tempfile::TempDir,
    Vec<(String, adverb_vision::opencv::core::Mat)>,
    Preparer,
    Detector,
) {
    let dir = tempfile::tempdir().unwrap();
    let gallery = Gallery::new(&dir.path().join("faces"));
    let mut detector = Detector::new(None, DetectParams::default()).unwrap();
    let mut preparer = Preparer::new(None);
    assert!(
        preparer.aligns(),
        "Debian's opencv-data has the eye cascade"
    );
    for (name, file) in people {
        let image = first_frame(&photo(file));
        let face = detector.detect(&image).unwrap()[0];
        let crop = preparer.prepare(&image, face).unwrap();
        gallery.enrol(name, &[crop]).unwrap();
    }
    let faces = gallery.load().unwrap();
    (dir, faces, preparer, detector)
}

#[test]
fn a_person_enrolled_from_one_photo_is_recognised_in_another_and_a_stranger_is_unknown() {
    let (_dir, faces, mut preparer, mut detector) =
        enrolled(&[("obama", "obama.jpg"), ("biden", "biden.jpg")]);
    assert_eq!(faces.len(), 2);
    let crop = |file: &str, p: &mut Preparer, d: &mut Detector| {
        let image = first_frame(&photo(file));
        let face = d.detect(&image).unwrap()[0];
        p.prepare(&image, face).unwrap()
    };
    let obama2 = crop("obama2.jpg", &mut preparer, &mut detector);
    let astronaut = crop("astronaut.png", &mut preparer, &mut detector);

    // LBPH, the robust one: a wide margin between the same person and a stranger.
    let lbph = Lbph::train(&faces).unwrap();
    let (name, d_same) = lbph.predict(&obama2).unwrap();
    assert_eq!(name, "obama");
    let (_, d_stranger) = lbph.predict(&astronaut).unwrap();
    assert!(
        d_same < Lbph::DEFAULT_THRESHOLD && d_stranger > Lbph::DEFAULT_THRESHOLD,
        "{d_same} {d_stranger}"
    );

    // PCA eigenfaces with the thesis's outcomes and the default thresholds.
    let space = FaceSpace::train(&faces, 20).unwrap();
    let t = Thresholds::default();
    let d = space.distances(&obama2).unwrap();
    assert_eq!(
        Outcome::from_distances(&d, t),
        Outcome::Known("obama".into()),
        "{d:?}"
    );
    let d = space.distances(&astronaut).unwrap();
    assert_eq!(Outcome::from_distances(&d, t), Outcome::Unknown, "{d:?}");
    // An enrolled photo is at distance 0 from itself.
    let d = space.distances(&faces[1].1).unwrap();
    assert!(d.to_nearest < 1e-6 && d.nearest == "obama", "{d:?}");
}

/// dlib's descriptors, as adverb computes them, agree with Python dlib's to 0.005 on every photo;
/// with obama and biden enrolled from one photo each, the unseen obama2 and obama3 are obama,
/// the astronaut nobody — and obama3 is the photo both of the thesis's methods give to biden.
#[test]
fn embeddings_recognise_a_returning_person_where_eigenfaces_fail() {
    let embedder = embedder();
    let mut detector = Detector::new(None, DetectParams::default()).unwrap();
    let describe = |file: &str, d: &mut Detector| {
        let image = first_frame(&photo(file));
        let face = d.detect(&image).unwrap()[0];
        embedder.describe(&image, face).unwrap()
    };
    let obama = describe("obama.jpg", &mut detector);
    let biden = describe("biden.jpg", &mut detector);
    let people = Embeddings::new(vec![
        ("obama".into(), obama.clone()),
        ("biden".into(), biden.clone()),
    ]);
    for (file, to_obama, to_biden) in reference_distances() {
        let d = describe(&file, &mut detector);
        let (a, b) = (d.distance(&obama), d.distance(&biden));
        assert!(
            (a - to_obama).abs() < 0.005 && (b - to_biden).abs() < 0.005,
            "{file}: {a:.4} {b:.4}, Python dlib {to_obama} {to_biden}"
        );
        let (nearest, distance) = people.nearest(&d);
        let outcome = match distance <= Embedder::THRESHOLD {
            true => nearest,
            false => "unknown".into(),
        };
        let want = match file.as_str() {
            "obama.jpg" | "obama2.jpg" | "obama3.jpg" => "obama",
            "biden.jpg" => "biden",
            _ => "unknown",
        };
        assert_eq!(outcome, want, "{file}: {a:.3} to obama, {b:.3} to biden");
    }
    // Eigenfaces and LBPH, from the same one photo each, take obama3 for biden.
    let (_dir, faces, mut preparer, mut detector) =
        enrolled(&[("obama", "obama.jpg"), ("biden", "biden.jpg")]);
    let image = first_frame(&photo("obama3.jpg"));
    let crop = preparer
        .prepare(&image, detector.detect(&image).unwrap()[0])
        .unwrap();
    let space = FaceSpace::train(&faces, 20).unwrap();
    assert_eq!(space.distances(&crop).unwrap().nearest, "biden");
    assert_eq!(
        Lbph::train(&faces).unwrap().predict(&crop).unwrap().0,
        "biden"
    );
}

/// A gallery of crops only (as enrolled before descriptors were kept) gets its descriptors on
/// first use, keeps them, and still tells obama from biden.
#[test]
fn an_old_gallery_gets_descriptors_on_first_use() {
    let embedder = embedder();
    let (dir, _, _, mut detector) = enrolled(&[("obama", "obama.jpg"), ("biden", "biden.jpg")]);
    let gallery = Gallery::new(&dir.path().join("faces"));
    let kept = dir.path().join("faces/obama/0.descriptor");
    assert!(!kept.exists());
    let people = Embeddings::new(gallery.descriptors(&embedder).unwrap());
    assert!(kept.is_file(), "the descriptor is kept beside the photo");
    let image = first_frame(&photo("obama2.jpg"));
    let d = embedder
        .describe(&image, detector.detect(&image).unwrap()[0])
        .unwrap();
    let (name, distance) = people.nearest(&d);
    assert_eq!(name, "obama", "{distance}");
    // Read back, not recomputed: the same numbers.
    let again = Embeddings::new(gallery.descriptors(&embedder).unwrap());
    assert_eq!(again.nearest(&d), (name, distance));
}

#[test]
fn the_four_outcomes() {
    let t = Thresholds {
        face: 10.0,
        person: 5.0,
    };
    let d = |f: f64, p: f64| adverb_vision::Distances {
        from_face_space: f,
        to_nearest: p,
        nearest: "ada".into(),
    };
    assert_eq!(Outcome::from_distances(&d(20.0, 9.0), t), Outcome::NotAFace);
    assert_eq!(
        Outcome::from_distances(&d(20.0, 1.0), t),
        Outcome::NearPerson("ada".into())
    );
    assert_eq!(Outcome::from_distances(&d(2.0, 9.0), t), Outcome::Unknown);
    assert_eq!(
        Outcome::from_distances(&d(2.0, 1.0), t),
        Outcome::Known("ada".into())
    );
}

fn make_clip(dir: &Path) -> PathBuf {
    crate::clip::make_clip(&fixtures().join("faces"), dir)
}

fn events(source: Source) -> Vec<(String, FaceEvent)> {
    let mut detector = Detector::new(None, DetectParams::default()).unwrap();
    let mut tracker = Tracker::default();
    let mut out = Vec::new();
    for frame in Frames::open(&source).unwrap() {
        let (label, image) = frame.unwrap();
        let n = detector.detect(&image).unwrap().len();
        out.extend(
            tracker
                .update(n, None)
                .into_iter()
                .map(|e| (label.clone(), e)),
        );
    }
    out
}

#[test]
fn watching_a_clip_gives_appear_and_disappear_events() {
    let dir = tempfile::tempdir().unwrap();
    let clip = make_clip(dir.path());
    // The lossless image sequence, through OpenCV's image-sequence reader: exactly these.
    let want = vec![
        ("frame 10".to_string(), FaceEvent::Appeared(1)),
        ("frame 20".to_string(), FaceEvent::Gone),
    ];
    assert_eq!(events(Source::Path(dir.path().join("seq/%03d.png"))), want);
    // The compressed, letterboxed video: the face appears at frame 10 and is gone at frame 20
    // (the cascade finds a second, spurious face in the first frames after the cut).
    let got = events(Source::Path(clip));
    assert!(
        matches!(got.first(), Some((f, FaceEvent::Appeared(_))) if f == "frame 10"),
        "{got:?}"
    );
    assert_eq!(
        got.last(),
        Some(&("frame 20".to_string(), FaceEvent::Gone)),
        "{got:?}"
    );
    let between = &got[1..got.len() - 1];
    assert!(
        between
            .iter()
            .all(|(_, e)| matches!(e, FaceEvent::CountChanged { .. })),
        "{got:?}"
    );
}

#[test]
fn a_missing_camera_is_a_clear_error() {
    // No camera 7 on a CI machine: OpenCV opens "successfully" with is_opened() false.
    match Frames::open(&Source::Camera(7)) {
        Err(e) => assert!(e.to_string().contains("camera 7 did not open"), "{e}"),
        Ok(_) => eprintln!("note: this machine has a camera 7"),
    }
    let e = Frames::open(&Source::Path("no/such/file.png".into()))
        .err()
        .unwrap();
    assert!(e.to_string().contains("no/such/file.png"), "{e}");
}

/// `adverb faces enroll` of obama.jpg and biden.jpg into `data`.
fn enrol_obama_and_biden(data: &Path) {
    for (name, file) in [("obama", "obama.jpg"), ("biden", "biden.jpg")] {
        let o = crate::support::adverb(&[
            "faces",
            "enroll",
            name,
            photo(file).to_str().unwrap(),
            "--data",
            data.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

#[test]
fn faces_commands_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let adverb = crate::support::adverb;
    let o = adverb(&[
        "faces",
        "detect",
        photo("obama.jpg").to_str().unwrap(),
        "-o",
        dir.path().join("a.png").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).lines().next(),
        Some("342 95 300 300")
    );
    assert!(dir.path().join("a.png").is_file());
    enrol_obama_and_biden(&data);
    let who = |file: &str, method: &str| {
        let o = adverb(&[
            "faces",
            "who",
            photo(file).to_str().unwrap(),
            "--data",
            data.to_str().unwrap(),
            "--method",
            method,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).trim().to_string()
    };
    // The default method is the embedding; obama3 is where the thesis's methods fail.
    assert_eq!(who("obama3.jpg", "embedding"), "obama");
    assert_eq!(who("obama3.jpg", "pca"), "biden");
    assert_eq!(who("astronaut.png", "embedding"), "unknown");
    let o = adverb(&[
        "faces",
        "who",
        photo("obama2.jpg").to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
    ]);
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "obama");
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("embedding distance to biden 0.81, obama 0.35")
    );
    assert!(
        data.join("faces/obama/0.descriptor").is_file(),
        "enrolment keeps the descriptor"
    );
    // Without the models: the error says how to install them.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args([
            "faces",
            "who",
            photo("obama2.jpg").to_str().unwrap(),
            "--data",
            data.to_str().unwrap(),
        ])
        .env_remove("ADVERB_FACE_MODELS")
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && e.contains("install them with `python3 -m pip install --target ")
            && e.contains("face-recognition-models==0.3.0"),
        "{e}"
    );
    assert_eq!(who("obama2.jpg", "pca"), "obama");
    assert_eq!(who("obama2.jpg", "lbph"), "obama");
    assert_eq!(who("astronaut.png", "lbph"), "unknown");
    assert_eq!(who("camera.png", "pca"), "no face");
    // The person memory knows where their face data is.
    let memory = adverb_cognition::Memory::open(&data.join("memory.sqlite")).unwrap();
    assert!(
        memory
            .face_ref("obama")
            .unwrap()
            .unwrap()
            .ends_with("faces/obama")
    );
    let o = adverb(&[
        "faces",
        "enroll",
        "nobody",
        photo("camera.png").to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("camera.png: no face found"));
    let clip = make_clip(dir.path());
    let o = adverb(&["faces", "watch", "--video", clip.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("frame 10: appeared") && out.ends_with("frame 20: gone\n"),
        "{out}"
    );
}

/// `adverb chat --data DATA --video SEQ --fps 20` with nobody typing until it prints `until`,
/// then the input ends; its stdout (the session must succeed).
fn chat_watching(data: &Path, seq: &Path, until: &str) -> String {
    let mut child = crate::support::spawn_adverb(&[
        "chat",
        "--data",
        data.to_str().unwrap(),
        "--video",
        seq.to_str().unwrap(),
        "--fps",
        "20",
    ]);
    let stdin = child.stdin.take().unwrap();
    let stdout = crate::support::Output::read(child.stdout.take().unwrap());
    stdout.wait_for(until, 1, 60);
    drop(stdin);
    let o = child.wait_with_output().unwrap();
    let out = stdout.finish();
    assert!(
        o.status.success(),
        "{}\n{out}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// `adverb chat --video`: a face appearing with no input starts the interaction with a greeting;
/// the face going ends it in the person memory.
#[test]
fn chat_greets_a_face_that_appears_and_ends_when_it_goes() {
    let dir = tempfile::tempdir().unwrap();
    make_clip(dir.path());
    let seq = dir.path().join("seq/%03d.png");
    // Nobody types: the face (frames 10..20, 0.5 s to 1 s at 20 fps) does it all.
    let out = chat_watching(dir.path(), &seq, "(camera: gone)");
    let appeared = out.find("(camera: appeared 1)").expect(&out);
    let gone = out.find("(camera: gone)").expect(&out);
    assert!(appeared < gone);
    assert!(
        out[appeared..gone].contains("· greet (free flow)"),
        "the robot greets the face:\n{out}"
    );
    let memory = adverb_cognition::Memory::open(&dir.path().join("memory.sqlite")).unwrap();
    let i = memory.last_interaction("guest").unwrap().unwrap();
    assert!(i.ended.is_some(), "the face going ended the interaction");
}

/// `adverb chat --video` with obama enrolled from one photo: a clip of obama3 (a photo the
/// thesis's eigenfaces take for biden) arriving is greeted as obama, and the interaction is
/// remembered under his name.
#[test]
fn chat_greets_a_returning_person_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    enrol_obama_and_biden(&data);
    let seq =
        crate::clip::make_arrival(&fixtures().join("faces"), &photo("obama3.jpg"), dir.path());
    let out = chat_watching(&data, &seq, "· greet (free flow)");
    let recognised = out.find("note: recognised obama").expect(&out);
    let appeared = out.find("(camera: appeared 1)").expect(&out);
    assert!(recognised < appeared, "named before the greeting:\n{out}");
    assert!(out[appeared..].contains("· greet (free flow)"), "{out}");
    let memory = adverb_cognition::Memory::open(&data.join("memory.sqlite")).unwrap();
    assert!(
        memory.last_interaction("obama").unwrap().is_some(),
        "remembered as obama"
    );
}
