//! Issue 16's reproductions, each as a test: hostile or damaged inputs, plugins and cache files
//! are errors with a message, never a panic, a hang or runaway memory.

use std::path::Path;

use adverb_core::bundled;
use adverb_core::host::{HostOptions, PluginHost};
use adverb_core::spec::EffectSpec;
use adverb_motion::formats;

fn passthrough() -> (EffectSpec, &'static [u8]) {
    crate::support::bundled_plugin("passthrough")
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
        // The reason after it is the validator's, and differs from cut to cut.
        assert!(
            e.to_string().starts_with(
                "plugin `passthrough`: not a valid adverb:effect plugin (0.2.0 or 0.1.0): "
            ),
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
    let robot = adverb_motion::robot::RobotProfile::khr1();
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
    let robot = adverb_motion::robot::RobotProfile::khr1();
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
    // Within the matching budget (`MAX_MATCH_STEPS`, about 20 ms of work): running out of it
    // would be an empty reply and this warning. `graph`'s unit test bounds the steps tighter.
    assert!(
        !b.warnings.iter().any(|w| w.contains("matching steps")),
        "{:?}",
        b.warnings
    );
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

fn hostile_run(mode: &str, motion: adverb_motion::Motion) -> adverb_core::chain::ChainRun {
    use adverb_core::chain::Chain;
    let effects = crate::support::effects_with_fixtures();
    let words = vec!["hostile".to_string(), format!("mode={mode}")];
    let chain = Chain {
        stages: vec![Chain::stage_from_args(&words, effects).unwrap()],
    };
    chain.run(effects, motion, None)
}

/// A plugin's speed bytes are checked like its samples (200 was accepted, and adverb then
/// refused to read its own output); a 10 MB ANSI-coloured error is cut and made printable.
#[test]
fn plugin_results_and_messages_are_checked() {
    let run = hostile_run("bad-speed", crate::support::small_motion());
    let e = run.failures[0].to_string();
    assert!(
        e.contains("speed byte 200 at frame 0 (the RCB-1 takes 0..=7)"),
        "{e}"
    );
    let run = hostile_run("bad-durations", crate::support::small_motion());
    let e = run.failures[0].to_string();
    assert!(
        e.contains("frame 0 lasts -1 s (outside 0.0001..=100 s)"),
        "{e}"
    );
    let run = hostile_run("shout", crate::support::small_motion());
    let e = run.failures[0].to_string();
    assert!(e.len() < 1200, "{} bytes", e.len());
    assert!(!e.contains('\x1b') && e.contains("bytes in all)"), "{e}");
}

/// The fuel budget grows with the motion but stops at MAX_FUEL (an endless loop on 1e6 x 4
/// samples burned 24 s at 8e10).
#[test]
fn fuel_is_capped() {
    use adverb_core::host::{MAX_FUEL, Sandbox};
    let sandbox = Sandbox::default();
    assert_eq!(sandbox.fuel_for(4_000_000), MAX_FUEL);
    assert!(
        sandbox.fuel_for(24 * 10_000) < MAX_FUEL,
        "ordinary motions keep their budget"
    );
}

/// More distinct plugins than the instance pool has slots, one call each: every call runs (the
/// 65th failed with "maximum concurrent limit of 64 for component instances reached").
#[test]
fn more_plugins_than_pool_slots_all_run() {
    let (spec, wasm) = passthrough();
    let host = PluginHost::new(HostOptions::default());
    let plugins: Vec<_> = (0..70)
        .map(|_| host.load(spec.clone(), wasm).unwrap())
        .collect();
    let params = spec.resolve(Vec::new()).unwrap();
    for (i, plugin) in plugins.iter().enumerate() {
        let mut motion = crate::support::small_motion();
        host.apply(plugin, &params, &mut motion)
            .unwrap_or_else(|e| panic!("plugin {i}: {e}"));
    }
}

/// `--memory-mib` outside 1..=4096 is a usage error (4097 panicked; 0 made every plugin
/// invalid); the library holds any value to that range.
#[test]
fn the_memory_cap_is_validated() {
    for bad in ["0", "4097", "17592186044416"] {
        let o = crate::support::adverb(&["--memory-mib", bad, "effects"]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("--memory-mib") && err.contains("1..=4096"),
            "{err}"
        );
    }
    let mut options = HostOptions::default();
    options.sandbox.memory_bytes = 0;
    let host = PluginHost::new(options);
    let (spec, wasm) = passthrough();
    assert!(host.load(spec, wasm).is_ok());
}

/// Frame rates outside 0.01..=10000 Hz are refused where they are read (1e-300 and 1e-19
/// panicked the player; a BVH frame time of 1e300 too), and by `play --rate-hz`.
#[test]
fn frame_rates_are_bounded() {
    for rate in ["1e-300", "1e-19", "5e-324", "1e9"] {
        let e = adverb_motion::formats::csv::parse(
            &format!("# rate_hz: {rate}\na\n1\n"),
            Path::new("r.csv"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("r.csv:1: expected a frame rate within 0.01..=10000 Hz"),
            "{e}"
        );
    }
    let bvh = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 1e300\n0\n";
    let e = adverb_motion::formats::bvh::parse(bvh, Path::new("r.bvh"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("r.bvh:9: expected a frame rate within"),
        "{e}"
    );
    let o = crate::support::adverb(&[
        "play",
        "motions/wave-right-arm.csv",
        "--port",
        "sim",
        "--rate-hz",
        "1e-19",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("frame rate 1e-19 Hz is outside 0.01..=10000 Hz"),
        "{err}"
    );
}

/// A BVH header's frame count is not trusted for allocation (4611686018427387904 was a
/// "capacity overflow" panic, 1e14 an abort); nesting is bounded and names are unique.
#[test]
fn bvh_headers_and_hierarchies_are_bounded() {
    let head = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\n";
    for frames in ["4611686018427387904", "100000000000000"] {
        let text = format!("{head}Frames: {frames}\nFrame Time: 0.04\n");
        let e = adverb_motion::formats::bvh::parse(&text, Path::new("f.bvh")).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "f.bvh:8: expected at most {} samples, found {frames} frames of 1 channel",
                adverb_limits::MAX_SAMPLES
            )
        );
    }
    let text = format!("{head}Frames: 3000000\nFrame Time: 0.04\n0\n");
    let e = adverb_motion::formats::bvh::parse(&text, Path::new("f.bvh")).unwrap_err();
    assert!(e.to_string().contains("frame 1 of 3000000"), "{e}");
    let mut deep = String::from("HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
    for i in 1..30_000 {
        deep.push_str(&format!(
            "JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n"
        ));
    }
    let e = adverb_motion::formats::bvh::parse(&deep, Path::new("d.bvh")).unwrap_err();
    assert!(
        e.to_string().contains("joints nested at most 200 deep"),
        "{e}"
    );
    let twice = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nJOINT A\n{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.04\n0 0\n";
    let e = adverb_motion::formats::bvh::parse(twice, Path::new("t.bvh")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("t.bvh:6: expected a joint name not used before"),
        "{e}"
    );
}

/// An H2H file whose every slot is 225 moves nothing: an error naming the file, not an empty
/// motion every plugin is then blamed for.
#[test]
fn an_h2h_file_of_unused_slots_is_refused() {
    let robot = adverb_motion::robot::RobotProfile::khr1();
    let row = vec!["225"; robot.slots()].join(",");
    let text = format!("header\n0,0,4,{row}\n");
    let e = adverb_motion::formats::h2h::parse(&text, Path::new("u.csv"), &robot).unwrap_err();
    assert!(e.to_string().contains("moves no joint"), "{e}");
}

/// A spec that reuses a loaded id is refused with both paths, unless overriding is asked for:
/// a valid plugin replaced the bundled effect silently, a broken one removed it, and the later
/// of two specs with one id won.
#[test]
fn a_spec_may_not_shadow_a_loaded_effect_unless_asked() {
    use adverb_core::effects::{Effects, LoadOptions};
    let dir = tempfile::tempdir().unwrap();
    let text = bundled::SPECS
        .iter()
        .find(|(f, _)| *f == "passthrough.toml")
        .unwrap()
        .1;
    std::fs::write(dir.path().join("a.toml"), text).unwrap();
    std::fs::write(dir.path().join("b.toml"), text).unwrap();
    let mut options = LoadOptions {
        spec_dirs: vec![dir.path().to_path_buf()],
        host: HostOptions::default(),
        ..LoadOptions::default()
    };
    let (effects, errors) = Effects::load(&options);
    let text: Vec<String> = errors.iter().map(ToString::to_string).collect();
    assert_eq!(text.len(), 2, "{text:?}");
    assert!(
        text[0].contains("a.toml: effect `passthrough` is already loaded from effect-specs/passthrough.toml; refused (give --allow-override"),
        "{text:?}"
    );
    assert!(
        effects
            .get("passthrough")
            .unwrap()
            .spec()
            .path
            .starts_with("effect-specs")
    );
    options.allow_override = true;
    let (effects, errors) = Effects::load(&options);
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(
        effects.get("passthrough").unwrap().spec().path,
        dir.path().join("b.toml")
    );
}

fn cached_passthrough(cache: &Path) -> (adverb_core::host::Plugin, PluginHost) {
    let (spec, wasm) = passthrough();
    let host = PluginHost::new(HostOptions {
        cache_dir: Some(cache.to_path_buf()),
        ..HostOptions::default()
    });
    assert!(host.cache_refused().is_none(), "{:?}", host.cache_refused());
    (host.load(spec, wasm).unwrap(), host)
}

/// P6: a compiled plugin in the cache with bytes overwritten in its middle (its code) was
/// executed and died of SIGTRAP; now its hash does not match and it is compiled again.
#[test]
fn a_damaged_cache_file_is_recompiled_not_executed() {
    let cache = tempfile::tempdir().unwrap();
    let (cold, _) = cached_passthrough(cache.path());
    assert!(!cold.was_cached());
    let file = std::fs::read_dir(cache.path())
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let mut bytes = std::fs::read(&file).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle..middle + 64].fill(0xCC); // int3, int3, …
    std::fs::write(&file, &bytes).unwrap();
    let (plugin, host) = cached_passthrough(cache.path());
    assert!(!plugin.was_cached(), "the damaged artifact was not used");
    let params = plugin.spec().resolve(Vec::new()).unwrap();
    let mut motion = crate::support::small_motion();
    host.apply(&plugin, &params, &mut motion).unwrap();
    assert_ne!(std::fs::read(&file).unwrap(), bytes, "and it was rewritten");
}

/// The cache folder is made private, and one that others may write is not used (whoever can
/// write it runs native code as this user).
#[test]
fn the_cache_folder_must_be_private() {
    use std::os::unix::fs::PermissionsExt as _;
    let dir = tempfile::tempdir().unwrap();
    let fresh = dir.path().join("new/cache");
    cached_passthrough(&fresh);
    let mode = std::fs::metadata(&fresh).unwrap().permissions().mode();
    assert_eq!(mode & 0o777, 0o700);
    std::fs::set_permissions(&fresh, std::fs::Permissions::from_mode(0o777)).unwrap();
    let host = PluginHost::new(HostOptions {
        cache_dir: Some(fresh.clone()),
        ..HostOptions::default()
    });
    let refused = host.cache_refused().expect("refused").to_string();
    assert!(
        refused.contains("others may write it (mode 777)"),
        "{refused}"
    );
    let (spec, wasm) = passthrough();
    assert!(
        !host.load(spec, wasm).unwrap().was_cached(),
        "compiled without the cache"
    );
}

/// Found by the `csv` fuzzer: a channel named `#…` after the speed column was read, then
/// written first on the header line, where it reads as a comment: adverb refused its own output.
#[test]
fn a_channel_name_may_not_start_a_comment() {
    let e = formats::csv::parse("speed,#x\n4,1\n", Path::new("c.csv")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("c.csv:1: expected a channel name in header column 2"),
        "{e}"
    );
}
