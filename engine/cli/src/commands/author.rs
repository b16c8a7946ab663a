//! The plugin author's loop: `adverb new` (a ready plugin crate), `adverb build` (its
//! WebAssembly), and `adverb check --watch` (build and check again on every save).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::{Duration, SystemTime};

use anyhow::{Context, Result, bail};

/// The guest SDK this `adverb` was built from; a plugin made outside the repository depends on
/// it by path.
const SDK: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../plugins/sdk");

/// The toolchain adverb is pinned to (`rust-toolchain.toml`), for a new plugin's own.
const TOOLCHAIN: &str = "1.95.0";

const TARGET: &str = "wasm32-unknown-unknown";

/// The flags adverb's own plugins are built with (`engine/core/build.rs`): SIMD, measured 3-5x
/// faster for these loops, and a 128 KiB shadow stack instead of 1 MiB.
const RUSTFLAGS: [&str; 2] = [
    "-Ctarget-feature=+simd128",
    "-Clink-arg=-zstack-size=131072",
];

const CARGO_TOML: &str = include_str!("../../templates/new/Cargo.toml.in");
const TOOLCHAIN_TOML: &str = include_str!("../../templates/new/rust-toolchain.toml.in");
const SPEC: &str = include_str!("../../templates/new/spec.toml.in");
const LIB_RS: &str = include_str!("../../templates/new/lib.rs.in");
const README: &str = include_str!("../../templates/new/README.md.in");

/// The adverb checkout `dir` is in, if it is in one (a workspace of `plugins/*` with
/// `effect-specs/`).
fn adverb_repo(dir: &Path) -> Option<PathBuf> {
    let dir = dir.canonicalize().ok()?;
    dir.ancestors()
        .find(|d| {
            d.join("effect-specs").is_dir()
                && std::fs::read_to_string(d.join("Cargo.toml"))
                    .is_ok_and(|t| t.contains("\"plugins/*\""))
        })
        .map(Path::to_path_buf)
}

