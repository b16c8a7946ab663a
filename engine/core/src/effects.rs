//! The effect registry: every spec found (the bundled `effect-specs/`, the installed effects'
//! folder, and any folders given), each with its plugin loaded and checked, and where it came
//! from ([`Origin`]). A chain runs on it (`chain::Chain::run`).

use std::path::{Path, PathBuf};

use crate::bundled;
use crate::host::{
    CacheRefused, HostOptions, NoPool, Plugin, PluginError, PluginErrorKind, PluginHost,
};
use crate::spec::EffectSpec;
use adverb_motion::config::ConfigError;

/// Where to find effects.
#[derive(Debug, Clone)]
pub struct LoadOptions {
    /// Load the specs and plugins built into adverb.
    pub bundled: bool,
    /// The folder of installed effects (`adverb install`): each folder in it holds one effect's
    /// spec and its wasm. Loaded after the bundled effects, before `spec_dirs`; one may replace a
    /// bundled effect only when its folder holds [`OVERRIDES_BUNDLED`].
    pub installed: Option<PathBuf>,
    /// Extra folders of `*.toml` specs (or single spec files).
    pub spec_dirs: Vec<PathBuf>,
    /// May a spec reuse an id already loaded (a bundled effect's, or another spec's) and
    /// replace it? Refused by default, so a stray file cannot silently take over an effect.
    pub allow_override: bool,
    /// Cache and sandbox settings.
    pub host: HostOptions,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            bundled: true,
            installed: None,
            spec_dirs: Vec::new(),
            allow_override: false,
            host: HostOptions {
                cache_dir: HostOptions::default_cache_dir(),
                ..HostOptions::default()
            },
        }
    }
}

/// The file in an installed effect's folder that lets it replace the bundled effect of its id
/// (`adverb install --allow-override` writes it).
pub const OVERRIDES_BUNDLED: &str = "overrides-bundled";

/// Where a loaded effect came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// Built into adverb.
    Bundled,
    /// Installed (`adverb install`): its folder.
    Installed(PathBuf),
    /// A spec given for this run (`--specs`, or the path `adverb check` checks).
    Given(PathBuf),
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::Bundled => write!(f, "bundled"),
            Origin::Installed(dir) => write!(f, "installed in {}", dir.display()),
            Origin::Given(spec) => write!(f, "from {}", spec.display()),
        }
    }
}

