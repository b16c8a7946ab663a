//! A plugin author's first hour, outside the repository: `adverb new`, a passing `adverb check`,
//! and the three ways it then breaks (a wrong expected value, a panic, a spec the build does
//! not match), each with the message that says what to fix.

use std::path::Path;

use crate::support::adverb;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn edit(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{}: {from}", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

#[test]
fn a_new_plugin_outside_the_repository_checks_and_breaks_as_it_should() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("gain");
    let d = dir.to_str().unwrap();
    let o = adverb(&["new", "gain", "--dir", d]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for file in [
        "Cargo.toml",
        "rust-toolchain.toml",
        "gain.toml",
        "src/lib.rs",
        "README.md",
        "golden/identity/SOURCE.md",
        "golden/hand-double/expected.csv",
    ] {
        assert!(dir.join(file).is_file(), "{file}");
    }
    let o = adverb(&["new", "gain", "--dir", d]);
    assert!(text(&o.stderr).contains("exists already; nothing was written"));

    // As made: it builds, and passes every check and its two golden cases.
    let o = adverb(&["check", d]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}\n{}", text(&o.stderr));
    assert!(
        out.contains("golden ") && out.contains(": 2 passed, 0 failed"),
        "{out}"
    );
    assert!(out.ends_with("PASS gain\n"), "{out}");

    // A wrong expected value: the case, the frame, expected against actual.
    let expected = dir.join("golden/hand-double/expected.csv");
    edit(&expected, "\n30\n", "\n31\n");
    let o = adverb(&["check", d]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("FAIL golden hand-double"), "{out}");
    assert!(
        out.contains("frame     2: expected    31.000000  actual    30.000000"),
        "{out}"
    );
    edit(&expected, "\n31\n", "\n30\n");

    // A panic: its message and line, and which corner of which parameter caused it.
    let lib = dir.join("src/lib.rs");
    edit(
        &lib,
        "    let amount = params.amount as f32;",
        "    let amount = params.amount as f32;\n    assert!(amount < 3.0, \"amount {amount} is too large\");",
    );
    let o = adverb(&["check", d]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("amount = 4 on ")
            && out.contains("panicked: amount 4 is too large (at src/lib.rs:"),
        "{out}"
    );
    edit(
        &lib,
        "\n    assert!(amount < 3.0, \"amount {amount} is too large\");",
        "",
    );

    // A spec changed after the build: refused, with the difference and the command that fixes it.
    let spec = dir.join("gain.toml");
    edit(&spec, "default = 1.0", "default = 1.5");
    let spec_arg = spec.to_str().unwrap();
    let o = adverb(&["--specs", spec_arg, "effects"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("it was built against a different spec than") && err.contains("adverb build"),
        "{err}"
    );
    let o = adverb(&["build", d]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = adverb(&["--specs", spec_arg, "effects"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}
