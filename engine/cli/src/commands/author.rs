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
const README: &str = include_str!("../../templates/new/README.md.in");

/// What a new effect starts from: each builds, passes `adverb check` as made, and shows the SDK
/// helpers its kind of effect needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Template {
    /// Scales each joint's excursion from its mean: the parameters, a loop over channels.
    Gain,
    /// Offsets only the channels a `channels` parameter names (`Motion::pick`).
    Channels,
    /// A one-pole low-pass: state carried from frame to frame, per channel.
    Filter,
    /// A sway over time: frame times from `Motion::start_times`, keyframe durations honoured.
    Time,
}

/// One golden case of a template: folder name, input, parameters, expected output, why.
type Case = (
    &'static str,
    &'static str,
    &'static str,
    &'static str,
    &'static str,
);

/// Two joints, five frames at 20 Hz: the identity cases' input.
const WAVE: &str = "# rate_hz: 20\nneck,left_elbow\n90,90\n100,80\n110,70\n100,80\n90,90\n";

impl Template {
    /// Every template, `gain` (the default) first.
    pub const ALL: [Template; 4] = [
        Template::Gain,
        Template::Channels,
        Template::Filter,
        Template::Time,
    ];

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Template::Gain => "gain",
            Template::Channels => "channels",
            Template::Filter => "filter",
            Template::Time => "time",
        }
    }

    /// One line for `--help`.
    pub fn summary(self) -> &'static str {
        match self {
            Template::Gain => "scale every joint's excursion (parameters, channels, frames)",
            Template::Channels => "act on the channels a `channels` parameter names",
            Template::Filter => "a stateful per-channel filter (one-pole low-pass)",
            Template::Time => "an effect over time, honouring keyframe durations (a sway)",
        }
    }

    fn lib_rs(self) -> &'static str {
        match self {
            Template::Gain => include_str!("../../templates/new/lib-gain.rs.in"),
            Template::Channels => include_str!("../../templates/new/lib-channels.rs.in"),
            Template::Filter => include_str!("../../templates/new/lib-filter.rs.in"),
            Template::Time => include_str!("../../templates/new/lib-time.rs.in"),
        }
    }

    fn reference_py(self) -> &'static str {
        match self {
            Template::Gain => include_str!("../../templates/new/reference-gain.py.in"),
            Template::Channels => include_str!("../../templates/new/reference-channels.py.in"),
            Template::Filter => include_str!("../../templates/new/reference-filter.py.in"),
            Template::Time => include_str!("../../templates/new/reference-time.py.in"),
        }
    }

    /// The spec's description (before "Replace with…"), qualities and `[[param]]` tables.
    fn spec(self) -> (&'static str, &'static str, &'static str) {
        match self {
            Template::Gain => (
                "Scales every joint's excursion from its mean.",
                "\"Exaggeration\"",
                "[[param]]\nid = \"amount\"\ntype = \"float\"\ndefault = 1.0\nmin = 0.0\nmax = 4.0\n\
                 unit = \"x\"\ndoc = \"1 keeps the motion, 2 doubles each joint's range, 0 freezes \
                 each joint at its mean.\"\n",
            ),
            Template::Channels => (
                "Adds an offset to the channels named.",
                "\"Posture\"",
                "[[param]]\nid = \"degrees\"\ntype = \"float\"\ndefault = 0.0\nmin = -90.0\n\
                 max = 90.0\nunit = \"°\"\ndoc = \"Added to every sample of the channels named; 0 \
                 keeps the motion.\"\n\n[[param]]\nid = \"channels\"\ntype = \"text\"\n\
                 default = \"\"\ndoc = \"Comma-separated channel names; empty: all.\"\n",
            ),
            Template::Filter => (
                "Smooths every joint with a one-pole low-pass filter.",
                "\"Sustained\", \"Light\"",
                "[[param]]\nid = \"smoothing\"\ntype = \"float\"\ndefault = 0.0\nmin = 0.0\n\
                 max = 0.99\ndoc = \"How much of the last output each frame keeps: 0 keeps the \
                 motion, near 1 follows it slowly.\"\n",
            ),
            Template::Time => (
                "Adds a sway, a sine over time, to every joint.",
                "\"Free flow\"",
                "[[param]]\nid = \"amplitude\"\ntype = \"float\"\ndefault = 0.0\nmin = 0.0\n\
                 max = 30.0\nunit = \"°\"\ndoc = \"How far the sway goes each way; 0 keeps the \
                 motion.\"\n\n[[param]]\nid = \"period_s\"\ntype = \"float\"\ndefault = 1.0\n\
                 min = 0.1\nmax = 10.0\nunit = \"s\"\ndoc = \"One sway there and back, in \
                 seconds of the motion's own time.\"\n",
            ),
        }
    }

    /// Its golden cases: an identity case, and cases worked by hand.
    fn cases(self) -> Vec<Case> {
        match self {
            Template::Gain => vec![
                (
                    "identity",
                    WAVE,
                    "amount = 1.0",
                    WAVE,
                    "amount = 1 returns the motion unchanged (the spec's doc), so expected.csv is the input.",
                ),
                (
                    "hand-double",
                    "# rate_hz: 20\na\n0\n10\n20\n",
                    "amount = 2.0",
                    "# rate_hz: 20\na\n-10\n10\n30\n",
                    "Worked by hand: a = [0, 10, 20] has mean 10; 10 + 2 (a - 10) = -10, 10, 30.",
                ),
            ],
            Template::Channels => vec![
                (
                    "identity",
                    WAVE,
                    "degrees = 0.0",
                    WAVE,
                    "degrees = 0 adds nothing (the spec's doc), so expected.csv is the input.",
                ),
                (
                    "hand-one-channel",
                    "# rate_hz: 20\nneck,left_elbow\n90,80\n100,70\n",
                    "degrees = 5.0, channels = \"neck\"",
                    "# rate_hz: 20\nneck,left_elbow\n95,80\n105,70\n",
                    "Worked by hand: only neck is named, so neck gains 5° (95, 105) and left_elbow is kept.",
                ),
            ],
            Template::Filter => vec![
                (
                    "identity",
                    WAVE,
                    "smoothing = 0.0",
                    WAVE,
                    "smoothing = 0 keeps none of the last output: y = x, so expected.csv is the input.",
                ),
                (
                    "hand-step",
                    "# rate_hz: 20\na\n0\n10\n10\n10\n",
                    "smoothing = 0.5",
                    "# rate_hz: 20\na\n0\n5\n7.5\n8.75\n",
                    "Worked by hand: y0 = 0; y1 = 0.5·0 + 0.5·10 = 5; y2 = 0.5·5 + 5 = 7.5; y3 = 0.5·7.5 + 5 = 8.75.",
                ),
            ],
            Template::Time => vec![
                (
                    "identity",
                    WAVE,
                    "amplitude = 0.0",
                    WAVE,
                    "amplitude = 0 adds nothing (the spec's doc), so expected.csv is the input.",
                ),
                (
                    "hand-quarters",
                    "# rate_hz: 4\na\n90\n90\n90\n90\n",
                    "amplitude = 10.0, period_s = 1.0",
                    "# rate_hz: 4\na\n90\n100\n90\n80\n",
                    "Worked by hand: at 4 Hz the frames start at 0, 0.25, 0.5, 0.75 s; 10·sin(2π t / 1 s) = 0, 10, 0, -10.",
                ),
                (
                    "hand-keyframe-durations",
                    "a,duration_s\n90,0.25\n90,0.5\n90,0.25\n",
                    "amplitude = 10.0, period_s = 1.0",
                    "a,duration_s\n90,0.25\n100,0.5\n80,0.25\n",
                    "Worked by hand: the keyframes last 0.25, 0.5, 0.25 s, so they start at 0, 0.25, 0.75 s; 10·sin(2π t) = 0, 10, -10. The durations are kept.",
                ),
            ],
        }
    }
}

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
pub fn new(
    id: &str,
    dir: Option<&Path>,
    template: Template,
    effects: &adverb_core::effects::Effects,
) -> Result<ExitCode> {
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
    if let Some(origin) = effects.origin(id) {
        bail!(
            "`{id}` is the id of a loaded effect ({origin}; loaded: {}); pick another id",
            effects.ids()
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
    let (description, qualities, params) = template.spec();
    let fill = |text: &str, spec_path: &str, wasm: &str| {
        text.replace("{{id}}", id)
            .replace("{{crate}}", crate_name)
            .replace("{{Struct}}", &strukt)
            .replace("{{name}}", &name)
            .replace("{{spec_path}}", spec_path)
            .replace("{{wasm}}", wasm)
            .replace("{{sdk}}", SDK)
            .replace("{{toolchain}}", TOOLCHAIN)
            .replace("{{template}}", template.name())
            .replace("{{description}}", description)
            .replace("{{qualities}}", qualities)
            .replace("{{params}}", params)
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
                fill(template.lib_rs(), &spec_path, &wasm_file),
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
            let spec_text = fill(SPEC, &spec_path, &wasm);
            let spec =
                adverb_core::spec::EffectSpec::parse(&spec_text, &crate_dir.join(&spec_path))
                    .expect("every template's spec parses");
            let readme = fill(README, &spec_path, &wasm).replace("{{usage}}", &usage(&spec));
            files.push((
                crate_dir.join("Cargo.toml"),
                fill(CARGO_TOML, &spec_path, &wasm),
            ));
            files.push((
                crate_dir.join("rust-toolchain.toml"),
                fill(TOOLCHAIN_TOML, &spec_path, &wasm),
            ));
            files.push((crate_dir.join(&spec_path), spec_text));
            files.push((
                crate_dir.join("src/lib.rs"),
                fill(template.lib_rs(), &spec_path, &wasm),
            ));
            files.push((
                crate_dir.join("reference.py"),
                fill(template.reference_py(), &spec_path, &wasm),
            ));
            files.push((crate_dir.join("README.md"), readme));
            files.push((crate_dir.join(".gitignore"), "/target\n".into()));
            let next = format!(
                "cd {}\nadverb check .           # builds it, then checks it\n\
                 adverb check . --watch   # again on every save\n\
                 adverb install .         # every command loads it, no --specs",
                crate_dir.display()
            );
            (crate_dir.clone(), crate_dir.join("golden"), next)
        }
    };
    for (case, input, params, expected, why) in template.cases() {
        let d = golden.join(case);
        files.push((d.join("input.csv"), input.to_string()));
        files.push((
            d.join("chain.toml"),
            format!("[[stage]]\neffect = \"{id}\"\nparams = {{ {params} }}\n"),
        ));
        files.push((d.join("expected.csv"), expected.to_string()));
        files.push((d.join("SOURCE.md"), format!("# {id} / {case}\n{why}\n")));
    }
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

/// Where the README's usage block starts and ends: `adverb build` writes it again from the spec.
const USAGE_START: &str =
    "<!-- usage: made from the spec by adverb; `adverb build` writes it again -->";
const USAGE_END: &str = "<!-- /usage -->";

/// The README's usage block for `spec`: a command line with an example value of each
/// parameter, and the parameters' table.
pub fn usage(spec: &adverb_core::spec::EffectSpec) -> String {
    use adverb_core::spec::ParamKind;
    let trim = |x: f64| {
        format!("{:.2}", x)
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    };
    let examples: Vec<String> = spec
        .params
        .iter()
        .filter_map(|p| {
            // Halfway from the default to the far end of the range: a value that changes things.
            let value = match (&p.kind, &p.default) {
                (ParamKind::Float { min, max }, adverb_core::Value::Float(d)) => {
                    let far = if max - d >= d - min { *max } else { *min };
                    trim(d + (far - d) / 2.0)
                }
                (ParamKind::Int { min, max }, adverb_core::Value::Int(d)) => {
                    let far = if max - d >= d - min { *max } else { *min };
                    (d + (far - d) / 2).to_string()
                }
                (ParamKind::Text, adverb_core::Value::Text(t)) if t.is_empty() => return None,
                (kind, value) => kind.show(value),
            };
            Some(format!("{}={value}", p.id))
        })
        .collect();
    let mut rows = String::new();
    for p in &spec.params {
        rows.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            p.id,
            p.kind.name(),
            p.kind.range(),
            p.kind.show(&p.default),
            p.doc
        ));
    }
    let id = &spec.id;
    format!(
        "{USAGE_START}\nOnce installed, every command takes it: `adverb apply motion.csv --effect {id}{}{} -o \
         out.csv`, a chain file's `[[stage]]` with `effect = \"{id}\"`, or a rules file's chain.\n\n\
         | parameter | type | range | default | what it does |\n|---|---|---|---|---|\n{rows}{USAGE_END}",
        if examples.is_empty() { "" } else { " " },
        examples.join(" ")
    )
}