/// An effect that could not be loaded; the others still are.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// Its spec file is malformed.
    #[error(transparent)]
    Spec(#[from] ConfigError),
    /// Its plugin is missing, malformed, or disagrees with the spec.
    #[error(transparent)]
    Plugin(#[from] PluginError),
    /// The compile cache folder is not safe to use; everything still loads, compiled.
    #[error(transparent)]
    Cache(#[from] CacheRefused),
    /// The plugin memory pool could not be reserved; everything still loads and runs.
    #[error(transparent)]
    NoPool(#[from] NoPool),
    /// Its id is already taken and overriding was not allowed.
    #[error(
        "{}: effect `{id}` is already loaded from {}; refused ({remedy})",
        path.display(),
        first.display()
    )]
    Shadows {
        /// The effect id.
        id: String,
        /// The spec that was refused.
        path: PathBuf,
        /// Where the loaded one came from.
        first: PathBuf,
        /// How to let it replace the loaded one.
        remedy: &'static str,
    },
}

impl LoadError {
    /// Whether everything still loaded, only slower (the cache or the memory pool is not used).
    pub fn is_warning(&self) -> bool {
        matches!(self, LoadError::Cache(_) | LoadError::NoPool(_))
    }
}

/// The loaded effects.
pub struct Effects {
    host: PluginHost,
    plugins: Vec<Plugin>,
    /// Where each of `plugins` came from, in the same order.
    origins: Vec<Origin>,
}

impl Effects {
    /// Loads every effect the options name. Effects that fail to load are returned as errors
    /// beside the registry, so one broken plugin does not take the others down.
    pub fn load(options: &LoadOptions) -> (Effects, Vec<LoadError>) {
        let host = PluginHost::new(options.host.clone());
        let mut errors: Vec<LoadError> = host
            .cache_refused()
            .cloned()
            .map(LoadError::from)
            .into_iter()
            .chain(host.no_pool().cloned().map(LoadError::from))
            .collect();
        let mut specs = Specs::default();
        if options.bundled {
            for (file, text) in bundled::SPECS {
                match EffectSpec::parse(text, &Path::new("effect-specs").join(file)) {
                    Ok(spec) => specs.0.push((spec, Origin::Bundled)),
                    Err(e) => errors.push(e.into()),
                }
            }
        }
        for folder in options.installed.iter().flat_map(|d| installed_folders(d)) {
            let overrides = folder.join(OVERRIDES_BUNDLED).exists();
            for file in spec_files(&folder, &mut errors) {
                let origin = Origin::Installed(folder.clone());
                specs.admit(file, origin, overrides, &mut errors);
            }
        }
        for dir in &options.spec_dirs {
            for file in spec_files(dir, &mut errors) {
                let origin = Origin::Given(file.clone());
                specs.admit(file, origin, options.allow_override, &mut errors);
            }
        }
        specs.0.sort_by(|a, b| a.0.id.cmp(&b.0.id));
        let (mut plugins, mut origins) = (Vec::new(), Vec::new());
        for (spec, origin) in specs.0 {
            let dir = match &origin {
                Origin::Bundled => None,
                Origin::Installed(dir) => Some(dir.clone()),
                Origin::Given(file) => file.parent().map(Path::to_path_buf),
            };
            match wasm_bytes(&spec, dir.as_deref()).and_then(|bytes| host.load(spec, &bytes)) {
                Ok(plugin) => {
                    plugins.push(plugin);
                    origins.push(origin);
                }
                Err(e) => errors.push(e.into()),
            }
        }
        (
            Effects {
                host,
                plugins,
                origins,
            },
            errors,
        )
    }

    /// Where the effect with this id came from.
    pub fn origin(&self, id: &str) -> Option<&Origin> {
        let i = self.plugins.iter().position(|p| p.spec().id == id)?;
        self.origins.get(i)
    }

    /// The loaded plugins, by id.
    pub fn plugins(&self) -> &[Plugin] {
        &self.plugins
    }

    /// The plugin with this id.
    pub fn get(&self, id: &str) -> Option<&Plugin> {
        self.plugins.iter().find(|p| p.spec().id == id)
    }

    /// The spec of the effect with this id.
    pub fn spec(&self, id: &str) -> Option<&EffectSpec> {
        self.get(id).map(Plugin::spec)
    }

    /// The loaded ids, comma-separated (for messages).
    pub fn ids(&self) -> String {
        let ids: Vec<&str> = self.plugins.iter().map(|p| p.spec().id.as_str()).collect();
        if ids.is_empty() {
            "none".into()
        } else {
            ids.join(", ")
        }
    }

    /// The host that runs the plugins.
    pub fn host(&self) -> &PluginHost {
        &self.host
    }
}

/// The specs found so far, each with where it came from.
#[derive(Default)]
struct Specs(Vec<(EffectSpec, Origin)>);

impl Specs {
    /// Adds the spec in `file`, replacing a loaded one of its id only when `may_replace`.
    fn admit(
        &mut self,
        file: PathBuf,
        origin: Origin,
        may_replace: bool,
        errors: &mut Vec<LoadError>,
    ) {
        let spec = match EffectSpec::load(&file) {
            Ok(spec) => spec,
            Err(e) => return errors.push(e.into()),
        };
        if let Some((taken, _)) = self.0.iter().find(|(s, _)| s.id == spec.id)
            && !may_replace
        {
            let remedy = match origin {
                Origin::Installed(_) => {
                    "installed without --allow-override: `adverb install --allow-override` it again"
                }
                _ => "give --allow-override to replace it",
            };
            return errors.push(LoadError::Shadows {
                id: spec.id.clone(),
                path: file,
                first: taken.path.clone(),
                remedy,
            });
        }
        self.0.retain(|(s, _)| s.id != spec.id);
        self.0.push((spec, origin));
    }
}

/// The folders of installed effects in `dir`, sorted; none when it does not exist yet. A hidden
/// folder (an install being written) is not one.
pub fn installed_folders(dir: &Path) -> Vec<PathBuf> {
    let mut folders: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    folders.sort();
    folders
}

/// The `*.toml` files in a folder, sorted; or the path itself when it is a file.
fn spec_files(dir: &Path, errors: &mut Vec<LoadError>) -> Vec<PathBuf> {
    if dir.is_file() {
        return vec![dir.to_path_buf()];
    }
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) => {
            errors.push(ConfigError::new(dir, None, e).into());
            return Vec::new();
        }
    };
    // A plugin crate's folder holds its spec beside cargo's own files, which are not specs.
    const NOT_SPECS: [&str; 2] = ["Cargo.toml", "rust-toolchain.toml"];
    let mut files: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter(|p| {
            !p.file_name()
                .is_some_and(|n| NOT_SPECS.iter().any(|x| n == *x))
        })
        .collect();
    files.sort();
    files
}

/// The spec's wasm: the file beside the spec if there is one, else the built-in plugin of
/// that file name.
fn wasm_bytes(spec: &EffectSpec, spec_dir: Option<&Path>) -> Result<Vec<u8>, PluginError> {
    if let Some(dir) = spec_dir {
        let path = dir.join(&spec.wasm);
        if path.exists() {
            return adverb_limits::read(&path, adverb_limits::MAX_WASM_BYTES).map_err(|e| {
                PluginError {
                    plugin: spec.id.clone(),
                    kind: PluginErrorKind::Read {
                        path: path.display().to_string(),
                        message: e.to_string(),
                    },
                }
            });
        }
    }
    let name = Path::new(&spec.wasm)
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    match bundled::PLUGINS.iter().find(|(file, _)| *file == name) {
        Some((_, bytes)) => Ok(bytes.to_vec()),
        None => {
            let looked = spec_dir
                .map(|d| d.join(&spec.wasm).display().to_string())
                .unwrap_or_else(|| spec.wasm.clone());
            Err(PluginError {
                plugin: spec.id.clone(),
                kind: PluginErrorKind::Read {
                    path: looked,
                    message: "no such file, and no built-in plugin of that name".into(),
                },
            })
        }
    }
}
