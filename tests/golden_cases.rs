//! The golden-signal cases under tests/golden, and the harness itself.

use adverb_core::golden;

use crate::support::{effects_with_fixtures, repo};

#[test]
fn every_golden_case_passes() {
    let effects = effects_with_fixtures();
    let summary = golden::run_all(effects, &repo().join("tests/golden"), |_| {}).unwrap();
    let failures: Vec<String> = summary
        .cases
        .iter()
        .filter_map(|c| c.failure.as_ref().map(|f| format!("FAIL {}\n{f}", c.name)))
        .collect();
    assert!(
        summary.cases.len() >= 2,
        "cases found: {}",
        summary.cases.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_wrong_expected_value_fails_with_a_readable_report() {
    let effects = effects_with_fixtures();
    let summary = golden::run_all(
        effects,
        &repo().join("tests/fixtures/golden-failing"),
        |_| {},
    )
    .unwrap();
    assert_eq!((summary.passed(), summary.failed()), (0, 1));
    let report = summary.cases[0].failure.as_ref().unwrap().to_string();
    assert!(report.contains("channel `b`: 1 frames differ"), "{report}");
    assert!(
        report.contains("frame     2: expected    31.000000  actual    30.000000"),
        "{report}"
    );
}

#[test]
fn a_case_without_source_fails() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("c");
    std::fs::create_dir(&case).unwrap();
    std::fs::write(
        case.join("chain.toml"),
        "[[stage]]\neffect = \"passthrough\"\n",
    )
    .unwrap();
    let effects = effects_with_fixtures();
    let err = golden::run_case(effects, &case).unwrap_err().to_string();
    assert!(err.contains("missing input.csv, expected.csv"), "{err}");
    for file in ["input.csv", "expected.csv"] {
        std::fs::write(case.join(file), "a\n1\n").unwrap();
    }
    let err = golden::run_case(effects, &case).unwrap_err().to_string();
    assert!(err.contains("SOURCE.md is missing"), "{err}");
}

#[test]
fn expect_error_cases_pass_only_on_that_error() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("c");
    std::fs::create_dir(&case).unwrap();
    std::fs::write(case.join("SOURCE.md"), "test").unwrap();
    std::fs::write(case.join("input.csv"), "a\n1\n").unwrap();
    let effects = effects_with_fixtures();
    let chain = |mode: &str, wanted: &str| {
        format!(
            "expect_error = \"{wanted}\"\n[[stage]]\neffect = \"hostile\"\nparams = {{ mode = \"{mode}\" }}\n"
        )
    };
    std::fs::write(
        case.join("chain.toml"),
        chain("error", "refuses on purpose"),
    )
    .unwrap();
    assert!(golden::run_case(effects, &case).is_ok());
    std::fs::write(case.join("chain.toml"), chain("ok", "refuses on purpose")).unwrap();
    assert!(
        golden::run_case(effects, &case)
            .unwrap_err()
            .to_string()
            .contains("every stage succeeded")
    );
}
