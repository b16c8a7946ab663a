//! The second hardening round's reproductions (issue 32), each as a test: a compile cache swapped
//! under adverb, an address-space limit, summed `.scr` waits.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use adverb_core::host::{HostOptions, PluginHost};

use crate::support::bundled_plugin;

fn host_with_cache(cache: &Path) -> PluginHost {
    PluginHost::new(HostOptions {
        cache_dir: Some(cache.to_path_buf()),
        ..HostOptions::default()
    })
}

fn chmod(path: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).unwrap();
}

/// `DIR/open/cache`: a private cache folder inside one everyone may write, not sticky.
fn cache_in_open_folder(dir: &Path) -> (PathBuf, PathBuf) {
    let open = dir.join("open");
    let cache = open.join("cache");
    std::fs::create_dir_all(&cache).unwrap();
    chmod(&cache, 0o700);
    chmod(&open, 0o777);
    (open, cache)
}

/// The attack's setting: a private cache inside a folder everyone may write and that is not
/// sticky, where anyone may swap the cache folder for their own. Such a cache is not used; one
/// inside a sticky folder (as `/tmp` is) is.
#[test]
fn a_cache_inside_a_folder_others_may_write_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (open, cache) = cache_in_open_folder(dir.path());
    let host = host_with_cache(&cache);
    let refused = host.cache_refused().expect("refused").to_string();
    assert!(
        refused.contains(&format!(
            "others may write the folder above it, {} (mode 777, not sticky)",
            open.canonicalize().unwrap().display()
        )),
        "{refused}"
    );
    let (spec, wasm) = bundled_plugin("passthrough");
    assert!(!host.load(spec.clone(), wasm).unwrap().was_cached());
    assert_eq!(
        std::fs::read_dir(&cache).unwrap().count(),
        0,
        "nothing written"
    );

    chmod(&open, 0o1777);
    let host = host_with_cache(&cache);
    assert!(host.cache_refused().is_none(), "{:?}", host.cache_refused());
    host.load(spec.clone(), wasm).unwrap();
    assert!(
        host_with_cache(&cache)
            .load(spec, wasm)
            .unwrap()
            .was_cached()
    );
}

/// A link where the cache folder or a file in it should be is not followed.
#[test]
fn links_in_the_cache_are_not_followed() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real");
    let (spec, wasm) = bundled_plugin("passthrough");
    host_with_cache(&real).load(spec.clone(), wasm).unwrap();
    // A link given as the cache folder is the user's own choice: resolved once, then used.
    let link = dir.path().join("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    assert!(
        host_with_cache(&link)
            .load(spec.clone(), wasm)
            .unwrap()
            .was_cached()
    );
    // A cache file that is a link (to a file someone else controls) is not read.
    let file = std::fs::read_dir(&real)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let elsewhere = dir.path().join("elsewhere.cwasm");
    std::fs::rename(&file, &elsewhere).unwrap();
    std::os::unix::fs::symlink(&elsewhere, &file).unwrap();
    let plugin = host_with_cache(&real).load(spec, wasm).unwrap();
    assert!(!plugin.was_cached(), "the linked artifact was not used");
}

/// The attack itself: the cache folder swapped (`renameat2(RENAME_EXCHANGE)`, in a loop) with a
/// folder that holds another plugin's artifact under passthrough's name. Whatever folder a run
/// opens, it runs passthrough: a swap after the open changes nothing it reads (the folder is
/// held open), and a wrong artifact is compiled again, not run and not an error.
#[test]
fn a_cache_swapped_while_loading_runs_only_the_right_plugin() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let decoy = dir.path().join("decoy");
    let (passthrough, passthrough_wasm) = bundled_plugin("passthrough");
    let (resample, resample_wasm) = bundled_plugin("resample");
    host_with_cache(&decoy)
        .load(passthrough.clone(), passthrough_wasm)
        .unwrap();
    let name = std::fs::read_dir(&decoy)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .file_name();
    let other = dir.path().join("other");
    host_with_cache(&other)
        .load(resample, resample_wasm)
        .unwrap();
    let resample_file = std::fs::read_dir(&other)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    std::fs::copy(&resample_file, decoy.join(&name)).unwrap();
    std::fs::create_dir(&cache).unwrap();
    chmod(&cache, 0o700);

    let stop = AtomicBool::new(false);
    let mut swaps = 0u64;
    let mut failures = Vec::new();
    std::thread::scope(|s| {
        s.spawn(|| {
            let here = rustix::fs::CWD;
            while !stop.load(Ordering::Relaxed) {
                rustix::fs::renameat_with(
                    here,
                    &cache,
                    here,
                    &decoy,
                    rustix::fs::RenameFlags::EXCHANGE,
                )
                .unwrap();
                swaps += 1;
            }
        });
        // The runs' failures are gathered, not panicked on, so the swapping thread is stopped.
        let input = crate::support::small_motion();
        let runs: Vec<Result<(), String>> = (0..40)
            .map(|run| {
                let host = host_with_cache(&cache);
                let plugin = host
                    .load(passthrough.clone(), passthrough_wasm)
                    .map_err(|e| format!("run {run}: {e}"))?;
                let params = plugin.spec().resolve(Vec::new()).unwrap();
                let mut motion = input.clone();
                host.apply(&plugin, &params, &mut motion)
                    .map_err(|e| format!("run {run}: {e}"))?;
                if motion != input {
                    return Err(format!("run {run} ran another plugin"));
                }
                Ok(())
            })
            .collect();
        stop.store(true, Ordering::Relaxed);
        failures = runs.into_iter().filter_map(Result::err).collect();
    });
    assert!(failures.is_empty(), "{failures:#?}");
    assert!(swaps > 40, "the folders were swapped {swaps} times");
}

