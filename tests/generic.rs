//! The checks every effect gets besides its golden cases (after fundsp's habit): defaults lie
//! in their ranges, the same input gives the same output twice, the output has the shape the
//! spec promises, and every effect has golden cases.

use adverb_core::chain::{Chain, Stage};
use adverb_core::formats::{self, Format};
use adverb_core::robot::RobotProfile;

use crate::support::{effects_with_fixtures, repo};

fn bundled_motions() -> Vec<(String, adverb_core::Motion)> {
    let robot = RobotProfile::khr1();
    let mut out = Vec::new();
    for entry in std::fs::read_dir(repo().join("motions")).unwrap().flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "csv") {
            let m = formats::read(&path, Format::Csv, &robot).unwrap().motion;
            out.push((path.file_name().unwrap().to_string_lossy().into_owned(), m));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(
        out.len() >= 7,
        "the thesis's motions plus two: {}",
        out.len()
    );
    out
}

#[test]
fn defaults_are_inside_their_ranges() {
    for plugin in effects_with_fixtures().plugins() {
        let spec = plugin.spec();
        for p in &spec.params {
            assert_eq!(
                spec.check(&p.id, &p.default),
                Ok(()),
                "{} {}",
                spec.id,
                p.id
            );
        }
    }
}

#[test]
fn same_input_same_output_and_the_promised_shape() {
    let effects = effects_with_fixtures();
    let robot = RobotProfile::khr1();
    for plugin in effects.plugins() {
        let spec = plugin.spec();
        let stage = Stage::new(spec, spec.resolve([]).unwrap()).unwrap();
        let chain = Chain {
            stages: vec![stage],
        };
        for (name, motion) in bundled_motions() {
            let first = chain.run(effects, motion.clone(), Some(&robot));
            let second = chain.run(effects, motion.clone(), Some(&robot));
            assert!(
                first.failures.is_empty(),
                "{} on {name}: {:?}",
                spec.id,
                first.failures
            );
            assert_eq!(
                first.motion, second.motion,
                "{} on {name} is not deterministic",
                spec.id
            );
            let names = |m: &adverb_core::Motion| {
                m.channels
                    .iter()
                    .map(|c| c.name.clone())
                    .collect::<Vec<_>>()
            };
            assert_eq!(
                names(&first.motion),
                names(&motion),
                "{} on {name}",
                spec.id
            );
            if !spec.changes_rate {
                assert_eq!(
                    first.motion.rate_hz, motion.rate_hz,
                    "{} on {name}",
                    spec.id
                );
            }
        }
    }
}

#[test]
fn every_bundled_effect_has_golden_cases_including_an_identity() {
    let effects = effects_with_fixtures();
    for plugin in effects.plugins() {
        let id = &plugin.spec().id;
        if id == "hostile" {
            continue;
        }
        let cases = adverb_core::golden::find_cases(&repo().join("tests/golden").join(id))
            .unwrap_or_default();
        assert!(cases.len() >= 2, "{id}: {} golden cases", cases.len());
        let has_identity = cases.iter().any(|c| {
            c.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("identity")
        });
        assert!(
            has_identity || id == "passthrough",
            "{id} has no identity case"
        );
    }
}
