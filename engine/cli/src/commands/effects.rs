//! Loading the effects (the options every command shares), `adverb effects` and `adverb golden`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;

use adverb_core::effects::{Effects, LoadOptions};
use adverb_core::host::{HostOptions, MAX_MEMORY_MIB};
use adverb_core::{check, golden};
use adverb_motion::robot::RobotProfile;

/// Where effects come from and how they run: options of every command.
#[derive(Args)]
pub struct EffectOptions {
    /// Also load the effect specs (*.toml) in DIR, or the one spec file DIR names. Its `wasm`
    /// path is relative to the spec file. An id already loaded is refused (--allow-override).
    #[arg(long, value_name = "DIR", global = true)]
    specs: Vec<PathBuf>,
    /// Let a --specs spec replace a loaded effect of the same id (a bundled one, or an earlier
    /// spec's); with `install`, let an installed effect replace the bundled one of its id.
    #[arg(long, global = true)]
    allow_override: bool,
    /// Where compiled plugins are cached [default: $ADVERB_CACHE_DIR, else ~/.cache/adverb].
    #[arg(long, value_name = "DIR", global = true)]
    cache_dir: Option<PathBuf>,
    /// Compile plugins every time instead of using the cache.
    #[arg(long, global = true)]
    no_cache: bool,
    /// The memory cap of each plugin call, in MiB (1..=4096).
    #[arg(long, value_name = "MIB", default_value_t = 64, global = true,
          value_parser = clap::value_parser!(u64).range(1..=MAX_MEMORY_MIB as u64))]
    memory_mib: u64,
}

impl EffectOptions {
    /// Whether `--allow-override` was given.
    pub fn allow_override(&self) -> bool {
        self.allow_override
    }

    /// Loads the bundled effects and any `--specs`. An effect that does not load (a missing
    /// `--specs` path, a broken spec or plugin) is an error before anything runs: it was asked
    /// for. A compile cache that cannot be used is only a warning.
    pub fn load(&self) -> Result<Effects> {
        self.load_with(&[], self.allow_override)
    }

    /// [`EffectOptions::load`] with `extra` spec files or folders, which may replace a loaded
    /// effect when `allow_override` (how `check` puts a plugin under test in place of its bundled
    /// build).
    pub fn load_with(&self, extra: &[PathBuf], allow_override: bool) -> Result<Effects> {
        let cache_dir = if self.no_cache {
            None
        } else {
            self.cache_dir
                .clone()
                .or_else(HostOptions::default_cache_dir)
        };
        let mut options = LoadOptions {
            installed: Some(installed_dir()),
            spec_dirs: self.specs.iter().chain(extra).cloned().collect(),
            allow_override,
            ..LoadOptions::default()
        };
        options.host.cache_dir = cache_dir;
        options.host.sandbox.memory_bytes = (self.memory_mib as usize) << 20;
        let started = Instant::now();
        let (effects, errors) = Effects::load(&options);
        let mut failed = Vec::new();
        for e in errors {
            if e.is_warning() {
                eprintln!("warning: {e}");
            } else {
                failed.push(e.to_string());
            }
        }
        if !failed.is_empty() {
            bail!("effects not loaded:\n  {}", failed.join("\n  "));
        }
        let compiled = effects.plugins().iter().filter(|p| !p.was_cached()).count();
        if compiled > 0
            && options.host.cache_dir.is_some()
            && effects.host().cache_refused().is_none()
        {
            eprintln!(
                "compiled {compiled} plugin(s) in {:.1} s; later runs load them from the cache",
                started.elapsed().as_secs_f64()
            );
        }
        Ok(effects)
    }
}

