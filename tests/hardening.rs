//! Issue 16's reproductions, each as a test: hostile or damaged inputs, plugins and cache files
//! are errors with a message, never a panic, a hang or runaway memory.

use std::path::Path;

use adverb_core::host::{HostOptions, PluginHost};
use adverb_core::spec::EffectSpec;
use adverb_core::{bundled, formats};

fn passthrough() -> (EffectSpec, &'static [u8]) {
    let text = bundled::SPECS
        .iter()
        .find(|(f, _)| *f == "passthrough.toml")
        .unwrap()
        .1;
    let spec = EffectSpec::parse(text, Path::new("passthrough.toml")).unwrap();
    let wasm = bundled::PLUGINS
        .iter()
        .find(|(f, _)| *f == "passthrough.wasm")
        .unwrap()
        .1;
    (spec, wasm)
}

/// P1: a core module cut anywhere is refused as invalid.
#[test]
fn a_truncated_plugin_is_refused_not_a_panic() {
    let (spec, wasm) = passthrough();
    let host = PluginHost::new(HostOptions::default());
    let tiny = b"\0asm\x01\0\0\0\x01\x04\x01\x60\x00\x00\x03\x02\x01\x00\x0a\x64\x01";
    let mut cuts: Vec<&[u8]> = vec![tiny];
    cuts.extend(
        (8..wasm.len())
            .step_by(wasm.len() / 97 + 1)
            .map(|n| &wasm[..n]),
    );
    for bytes in cuts {
        let e = host.load(spec.clone(), bytes).err().expect("refused");
        assert!(
            e.to_string().contains("not a valid"),
            "{} bytes: {e}",
            bytes.len()
        );
    }
}

fn mkfifo(path: &Path) {
    let made = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .unwrap();
    assert!(made.success());
}

/// A FIFO or a link to `/dev/zero` named `*.toml` in `--specs`, and a folder or a device as a
/// motion: each an error saying what it is, at once.
#[test]
fn only_regular_files_are_read() {
    use adverb_core::effects::{Effects, LoadOptions};
    let dir = tempfile::tempdir().unwrap();
    mkfifo(&dir.path().join("fifo.toml"));
    std::os::unix::fs::symlink("/dev/zero", dir.path().join("zero.toml")).unwrap();
    let options = LoadOptions {
        bundled: false,
        spec_dirs: vec![dir.path().to_path_buf()],
        ..LoadOptions::default()
    };
    let (effects, errors) = Effects::load(&options);
    assert!(effects.plugins().is_empty());
    let text: Vec<String> = errors.iter().map(ToString::to_string).collect();
    assert_eq!(text.len(), 2, "{text:?}");
    assert!(
        text[0].contains("fifo.toml: not a regular file (a FIFO)"),
        "{text:?}"
    );
    assert!(
        text[1].contains("zero.toml: not a regular file (a device)"),
        "{text:?}"
    );
    let robot = adverb_core::robot::RobotProfile::khr1();
    let csv = formats::Format::Csv;
    let e = formats::read(dir.path(), csv, &robot)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a regular file (a folder)"), "{e}");
    let e = formats::read(Path::new("/dev/zero"), csv, &robot)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a regular file (a device)"), "{e}");
}

/// Two symlinks to `.` in an AIML folder or a golden folder: the walk ends.
#[test]
fn symlink_loops_are_walked_once() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("a.aiml"),
        "<aiml><category><pattern>HI</pattern><template>Hello</template></category></aiml>",
    )
    .unwrap();
    std::os::unix::fs::symlink(".", dir.path().join("x")).unwrap();
    std::os::unix::fs::symlink(".", dir.path().join("y")).unwrap();
    let files = adverb_dialogue::aiml_files(dir.path()).unwrap();
    assert_eq!(files, vec![dir.path().join("a.aiml")]);
    assert!(
        adverb_core::golden::find_cases(dir.path())
            .unwrap()
            .is_empty()
    );
}