/// Writes the usage block of the README in `dir` again from its spec, when both are there.
fn refresh_readme(dir: &Path) {
    let readme = dir.join("README.md");
    let Ok(text) = std::fs::read_to_string(&readme) else {
        return;
    };
    let (Some(start), Some(end)) = (text.find(USAGE_START), text.find(USAGE_END)) else {
        return;
    };
    let specs: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter(|p| !p.ends_with("Cargo.toml") && !p.ends_with("rust-toolchain.toml"))
        .collect();
    let [spec] = specs.as_slice() else {
        return;
    };
    let Ok(spec) = adverb_core::spec::EffectSpec::load(spec) else {
        return;
    };
    let fresh = format!(
        "{}{}{}",
        &text[..start],
        usage(&spec),
        &text[end + USAGE_END.len()..]
    );
    if fresh != text {
        let _ = std::fs::write(&readme, fresh);
    }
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
    refresh_readme(dir);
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

/// The difference between two snapshots of `dir`, in words: "saved src/lib.rs; new
/// golden/a/input.csv; deleted golden/b/ (4 files)".
fn what_changed(
    dir: &Path,
    before: &[(PathBuf, SystemTime)],
    now: &[(PathBuf, SystemTime)],
) -> String {
    let shown = |p: &Path| p.strip_prefix(dir).unwrap_or(p).display().to_string();
    let had = |list: &[(PathBuf, SystemTime)], p: &Path| list.iter().any(|(q, _)| q == p);
    let saved: Vec<String> = now
        .iter()
        .filter(|f| had(before, &f.0) && !before.contains(f))
        .map(|(p, _)| shown(p))
        .collect();
    let new: Vec<String> = now
        .iter()
        .filter(|(p, _)| !had(before, p))
        .map(|(p, _)| shown(p))
        .collect();
    // A folder gone as a whole (a deleted case) is named once.
    let mut deleted: Vec<String> = Vec::new();
    for (p, _) in before.iter().filter(|(p, _)| !had(now, p)) {
        let gone_folder = p
            .parent()
            .filter(|f| *f != dir && !f.exists())
            .map(|f| format!("{}/", shown(f)));
        let name = gone_folder.unwrap_or_else(|| shown(p));
        if !deleted.contains(&name) {
            deleted.push(name);
        }
    }
    [("saved", saved), ("new", new), ("deleted", deleted)]
        .into_iter()
        .filter(|(_, files)| !files.is_empty())
        .map(|(verb, files)| format!("{verb} {}", files.join(", ")))
        .collect::<Vec<_>>()
        .join("; ")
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
                println!("{}", what_changed(dir, &seen, &now));
                seen = now;
                break;
            }
        }
    }
}
