//! `adverb install` and `adverb uninstall`: an effect of the user's own, loaded by every command
//! after the bundled ones, without `--specs` (as Blender installs an add-on once).
//!
//! An installed effect is one folder, `<installed dir>/<id>/`, holding its spec (its `wasm` key
//! rewritten to the file beside it) and its wasm; `installed-from` says where it was built.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};

use adverb_core::effects::{OVERRIDES_BUNDLED, Origin};

use super::effects::{EffectOptions, installed_dir};

/// The note in an installed effect's folder saying where it came from.
const INSTALLED_FROM: &str = "installed-from";

/// `adverb install [DIR] [--allow-override]`: builds the plugin crate in `dir` (or takes the
/// spec file or folder of specs `dir` names, with their built wasm), loads it as every command
/// will (so a spec that disagrees with its build is refused here, not later), and copies each of
/// its effects into the installed folder. A bundled id is refused unless `allow_override`; an
/// installed one is replaced.
pub fn install(dir: &Path, options: &EffectOptions) -> Result<ExitCode> {
    let allow_override = options.allow_override();
    if !dir.exists() {
        bail!(
            "{}: no such plugin folder or spec file (`adverb new ID` makes a plugin crate)",
            dir.display()
        );
    }
    if super::author::is_plugin_crate(dir) {
        eprintln!(
            "building {} for wasm32 (cargo, quietly unless it fails)…",
            dir.display()
        );
        super::author::build_quietly(dir, true)?;
    }
    let effects = options.load_with(&[dir.to_path_buf()], true)?;
    let given: Vec<(&adverb_core::host::Plugin, &Path)> = effects
        .plugins()
        .iter()
        .filter_map(|p| match effects.origin(&p.spec().id) {
            Some(Origin::Given(file)) => Some((p, file.as_path())),
            _ => None,
        })
        .collect();
    if given.is_empty() {
        bail!(
            "{}: no effect spec (*.toml beside Cargo.toml, or a spec file) found",
            dir.display()
        );
    }
    let root = installed_dir();
    for (plugin, spec_file) in given {
        let spec = plugin.spec();
        let bundled = adverb_core::bundled::SPECS
            .iter()
            .any(|(f, _)| f.trim_end_matches(".toml") == spec.id);
        if bundled && !allow_override {
            bail!(
                "`{}` is a bundled effect: installing yours would replace it in every command; \
                 give --allow-override to do so, or pick another id",
                spec.id
            );
        }
        let source_dir = spec_file.parent().unwrap_or(Path::new("."));
        let wasm = source_dir.join(&spec.wasm);
        let wasm_name = wasm
            .file_name()
            .with_context(|| format!("{}: `wasm` names no file", spec_file.display()))?;
        let text = std::fs::read_to_string(spec_file)
            .with_context(|| format!("reading {}", spec_file.display()))?;
        let mut doc: toml_edit::DocumentMut = text
            .parse()
            .with_context(|| format!("{} is not TOML", spec_file.display()))?;
        doc["wasm"] = toml_edit::value(wasm_name.to_string_lossy().as_ref());
        // Written beside the folder, then swapped in: a failed install leaves the last one.
        let target = root.join(&spec.id);
        let fresh = root.join(format!(".{}.installing", spec.id));
        let _ = std::fs::remove_dir_all(&fresh);
        std::fs::create_dir_all(&fresh).with_context(|| format!("creating {}", fresh.display()))?;
        let spec_name = format!("{}.toml", spec.id);
        std::fs::write(fresh.join(&spec_name), doc.to_string())
            .with_context(|| format!("writing {}", fresh.join(&spec_name).display()))?;
        std::fs::copy(&wasm, fresh.join(wasm_name))
            .with_context(|| format!("copying {}", wasm.display()))?;
        let from = spec_file
            .canonicalize()
            .unwrap_or_else(|_| spec_file.to_path_buf());
        std::fs::write(fresh.join(INSTALLED_FROM), format!("{}\n", from.display()))?;
        if bundled {
            std::fs::write(
                fresh.join(OVERRIDES_BUNDLED),
                "installed with --allow-override: this effect replaces the bundled one\n",
            )?;
        }
        let replaced = target.exists();
        if replaced {
            std::fs::remove_dir_all(&target)
                .with_context(|| format!("removing the earlier {}", target.display()))?;
        }
        std::fs::rename(&fresh, &target)
            .with_context(|| format!("moving it to {}", target.display()))?;
        println!(
            "{} `{}` {} in {}: every adverb command loads it now (`adverb effects` lists it; \
             `adverb uninstall {}` removes it)",
            if replaced { "replaced" } else { "installed" },
            spec.id,
            plugin.version(),
            target.display(),
            spec.id
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `adverb uninstall ID`: removes an installed effect's folder (never a bundled effect, never a
/// folder `adverb install` did not make).
pub fn uninstall(id: &str) -> Result<ExitCode> {
    let root = installed_dir();
    let folder = root.join(id);
    if !folder.join(INSTALLED_FROM).is_file() {
        let installed = installed_ids(&root);
        bail!(
            "`{id}` is not installed in {} (installed: {})",
            root.display(),
            if installed.is_empty() {
                "none".to_string()
            } else {
                installed.join(", ")
            }
        );
    }
    std::fs::remove_dir_all(&folder).with_context(|| format!("removing {}", folder.display()))?;
    println!("uninstalled `{id}` (removed {})", folder.display());
    Ok(ExitCode::SUCCESS)
}

/// The ids installed in `root`.
fn installed_ids(root: &Path) -> Vec<String> {
    adverb_core::effects::installed_folders(root)
        .into_iter()
        .filter(|p| p.join(INSTALLED_FROM).is_file())
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect()
}