/// Where `adverb install` puts effects, which every command then loads: `$ADVERB_EFFECTS_DIR`,
/// else `effects/` in the data folder.
pub fn installed_dir() -> PathBuf {
    std::env::var_os("ADVERB_EFFECTS_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| adverb_cognition::default_data_dir().join("effects"))
}

/// `adverb effects`: every loaded effect with its parameters and where it came from.
pub fn list(effects: &Effects) {
    for plugin in effects.plugins() {
        let spec = plugin.spec();
        println!("{} {} — {}", spec.id, plugin.version(), spec.name);
        if let Some(origin) = effects.origin(&spec.id) {
            println!("    {origin}");
        }
        println!("    {}", spec.description);
        if !spec.qualities.is_empty() {
            println!("    serves: {}", spec.qualities.join(", "));
        }
        if spec.params.is_empty() {
            println!("    no parameters");
        }
        for p in &spec.params {
            let unit = if p.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", p.unit)
            };
            println!(
                "    {:<14} {:<10} {:<24} default {}{unit}",
                p.id,
                p.kind.name(),
                p.kind.range(),
                p.kind.show(&p.default)
            );
            println!("    {:<14} {}", "", p.doc);
        }
        println!();
    }
}

/// `adverb golden`: every case under `dir`, a PASS/FAIL line each; fails when any case fails.
/// With `write_actual`, a failing case's output (and a plot of it against the expected one) is
/// written to `write_actual/<case>/`.
pub fn golden(dir: &Path, write_actual: Option<&Path>, effects: &Effects) -> Result<ExitCode> {
    if !dir.is_dir() {
        bail!("{}: no such folder of golden cases", dir.display());
    }
    let mut write_errors = Vec::new();
    let summary = golden::run_all(effects, dir, |case| match &case.failure {
        None => println!("PASS {}", case.name),
        Some(failure) => {
            println!("FAIL {}", case.name);
            for line in failure.to_string().lines() {
                println!("     {line}");
            }
            if let (Some(out), golden::CaseFailure::Differs(mismatch)) = (write_actual, failure) {
                match mismatch.write(&out.join(&case.name)) {
                    Ok(paths) => {
                        for p in paths {
                            println!("     wrote {}", p.display());
                        }
                    }
                    Err(e) => write_errors.push(format!("{}: {e}", out.join(&case.name).display())),
                }
            }
        }
    })?;
    if !write_errors.is_empty() {
        bail!(
            "could not write the actual output:\n  {}",
            write_errors.join("\n  ")
        );
    }
    if summary.cases.is_empty() {
        bail!(
            "{}: no golden cases (folders with a chain.toml) found",
            dir.display()
        );
    }
    println!("{} passed, {} failed", summary.passed(), summary.failed());
    Ok(if summary.failed() == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// `adverb check [PATH]… [--watch]`: the generic checks ([`check`]) and the golden cases of every
/// effect whose spec is in PATH (a spec file, a folder of them, or a plugin crate's folder, which
/// is built first), or of every loaded effect. A PATH's spec replaces a loaded effect of the
/// same id. An effect's golden cases are `golden_dir` (or its `<id>/` folder), else `golden/`
/// beside its spec, else `tests/golden/<id>/`. `watch` does it again after every save.
pub fn check(
    paths: &[PathBuf],
    golden_dir: Option<&Path>,
    watch: bool,
    robot: &str,
    options: &EffectOptions,
) -> Result<ExitCode> {
    let robot = RobotProfile::resolve(robot)?;
    if watch {
        let [dir] = paths else {
            bail!("--watch takes one plugin folder (the one `adverb new` made)");
        };
        return super::author::watch(dir, || {
            match check_once(paths, golden_dir, &robot, options) {
                Ok((lines, _)) => lines,
                Err(e) => vec![format!("error: {e:#}")],
            }
        });
    }
    let (lines, failed) = check_once(paths, golden_dir, &robot, options)?;
    lines.iter().for_each(|l| println!("{l}"));
    if failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("error: checks failed: {}", failed.join(", "));
        Ok(ExitCode::FAILURE)
    }
}

/// One run of `check`: the report's lines, and the effects that failed.
fn check_once(
    paths: &[PathBuf],
    golden_dir: Option<&Path>,
    robot: &RobotProfile,
    options: &EffectOptions,
) -> Result<(Vec<String>, Vec<String>)> {
    for p in paths {
        if !p.exists() {
            bail!("{}: no such spec file or folder", p.display());
        }
        if super::author::is_plugin_crate(p) {
            eprintln!(
                "building {} for wasm32 (cargo, quietly unless it fails)…",
                p.display()
            );
            super::author::build_quietly(p, true)?;
        }
    }
    let effects = options.load_with(paths, true)?;
    let chosen: Vec<&adverb_core::host::Plugin> = effects
        .plugins()
        .iter()
        .filter(|plugin| paths.is_empty() || paths.iter().any(|p| holds(p, &plugin.spec().path)))
        .collect();
    if chosen.is_empty() {
        bail!("no effect specs found in {}", shown(paths));
    }
    let motions = check::standard_motions_for(robot);
    let mut failed = Vec::new();
    let mut out = Vec::new();
    for plugin in chosen {
        let spec = plugin.spec();
        out.push(format!("check {} ({})", spec.id, spec.path.display()));
        let report = check::check(&effects, plugin, &motions, robot);
        out.extend(report.to_string().lines().map(|l| format!("  {l}")));
        let mut ok = report.passed();
        match golden_cases(spec, golden_dir) {
            None => {
                ok = false;
                out.push(format!(
                    "  FAIL no golden cases (looked in golden/ beside the spec and tests/golden/{}/): \
                     add one (docs/plugins.md, step 4)",
                    spec.id
                ));
            }
            Some(dir) => {
                let summary = golden::run_all(&effects, &dir, |case| {
                    if let Some(failure) = &case.failure {
                        out.push(format!("  FAIL golden {}", case.name));
                        out.extend(failure.to_string().lines().map(|l| format!("         {l}")));
                    }
                })?;
                let passed = summary.failed() == 0 && !summary.cases.is_empty();
                ok &= passed;
                out.push(format!(
                    "  {} golden {}: {} passed, {} failed",
                    if passed { "ok  " } else { "FAIL" },
                    dir.display(),
                    summary.passed(),
                    summary.failed()
                ));
                match golden::neutral_case(&dir) {
                    Ok(case) => out.push(format!(
                        "  ok   neutral case {}",
                        case.file_name().unwrap_or_default().to_string_lossy()
                    )),
                    Err(reason) => {
                        ok = false;
                        out.push(format!("  FAIL {reason}"));
                    }
                }
            }
        }
        out.push(format!("{} {}", if ok { "PASS" } else { "FAIL" }, spec.id));
        if !ok {
            failed.push(spec.id.clone());
        }
    }
    Ok((out, failed))
}

/// Whether `spec` is `path` or lies in the folder `path`.
fn holds(path: &Path, spec: &Path) -> bool {
    let (Ok(path), Ok(spec)) = (path.canonicalize(), spec.canonicalize()) else {
        return false;
    };
    spec == path || spec.parent() == Some(path.as_path())
}

/// Where an effect's golden cases are, if anywhere.
fn golden_cases(spec: &adverb_core::spec::EffectSpec, given: Option<&Path>) -> Option<PathBuf> {
    let candidates = match given {
        Some(dir) => vec![dir.join(&spec.id), dir.to_path_buf()],
        None => vec![
            spec.path.parent().unwrap_or(Path::new(".")).join("golden"),
            Path::new("tests/golden").join(&spec.id),
        ],
    };
    candidates
        .into_iter()
        .find(|d| golden::find_cases(d).is_ok_and(|c| !c.is_empty()))
}

fn shown(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Runs the author's reference (`effect(samples, times, params, names)` in a Python file, NumPy
/// arrays of frames × channels) over a case's input: `adverb golden --from-python` (see
/// docs/plugins.md). It reads JSON on stdin and writes JSON on stdout; adverb does the CSV.
const PYTHON_DRIVER: &str = r#"
import importlib.util, json, sys
import numpy as np
spec = importlib.util.spec_from_file_location("reference", sys.argv[1])
reference = importlib.util.module_from_spec(spec)
spec.loader.exec_module(reference)
job = json.load(sys.stdin)
samples = np.array(job["samples"], dtype=np.float64).reshape(len(job["times"]), len(job["names"]))
out = np.asarray(reference.effect(samples, np.array(job["times"], dtype=np.float64), job["params"], job["names"]), dtype=np.float64)
if out.shape != samples.shape:
    sys.exit(f"effect returned shape {out.shape}, expected {samples.shape} (frames x channels)")
if not np.all(np.isfinite(out)):
    sys.exit("effect returned NaN or infinity")
json.dump(out.tolist(), sys.stdout)
"#;

/// `adverb golden DIR --from-python SCRIPT`: each case's `expected.csv` worked by the author's
/// NumPy reference from its `input.csv` and the parameters of its one-stage `chain.toml` (the
/// spec's defaults filled in), so the expected numbers do not come from the plugin. Cases that
/// expect an error, or chain more than one stage, are left as they are, and said so.
pub fn expect_from_python(dir: &Path, script: &Path, effects: &Effects) -> Result<()> {
    if !script.is_file() {
        bail!("{}: no such reference script", script.display());
    }
    let python = std::env::var_os("ADVERB_PYTHON").unwrap_or_else(|| "python3".into());
    for case in golden::find_cases(dir)? {
        let shown = case.display();
        let (chain, expects_error) =
            golden::case_chain(effects, &case).map_err(|e| anyhow::anyhow!("{shown}: {e}"))?;
        let [stage] = chain.stages.as_slice() else {
            println!(
                "kept {shown}: {} stages, and a reference works one effect",
                chain.stages.len()
            );
            continue;
        };
        if expects_error {
            println!("kept {shown}: it expects an error, not an output");
            continue;
        }
        let input = golden::read_csv(&case.join("input.csv"))?;
        let params = stage
            .params_for(&input, None)
            .map_err(|e| anyhow::anyhow!("{shown}: {e}"))?;
        let params: serde_json::Map<String, serde_json::Value> = params
            .iter()
            .map(|(name, value)| (name.to_string(), json_value(value)))
            .collect();
        let frames = input.frames();
        let samples: Vec<f32> = (0..frames)
            .flat_map(|i| input.channels.iter().map(move |c| c.samples[i]))
            .collect();
        let job = serde_json::json!({
            "names": input.channels.iter().map(|c| &c.name).collect::<Vec<_>>(),
            "times": input.start_times(),
            "samples": samples,
            "params": params,
        });
        let mut child = std::process::Command::new(&python)
            .arg("-c")
            .arg(PYTHON_DRIVER)
            .arg(script)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .spawn()
            .with_context(|| {
                format!(
                    "running {} (Python 3 with NumPy; $ADVERB_PYTHON names another)",
                    python.to_string_lossy()
                )
            })?;
        let mut stdin = child.stdin.take().expect("piped");
        std::io::Write::write_all(&mut stdin, job.to_string().as_bytes())?;
        drop(stdin);
        let output = child.wait_with_output()?;
        if !output.status.success() {
            bail!(
                "{shown}: {} failed (its error is above; NumPy missing? `pip install numpy`)",
                script.display()
            );
        }
        let rows: Vec<Vec<f64>> = serde_json::from_slice(&output.stdout)
            .with_context(|| format!("{shown}: the reference's output is not frames x channels"))?;
        let mut expected = input.clone();
        for (k, channel) in expected.channels.iter_mut().enumerate() {
            channel.samples = rows.iter().map(|row| row[k] as f32).collect();
        }
        let path = case.join("expected.csv");
        std::fs::write(&path, adverb_motion::formats::csv::write(&expected))
            .with_context(|| format!("writing {}", path.display()))?;
        let name = script.file_name().unwrap_or_default().to_string_lossy();
        let source = std::fs::read_to_string(case.join("SOURCE.md")).unwrap_or_default();
        if !source.contains(name.as_ref()) {
            std::fs::write(
                case.join("SOURCE.md"),
                format!(
                    "{source}{}expected.csv computed by {name} (NumPy, independent of the plugin) \
                     from input.csv and chain.toml: `adverb golden --from-python {name}`.\n",
                    if source.is_empty() || source.ends_with('\n') {
                        ""
                    } else {
                        "\n"
                    }
                ),
            )?;
        }
        println!("wrote {} (from {name})", path.display());
    }
    Ok(())
}

/// A parameter value as JSON, for a reference script.
fn json_value(value: &adverb_core::Value) -> serde_json::Value {
    use adverb_core::Value;
    match value {
        Value::Float(x) => serde_json::json!(x),
        Value::Int(x) => serde_json::json!(x),
        Value::Bool(x) => serde_json::json!(x),
        Value::Text(x) => serde_json::json!(x),
        Value::FloatList(x) => serde_json::json!(x),
    }
}
