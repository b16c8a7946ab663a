//! Loading plugins: the spec must agree with the spec stamped into the plugin, the compile
//! cache makes a warm start skip compilation, and bad wasm is an error, not a crash.

use std::fs;

use adverb_core::effects::{Effects, LoadError, LoadOptions};
use adverb_core::host::{HostOptions, PluginErrorKind, PluginHost};
use adverb_core::spec::EffectSpec;

use crate::support::repo;

/// The hostile fixture's spec, for a copy in another folder: its wasm path (relative to
/// `tests/fixtures/specs/`) made absolute.
fn hostile_spec_text() -> String {
    let text = fs::read_to_string(repo().join("tests/fixtures/specs/hostile.toml")).unwrap();
    let built = repo().join("target/plugin-build");
    text.replace("../../../target/plugin-build", &built.display().to_string())
}

fn load_dir(dir: &std::path::Path, cache: Option<std::path::PathBuf>) -> (Effects, Vec<LoadError>) {
    let options = LoadOptions {
        bundled: false,
        installed: None,
        spec_dirs: vec![dir.to_path_buf()],
        allow_override: false,
        host: HostOptions {
            cache_dir: cache,
            ..HostOptions::default()
        },
    };
    Effects::load(&options)
}

#[test]
fn a_spec_that_disagrees_with_the_plugin_is_refused_with_what_to_rebuild() {
    let dir = tempfile::tempdir().unwrap();
    let changed = hostile_spec_text().replace("default = \"ok\"", "default = \"nan\"");
    fs::write(dir.path().join("hostile.toml"), changed).unwrap();
    let (effects, errors) = load_dir(dir.path(), None);
    assert!(effects.get("hostile").is_none());
    let [LoadError::Plugin(e)] = errors.as_slice() else {
        panic!("{errors:?}")
    };
    let PluginErrorKind::SpecMismatch { differences, .. } = &e.kind else {
        panic!("{e}")
    };
    assert_eq!(
        differences,
        &["parameter `mode` defaults to nan here but ok in the plugin"]
    );
    assert!(e.to_string().contains("Rebuild the plugin"), "{e}");
}

#[test]
fn a_missing_wasm_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("x.toml"),
        hostile_spec_text().replace("hostile.wasm", "nowhere.wasm"),
    )
    .unwrap();
    let (_, errors) = load_dir(dir.path(), None);
    let text = errors[0].to_string();
    assert!(
        text.contains("nowhere.wasm") && text.contains("no such file"),
        "{text}"
    );
}

#[test]
fn a_broken_spec_does_not_stop_the_others() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("broken.toml"),
        "id = \"broken\"\nname = 3\n",
    )
    .unwrap();
    fs::write(dir.path().join("hostile.toml"), hostile_spec_text()).unwrap();
    let (effects, errors) = load_dir(dir.path(), None);
    assert!(effects.get("hostile").is_some());
    assert_eq!(errors.len(), 1);
    assert!(
        errors[0].to_string().contains("broken.toml:2"),
        "{}",
        errors[0]
    );
}

#[test]
fn bad_wasm_is_an_error() {
    let host = PluginHost::new(HostOptions::default());
    let spec =
        EffectSpec::parse(&hostile_spec_text(), std::path::Path::new("hostile.toml")).unwrap();
    for (bytes, needle) in [
        (&b"not wasm at all"[..], "not a WebAssembly file"),
        // A valid core module with no adverb-plugin type information in it.
        (&[0, b'a', b's', b'm', 1, 0, 0, 0][..], "no export `apply`"),
    ] {
        let e = host.load(spec.clone(), bytes).err().expect("refused");
        assert!(e.to_string().contains(needle), "{e}");
    }
}

#[test]
fn the_compile_cache_serves_a_warm_start_and_survives_corruption() {
    let cache = tempfile::tempdir().unwrap();
    let specs = repo().join("tests/fixtures/specs");
    let (cold, errors) = load_dir(&specs, Some(cache.path().to_path_buf()));
    assert!(errors.is_empty(), "{errors:?}");
    assert!(!cold.get("hostile").unwrap().was_cached());
    let files: Vec<_> = fs::read_dir(cache.path())
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    assert_eq!(files.len(), 1, "one artifact: {files:?}");

    let (warm, _) = load_dir(&specs, Some(cache.path().to_path_buf()));
    assert!(warm.get("hostile").unwrap().was_cached());

    fs::write(&files[0], b"garbage").unwrap();
    let (recovered, errors) = load_dir(&specs, Some(cache.path().to_path_buf()));
    assert!(errors.is_empty(), "{errors:?}");
    assert!(
        !recovered.get("hostile").unwrap().was_cached(),
        "a corrupt artifact is recompiled"
    );
    assert!(fs::read(&files[0]).unwrap().len() > 1000, "and rewritten");
}

/// A plugin built against contract 0.1.0 (motions without durations, no imports: the kb-interp
/// of commit f7142ad, kept as `tests/fixtures/v0.1-plugin/`) still loads and runs. Its output
/// is the 0.2 kb-interp's, and the host gives each output frame the duration of the input
/// frame at the same relative place, so a slow keyframe stays slow.
#[test]
fn a_v0_1_plugin_still_loads_and_keeps_the_timing() {
    use adverb_core::Value;
    use adverb_motion::{Channel, Motion};
    let host = PluginHost::new(HostOptions::default());
    let dir = repo().join("tests/fixtures/v0.1-plugin");
    let spec = EffectSpec::load(&dir.join("kb-interp.toml")).unwrap();
    assert_eq!(spec.api, "0.1.0");
    let wasm = fs::read(dir.join("kb_interp.wasm")).unwrap();
    let old = host.load(spec.clone(), &wasm).unwrap();
    let params = spec.resolve([("steps", Value::Int(1))]).unwrap();
    let mut motion = Motion::new(4.0, vec![Channel::new("neck", vec![90.0, 120.0, 60.0])]);
    motion.speed = Some(vec![4, 6, 3]);
    motion.durations = Some(vec![0.2, 0.6, 0.3]);
    let mut out = motion.clone();
    host.apply(&old, &params, &mut out).unwrap();
    assert_eq!(out.frames(), 5);
    // Output frame j of 5 takes input frame round(j / 4 * 2): 0, 1 (0.5 rounds up), 1, 2, 2.
    assert_eq!(out.durations, Some(vec![0.2, 0.6, 0.6, 0.3, 0.3]));

    let effects = crate::support::effects_with_fixtures();
    let new = effects.get("kb-interp").unwrap();
    let mut current = motion.clone();
    effects.host().apply(new, &params, &mut current).unwrap();
    assert_eq!(
        current.channels, out.channels,
        "the same effect in both contracts"
    );
    // The 0.2 plugin knows where its keyframes are: the in-between on the way to the slow
    // keyframe lasts as long as it does.
    assert_eq!(current.durations, Some(vec![0.2, 0.6, 0.6, 0.3, 0.3]));
}