/// `adverb new ID [--dir DIR]`: a plugin crate that builds and passes `adverb check` as made.
/// Inside the adverb repository it is `plugins/ID` (a workspace member the engine's build picks
/// up), its spec `effect-specs/ID.toml` and its cases `tests/golden/ID/`; elsewhere it is one
/// folder (`DIR`, default `./ID`) holding all of them.
pub fn new(id: &str, dir: Option<&Path>) -> Result<ExitCode> {
    if !(id.starts_with(|c: char| c.is_ascii_lowercase())
        && id
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-'))
    {
        bail!(
            "`{id}` is not an effect id: lowercase letters, digits and `-`, starting with a letter"
        );
    }
    if id == "adverb" || id.starts_with("adverb-") {
        bail!(
            "`{id}` is the name of one of adverb's own crates: a plugin crate of that name \
             cannot depend on the SDK (adverb-plugin); pick another id"
        );
    }
    let bundled: Vec<&str> = adverb_core::bundled::SPECS
        .iter()
        .map(|(f, _)| f.trim_end_matches(".toml"))
        .collect();
    if bundled.contains(&id) {
        bail!(
            "`{id}` is a bundled effect (bundled: {}); pick another id",
            bundled.join(", ")
        );
    }
    let crate_name = id;
    let wasm_file = format!("{}.wasm", id.replace('-', "_"));
    let strukt = format!(
        "{}Params",
        id.split('-')
            .map(|w| {
                let mut c = w.chars();
                c.next()
                    .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                    .unwrap_or_default()
            })
            .collect::<String>()
    );
    let name = {
        let words = id.replace('-', " ");
        let mut c = words.chars();
        c.next()
            .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
            .unwrap_or_default()
    };
    let fill = |template: &str, spec_path: &str, wasm: &str| {
        template
            .replace("{{id}}", id)
            .replace("{{crate}}", crate_name)
            .replace("{{Struct}}", &strukt)
            .replace("{{name}}", &name)
            .replace("{{spec_path}}", spec_path)
            .replace("{{wasm}}", wasm)
            .replace("{{sdk}}", SDK)
            .replace("{{toolchain}}", TOOLCHAIN)
    };
    let mut files: Vec<(PathBuf, String)> = Vec::new();
    // `--dir` always makes a crate of its own; without it, inside the repository, a member.
    let repo = dir.is_none().then(|| adverb_repo(Path::new("."))).flatten();
    let (crate_dir, golden, next) = match repo {
        Some(repo) => {
            let crate_dir = repo.join("plugins").join(id);
            let spec_path = format!("../../effect-specs/{id}.toml");
            let manifest = format!(
                "[package]\nname = \"{crate_name}\"\ndescription = \"{name}: an adverb effect.\"\n\
                 version.workspace = true\nedition.workspace = true\nlicense.workspace = true\n\
                 rust-version.workspace = true\n\n[lib]\n# `cdylib` is the WebAssembly module the \
                 engine loads; `rlib` lets native tests call the same code.\n\
                 crate-type = [\"cdylib\", \"rlib\"]\n\n[dependencies]\nadverb-plugin.workspace = true\n"
            );
            files.push((crate_dir.join("Cargo.toml"), manifest));
            files.push((
                crate_dir.join("src/lib.rs"),
                fill(LIB_RS, &spec_path, &wasm_file),
            ));
            files.push((
                repo.join("effect-specs").join(format!("{id}.toml")),
                fill(SPEC, &spec_path, &wasm_file),
            ));
            let next = format!(
                "cargo run -- check effect-specs/{id}.toml   # builds adverb with it, then checks it"
            );
            (crate_dir, repo.join("tests/golden").join(id), next)
        }
        None => {
            let crate_dir = dir.map_or_else(|| PathBuf::from(id), Path::to_path_buf);
            let spec_path = format!("{id}.toml");
            let wasm = format!("target/{TARGET}/release/{wasm_file}");
            files.push((
                crate_dir.join("Cargo.toml"),
                fill(CARGO_TOML, &spec_path, &wasm),
            ));
            files.push((
                crate_dir.join("rust-toolchain.toml"),
                fill(TOOLCHAIN_TOML, &spec_path, &wasm),
            ));
            files.push((crate_dir.join(&spec_path), fill(SPEC, &spec_path, &wasm)));
            files.push((
                crate_dir.join("src/lib.rs"),
                fill(LIB_RS, &spec_path, &wasm),
            ));
            files.push((crate_dir.join("README.md"), fill(README, &spec_path, &wasm)));
            files.push((crate_dir.join(".gitignore"), "/target\n".into()));
            let next = format!(
                "cd {}\nadverb check .           # builds it, then checks it\nadverb check . --watch   # again on every save",
                crate_dir.display()
            );
            (crate_dir.clone(), crate_dir.join("golden"), next)
        }
    };
    let case = |name: &str, input: &str, amount: &str, expected: &str, why: &str| {
        let d = golden.join(name);
        vec![
            (d.join("input.csv"), input.to_string()),
            (
                d.join("chain.toml"),
                format!("[[stage]]\neffect = \"{id}\"\nparams = {{ amount = {amount} }}\n"),
            ),
            (d.join("expected.csv"), expected.to_string()),
            (d.join("SOURCE.md"), format!("# {id} / {name}\n{why}\n")),
        ]
    };
    let wave = "# rate_hz: 20\nneck,left_elbow\n90,90\n100,80\n110,70\n100,80\n90,90\n";
    files.extend(case(
        "identity",
        wave,
        "1.0",
        wave,
        "amount = 1 returns the motion unchanged (the spec's doc), so expected.csv is the input.",
    ));
    files.extend(case(
        "hand-double",
        "# rate_hz: 20\na\n0\n10\n20\n",
        "2.0",
        "# rate_hz: 20\na\n-10\n10\n30\n",
        "Worked by hand: a = [0, 10, 20] has mean 10; 10 + 2 (a - 10) = -10, 10, 30.",
    ));
    if let Some((taken, _)) = files.iter().find(|(p, _)| p.exists()) {
        bail!("{} exists already; nothing was written", taken.display());
    }
    for (path, text) in &files {
        std::fs::create_dir_all(path.parent().expect("files live in folders"))
            .with_context(|| format!("creating {}", path.display()))?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    println!("made `{id}` in {}:", crate_dir.display());
    for (path, _) in &files {
        println!("  {}", path.display());
    }
    println!("next:\n{next}");
    Ok(ExitCode::SUCCESS)
}

/// A plugin crate of its own (not one of the adverb repository's): `dir` holds a Cargo.toml
/// with a `[package]`.
pub fn is_plugin_crate(dir: &Path) -> bool {
    dir.is_dir()
        && adverb_repo(dir).is_none()
        && std::fs::read_to_string(dir.join("Cargo.toml")).is_ok_and(|t| t.contains("[package]"))
}

/// `adverb build [DIR]`: the plugin crate in DIR built to WebAssembly as adverb's own plugins are
/// (release profile of the crate, SIMD, a small stack), so `adverb check` and `--specs` load the
/// new build. Cargo's output shows on stderr; an error says what failed.
pub fn build(dir: &Path) -> Result<ExitCode> {
    build_quietly(dir, false)?;
    Ok(ExitCode::SUCCESS)
}

/// Builds the plugin crate in `dir`; `quiet` keeps cargo's progress off the terminal unless the
/// build fails.
pub fn build_quietly(dir: &Path, quiet: bool) -> Result<()> {
    if let Some(repo) = adverb_repo(dir) {
        bail!(
            "{} is in the adverb repository ({}), whose plugins are built into adverb: \
             `cargo run -- check effect-specs/<id>.toml` rebuilds adverb with them and checks them",
            dir.display(),
            repo.display()
        );
    }
    if !dir.join("Cargo.toml").is_file() {
        bail!(
            "{}: no Cargo.toml; `adverb new ID` makes a plugin crate",
            dir.display()
        );
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(dir)
        .args(["build", "--release", "--target", TARGET])
        .env("CARGO_ENCODED_RUSTFLAGS", RUSTFLAGS.join("\x1f"));
    for var in ["RUSTFLAGS", "CARGO_BUILD_TARGET", "CARGO_TARGET_DIR"] {
        cmd.env_remove(var);
    }
    let output = if quiet {
        cmd.output()
    } else {
        cmd.status().map(|status| std::process::Output {
            status,
            stdout: Vec::new(),
            stderr: Vec::new(),
        })
    }
    .with_context(|| format!("running cargo in {}", dir.display()))?;
    if !output.status.success() {
        let log = String::from_utf8_lossy(&output.stderr);
        bail!(
            "building {} for {TARGET} failed{}",
            dir.display(),
            if log.is_empty() {
                String::new()
            } else {
                format!(":\n{log}")
            }
        );
    }
    Ok(())
}

/// The files under `dir` an edit can change (not `target/`), with when each was modified: a
/// change in this list is a save to act on.
fn snapshot(dir: &Path) -> Vec<(PathBuf, SystemTime)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let name = entry.file_name();
            if name == "target" || name.to_string_lossy().starts_with('.') {
                continue;
            }
            match entry.metadata() {
                Ok(m) if m.is_dir() => stack.push(path),
                Ok(m) => out.push((path, m.modified().unwrap_or(SystemTime::UNIX_EPOCH))),
                Err(_) => {}
            }
        }
    }
    out.sort();
    out
}

