//! The AIML interpreter against python-aiml 0.9.3: the conformance suite in
//! `tests/aiml/conformance` replayed through adverb and compared answer by answer with
//! `expected.txt`, which python-aiml wrote (`tests/reference/aiml_transcript.py`; CI re-runs it
//! and checks every compared answer of the file is what it writes). Only the answers the inputs
//! mark `#@nocompare` (random, clock) or `#@quirk` (a deviation documented in docs/dialogue.md)
//! are skipped.

use std::collections::BTreeMap;

use adverb_dialogue::{Bot, compare, parse_properties, transcript};

use crate::support::repo;

#[test]
fn the_conformance_suite_agrees_with_python_aiml() {
    let dir = repo().join("tests/aiml/conformance");
    let properties: BTreeMap<String, String> =
        parse_properties(&std::fs::read_to_string(dir.join("bot.properties")).unwrap());
    let mut bot = Bot::new(properties, 1);
    let warnings = bot.load_dir(&dir).unwrap();
    // The one category python-aiml refuses is ours to keep; nothing else warns on load.
    assert!(warnings.is_empty(), "{warnings:?}");
    let inputs = std::fs::read_to_string(dir.join("inputs.txt")).unwrap();
    let ours = transcript(&mut bot, &inputs);
    let theirs = std::fs::read_to_string(dir.join("expected.txt")).unwrap();
    let c = compare(&theirs, &ours).unwrap();
    assert!(c.disagreements.is_empty(), "{c}");
    assert!(c.compared >= 60, "{c}");
    // Every documented quirk in the suite is a real difference (else it should be compared).
    let same: Vec<&String> = c
        .quirks
        .iter()
        .filter(|(_, d)| !d)
        .map(|(q, _)| q)
        .collect();
    assert!(
        same.iter().all(|q| q.starts_with("srai depth")),
        "quirks where both agree: {same:?}"
    );
    // The srai loop and <system> were reported, not followed.
    let warned = bot.warnings.join("\n");
    assert!(warned.contains("srai recursion deeper than 64"), "{warned}");
}

/// Each `#@quirk` in the conformance and ALICE inputs names a row of docs/dialogue.md's table.
#[test]
fn every_quirk_is_documented() {
    let docs = std::fs::read_to_string(repo().join("docs/dialogue.md")).unwrap();
    for file in [
        "tests/aiml/conformance/inputs.txt",
        "tests/aiml/alice-inputs.txt",
    ] {
        let text = std::fs::read_to_string(repo().join(file)).unwrap();
        for q in text.lines().filter_map(|l| l.strip_prefix("#@quirk ")) {
            let place = q.split([':', '(']).next().unwrap().trim();
            assert!(
                docs.contains(&format!("| {place} |")),
                "{file}: quirk `{place}` has no row in docs/dialogue.md"
            );
        }
    }
}
