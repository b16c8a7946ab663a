//! The `adverb` command's stable forms, run as a user runs them.

use std::path::Path;
use std::process::{Command, Output};

use crate::support::repo;

fn adverb(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args(args)
        .current_dir(repo())
        .env("ADVERB_CACHE_DIR", crate::support::shared_cache())
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn apply_passthrough_returns_the_input_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let o = adverb(&[
        "apply",
        "motions/wave-right-arm.csv",
        "--effect",
        "passthrough",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let read =
        |p: &Path| adverb::formats::csv::parse(&std::fs::read_to_string(p).unwrap(), p).unwrap();
    assert_eq!(read(&out), read(&repo().join("motions/wave-right-arm.csv")));
}

#[test]
fn apply_reports_bad_params_and_unknown_effects_and_exits_non_zero() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let o = adverb(&[
        "apply",
        "motions/wave-right-arm.csv",
        "--effect",
        "passthrough",
        "gain=2",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("effect `passthrough`, parameter `gain`: no such parameter"),
        "{}",
        text(&o.stderr)
    );
    let o = adverb(&[
        "apply",
        "motions/wave-right-arm.csv",
        "--effect",
        "sadly",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("unknown effect `sadly` (loaded effects:"),
        "{}",
        text(&o.stderr)
    );
    assert!(!out.exists(), "nothing is written on an error");
}

#[test]
fn a_failing_stage_is_a_warning_with_the_plugin_name_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let o = adverb(&[
        "--specs",
        "tests/fixtures/specs",
        "apply",
        "motions/wave-right-arm.csv",
        "--effect",
        "hostile",
        "mode=trap",
        "--effect",
        "passthrough",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("warning: plugin `hostile`: trapped"),
        "{}",
        text(&o.stderr)
    );
    assert!(
        out.exists(),
        "the rest of the chain ran and its result was written"
    );
}

#[test]
fn effects_lists_every_spec() {
    let o = adverb(&["effects"]);
    assert!(o.status.success());
    let listing = text(&o.stdout);
    for entry in std::fs::read_dir(repo().join("effect-specs"))
        .unwrap()
        .flatten()
    {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "toml") {
            let id = path.file_stem().unwrap().to_string_lossy().to_string();
            assert!(
                listing.lines().any(|l| l.starts_with(&format!("{id} "))),
                "{id} missing from:\n{listing}"
            );
        }
    }
}

#[test]
fn plot_writes_an_svg_with_one_panel_per_channel() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("plot.svg");
    let o = adverb(&[
        "plot",
        "motions/wave-right-arm.csv",
        "--effect",
        "passthrough",
        "--channels",
        "right_elbow,neck",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let body = std::fs::read_to_string(&svg).unwrap();
    assert!(body.starts_with("<svg"));
    let panel = |name: &str| body.contains(&format!(">\n{name}\n<"));
    assert!(
        panel("right_elbow") && panel("neck") && !panel("right_shoulder_flexion"),
        "{body}"
    );
    let o = adverb(&[
        "plot",
        "motions/wave-right-arm.csv",
        "--channels",
        "tail",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(
        text(&o.stderr).contains("no channel `tail`"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn golden_prints_a_line_per_case_and_a_summary() {
    let o = adverb(&["golden"]);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", text(&o.stderr));
    assert!(
        stdout.lines().any(|l| l == "PASS passthrough/identity"),
        "{stdout}"
    );
    assert!(
        stdout
            .lines()
            .last()
            .unwrap()
            .ends_with(" passed, 0 failed"),
        "{stdout}"
    );

    let o = adverb(&["golden", "tests/fixtures/golden-failing"]);
    assert_eq!(o.status.code(), Some(1));
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains("FAIL off-by-one\n     channel `b`"),
        "{stdout}"
    );
    assert!(stdout.ends_with("0 passed, 1 failed\n"), "{stdout}");
}

#[test]
fn bvh_in_bvh_out_and_csv_with_skeleton() {
    let dir = tempfile::tempdir().unwrap();
    let bvh = crate::support::shared_data().join("bvh/bvhtools_test3_first120.bvh");
    let (csv, out) = (dir.path().join("m.csv"), dir.path().join("m.bvh"));
    let o = adverb(&["apply", bvh.to_str().unwrap(), "-o", csv.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = adverb(&["apply", csv.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(
        text(&o.stderr).contains("BVH output needs a hierarchy"),
        "{}",
        text(&o.stderr)
    );
    let o = adverb(&[
        "apply",
        csv.to_str().unwrap(),
        "--skeleton",
        bvh.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let p =
        |f: &Path| adverb::formats::bvh::parse(&std::fs::read_to_string(f).unwrap(), f).unwrap();
    assert_eq!(p(&out), p(&bvh));
}

#[test]
fn malformed_input_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "a,b\n1,2\n3\n").unwrap();
    let o = adverb(&[
        "apply",
        bad.to_str().unwrap(),
        "-o",
        dir.path().join("o.csv").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("bad.csv:3: expected 2 comma-separated values"),
        "{}",
        text(&o.stderr)
    );
}