/// Under an address-space limit the plugin memory pool cannot be reserved (about 260 GB): every
/// command that loaded effects panicked. Now the pool is skipped with a note, and a chain runs.
#[test]
fn effects_run_under_an_address_space_limit() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let chain = dir.path().join("chain.toml");
    std::fs::write(
        &chain,
        "[[stage]]\neffect = \"kb-interp\"\n\n[[stage]]\neffect = \"waveshape\"\n\n\
         [[stage]]\neffect = \"multires\"\n",
    )
    .unwrap();
    // The attack's own runs: the default sandbox, and the smallest memory cap.
    for memory_mib in ["64", "1"] {
        let o = std::process::Command::new("prlimit")
            .arg(format!("--as={}", 4u64 << 30))
            .arg(env!("CARGO_BIN_EXE_adverb"))
            .args(["apply", "motions/wave-right-arm.csv", "--chain"])
            .arg(&chain)
            .args(["--memory-mib", memory_mib, "--output"])
            .arg(&out)
            .current_dir(crate::support::repo())
            .env("ADVERB_CACHE_DIR", dir.path().join("cache"))
            .env("ADVERB_EFFECTS_DIR", dir.path().join("installed"))
            .output()
            .expect("prlimit (util-linux) runs");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert!(
            err.contains("memories are reserved per instance, not pooled"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        let motion =
            adverb_motion::formats::csv::parse(&std::fs::read_to_string(&out).unwrap(), &out)
                .unwrap();
        assert!(motion.frames() > 17, "{} frames", motion.frames());
    }
}

/// `pos set …` then 100,000 × `wait 100` made one frame of 10^7 s: `apply` wrote a `.csv` and a
/// `.scr` that adverb then refused to read. Now the script itself is refused at the wait that
/// passes the longest frame, and what `apply` writes reads back.
#[test]
fn summed_scr_waits_are_refused_where_they_pass_one_frame() {
    use crate::support::adverb;
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("hold.scr");
    let position = "pos set speed 2 channels 5 0 90 225 225 90 175 180 90 225 225 225 88 115 \
                    115 90 92 225 92 65 65 90 88 225\n";
    std::fs::write(
        &script,
        format!("{position}{}{position}", "wait 100\n".repeat(100_000)),
    )
    .unwrap();
    let out = dir.path().join("out.csv");
    let o = adverb(&[
        "apply",
        script.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("{}:3:", script.display()))
            && err.contains("waits after one position adding up to at most 100 s")
            && err.contains("found 200 s"),
        "{err}"
    );
    assert!(!out.exists());
}

/// The upload form keeps no waits (the boards time each position by the timing model): `apply`
/// reported the motion's 200 s while the file read back as 0.32 s. Now it reports what the file
/// holds, and says why it differs.
#[test]
fn the_upload_form_reports_the_duration_it_reads_back_as() {
    use crate::support::adverb;
    let dir = tempfile::tempdir().unwrap();
    let motion = dir.path().join("slow.csv");
    std::fs::write(&motion, "duration_s,neck\n100,90\n100,180\n").unwrap();
    let out = dir.path().join("slow.scr");
    let o = adverb(&[
        "apply",
        motion.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--scr-upload",
        "3",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // By the timing model at speed 4, the default (`motions/robots/khr1.toml`: 3.6 ms a degree,
    // at least 10 degrees): 10 × 0.0036 for the first position, then 90 × 0.0036 to 180: 0.36 s
    // (speed 3 would give 0.34 s).
    let want = 10.0 * 0.0036 + 90.0 * 0.0036;
    assert!(err.contains(&format!("keyframes, {want:.2} s")), "{err}");
    assert!(err.contains("the upload form keeps no waits"), "{err}");
    let back = adverb(&[
        "apply",
        out.to_str().unwrap(),
        "-o",
        motion.to_str().unwrap(),
    ]);
    let back_err = String::from_utf8_lossy(&back.stderr);
    assert!(
        back_err.contains(&format!("keyframes, {want:.2} s")),
        "{back_err}"
    );
}

/// With the cache refused, `apply` says so once and does not claim that later runs will load
/// from it (it did, right after the refusal).
#[test]
fn a_refused_cache_is_not_promised_to_later_runs() {
    let dir = tempfile::tempdir().unwrap();
    let (_, cache) = cache_in_open_folder(dir.path());
    let out = dir.path().join("out.csv");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args([
            "apply",
            "motions/greet.csv",
            "--effect",
            "passthrough",
            "-o",
        ])
        .arg(&out)
        .current_dir(crate::support::repo())
        .env("ADVERB_CACHE_DIR", &cache)
        .env("ADVERB_EFFECTS_DIR", dir.path().join("installed"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_eq!(
        err.matches("others may write the folder above it").count(),
        1,
        "{err}"
    );
    assert!(err.contains("plugins are compiled without it"), "{err}");
    assert!(
        !err.contains("later runs load them from the cache"),
        "{err}"
    );
}