/// A UTF-8 byte-order mark is not part of the first channel's name (it let a 500° neck through
/// unclamped, the joint being unknown).
#[test]
fn a_byte_order_mark_is_not_part_of_the_first_name() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bom.csv");
    std::fs::write(&file, "\u{feff}neck,right_elbow\n500,90\n").unwrap();
    let robot = adverb_core::robot::RobotProfile::khr1();
    let m = formats::read(&file, formats::Format::Csv, &robot)
        .unwrap()
        .motion;
    assert_eq!(m.channels[0].name, "neck");
    let mut clamped = m.clone();
    assert!(robot.clamp(&mut clamped).total() > 0, "the neck is clamped");
}

fn bot(categories: &str) -> adverb_dialogue::Bot {
    let mut bot = adverb_dialogue::Bot::new(Default::default(), 1);
    let text = format!("<aiml>{categories}</aiml>");
    let warnings = bot.add_text(&text, Path::new("t.aiml"));
    assert!(warnings.is_empty(), "{warnings:?}");
    bot
}

/// Twelve `*` then `ZZZ` against a 60-word input (was minutes of backtracking), in a pattern
/// and in a `<condition>` value.
#[test]
fn wildcard_heavy_patterns_match_in_polynomial_time() {
    let stars = ["*"; 12].join(" ");
    let mut b = bot(&format!(
        "<category><pattern>{stars} ZZZ</pattern><template>found</template></category>\
         <category><pattern>*</pattern><template><think><set name=\"v\"><star/></set></think>\
         <condition name=\"v\" value=\"{stars} ZZZ\">found</condition>none</template></category>"
    ));
    let mut session = adverb_dialogue::Session::new("t");
    let input = vec!["word"; 60].join(" ");
    assert_eq!(b.respond(&mut session, &input), "none");
    assert_eq!(b.respond(&mut session, &format!("{input} zzz")), "found");
}

/// A template that calls itself twice (52 s and 6 GB before), and a `<set>` that doubles
/// itself through srai (1 GB): both end with a bounded reply and a warning.
#[test]
fn branching_srai_and_growing_predicates_are_bounded() {
    let mut b = bot(
        "<category><pattern>FORK</pattern><template>a<srai>FORK</srai><srai>FORK</srai></template></category>\
         <category><pattern>GROW</pattern><template><set name=\"v\"><get name=\"v\"/><get name=\"v\"/>ab</set><srai>GROW</srai></template></category>",
    );
    let mut session = adverb_dialogue::Session::new("t");
    let fork = b.respond(&mut session, "fork");
    assert!(fork.starts_with("aaaa") && fork.len() <= adverb_limits::MAX_REPLY_BYTES);
    assert!(
        b.warnings.iter().any(|w| w.contains("<srai> calls")),
        "{:?}",
        b.warnings
    );
    let grow = b.respond(&mut session, "grow");
    assert!(
        grow.len() <= adverb_limits::MAX_REPLY_BYTES,
        "{}",
        grow.len()
    );
    let v = &session.predicates["v"];
    assert!(v.len() <= adverb_limits::MAX_REPLY_BYTES, "{}", v.len());
}

/// An AIML template nested 10,000 elements deep (overflowed the stack at load).
#[test]
fn deeply_nested_aiml_is_refused_at_its_line() {
    let deep = format!(
        "<aiml>\n<category><pattern>OK</pattern><template>fine</template></category>\n\
         <category><pattern>DEEP</pattern><template>{}x{}</template></category></aiml>",
        "<uppercase>".repeat(10_000),
        "</uppercase>".repeat(10_000)
    );
    let mut b = adverb_dialogue::Bot::new(Default::default(), 1);
    let warnings = b.add_text(&deep, Path::new("deep.aiml"));
    let text: Vec<String> = warnings.iter().map(ToString::to_string).collect();
    assert!(
        text.iter()
            .any(|w| w.starts_with("deep.aiml:3:") && w.contains("nested deeper than 200")),
        "{text:?}"
    );
    let mut session = adverb_dialogue::Session::new("t");
    assert_eq!(
        b.respond(&mut session, "ok"),
        "fine",
        "the categories before it are kept"
    );
}