/// `adverb check DIR --watch`: builds and checks now, then again after every save under `dir`,
/// printing only the lines that changed since the last run (until Ctrl-C). `run` builds, checks
/// and returns the report's lines.
pub fn watch(dir: &Path, mut run: impl FnMut() -> Vec<String>) -> Result<ExitCode> {
    let mut last: Vec<String> = Vec::new();
    let mut seen = snapshot(dir);
    let mut first = true;
    loop {
        let lines = run();
        if first {
            lines.iter().for_each(|l| println!("{l}"));
            first = false;
        } else {
            let fresh: Vec<&String> = lines.iter().filter(|l| !last.contains(l)).collect();
            if fresh.is_empty() {
                println!("  (no change in the results)");
            }
            fresh.iter().for_each(|l| println!("{l}"));
        }
        println!("watching {} for changes (Ctrl-C to stop)", dir.display());
        last = lines;
        loop {
            std::thread::sleep(Duration::from_millis(300));
            let now = snapshot(dir);
            if now != seen {
                let changed: Vec<String> = now
                    .iter()
                    .filter(|f| !seen.contains(f))
                    .map(|(p, _)| p.strip_prefix(dir).unwrap_or(p).display().to_string())
                    .collect();
                println!("changed: {}", changed.join(", "));
                seen = now;
                break;
            }
        }
    }
}
