//! The checks every effect gets besides its golden cases (`adverb_core::check`, which `adverb
//! check` runs on any plugin), and that every bundled effect has golden cases.

use adverb_core::check::{self, standard_motions};
use adverb_motion::robot::RobotProfile;

use crate::support::{effects_with_fixtures, repo};

/// `adverb check`'s checks, on every bundled effect: defaults in range, range corners accepted,
/// deterministic, the promised shape, on the bundled motions and the edge cases.
#[test]
fn every_bundled_effect_passes_the_generic_checks() {
    let effects = effects_with_fixtures();
    let robot = RobotProfile::khr1();
    let motions = standard_motions();
    assert!(
        motions.len() >= 7 + 3,
        "the thesis's motions plus two, and the edge cases"
    );
    for plugin in effects.plugins() {
        if plugin.spec().id == "hostile" {
            continue;
        }
        let report = check::check(effects, plugin, &motions, &robot);
        assert!(report.passed(), "{}:\n{report}", plugin.spec().id);
        let headroom = report.headroom.unwrap();
        assert!(headroom.fuel > 0 && headroom.fuel < headroom.fuel_budget);
    }
}

/// The checks catch what they are for: the hostile fixture fails its corners (every mode is an
/// enum value) with each failure named.
#[test]
fn the_generic_checks_catch_a_misbehaving_plugin() {
    let effects = effects_with_fixtures();
    let plugin = effects.get("hostile").unwrap();
    let report = check::check(effects, plugin, &standard_motions(), &RobotProfile::khr1());
    assert!(!report.passed());
    let text = report.to_string();
    for needle in [
        "FAIL every parameter's range corners are accepted",
        "mode = trap on ",
        "panicked: hostile plugin traps on purpose",
        "mode = spin on ",
        "mode = nan on ",
        "ok   deterministic",
    ] {
        assert!(text.contains(needle), "{needle}:\n{text}");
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
