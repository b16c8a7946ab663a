//! Chain presets: chains kept by name in the data folder (`<data>/presets/NAME.toml`), each a
//! chain file as `--chain` reads it, so a preset is as portable as any chain file. `adverb
//! preset` saves, lists, shows, renames and deletes them; `--chain NAME` runs one.

use std::path::{Path, PathBuf};

use crate::Value;
use crate::chain::Chain;
use crate::effects::Effects;
use crate::spec::ParamKind;
use adverb_motion::config::{ConfigError, DidYouMean};

/// What went wrong with a preset.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PresetError {
    /// A name that is not a preset name.
    #[error(
        "`{name}` is not a preset name: {why} (letters, digits, `-`, `_` and `.`, at most \
         {}, not starting with `.`)",
        adverb_limits::MAX_NAME_CHARS
    )]
    BadName { name: String, why: &'static str },
    /// No preset of that name.
    #[error("no preset `{name}` in {} ({suggestion}saved: {known})", dir.display())]
    NotFound {
        name: String,
        dir: PathBuf,
        suggestion: DidYouMean,
        /// The saved ones, comma-separated, or `none`.
        known: String,
    },
    /// Saving or renaming over a preset that exists.
    #[error("a preset `{name}` exists already ({}); pass --force to replace it", path.display())]
    Exists { name: String, path: PathBuf },
    /// The folder or a file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The preset's file is not a chain the loaded effects can run.
    #[error(transparent)]
    Chain(#[from] Box<ConfigError>),
}

/// The presets folder of a data folder.
#[derive(Debug, Clone)]
pub struct Presets {
    dir: PathBuf,
}

impl Presets {
    /// The presets of the data folder `data` (`data/presets`; made when the first is saved).
    pub fn in_data(data: &Path) -> Presets {
        Presets {
            dir: data.join("presets"),
        }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The saved presets' names, sorted.
    pub fn list(&self) -> Result<Vec<String>, PresetError> {
        let entries = match std::fs::read_dir(&self.dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(source) => {
                return Err(PresetError::Io {
                    path: self.dir.clone(),
                    source,
                });
            }
        };
        let mut names: Vec<String> = entries
            .flatten()
            .filter_map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                let stem = name.strip_suffix(".toml")?.to_string();
                (check_name(&stem).is_ok() && e.path().is_file()).then_some(stem)
            })
            .collect();
        names.sort();
        Ok(names)
    }

    /// Where preset `name` is (whether or not it exists); the name is checked.
    pub fn path(&self, name: &str) -> Result<PathBuf, PresetError> {
        check_name(name)?;
        Ok(self.dir.join(format!("{name}.toml")))
    }

    /// Saves `chain` as preset `name` ([`adverb_limits::write_atomic`]: a crash leaves the old
    /// one or the new one); refuses to replace one unless `replace`. Returns its path.
    pub fn save(
        &self,
        name: &str,
        chain: &Chain,
        effects: &Effects,
        replace: bool,
    ) -> Result<PathBuf, PresetError> {
        let path = self.path(name)?;
        if path.exists() && !replace {
            return Err(PresetError::Exists {
                name: name.into(),
                path,
            });
        }
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| PresetError::Io { path, source }
        };
        adverb_limits::private_dir(&self.dir).map_err(io(&self.dir))?;
        let text = format!(
            "# Chain preset `{name}`: `adverb apply --chain {name}` runs it; any `--chain FILE` \
             reads this file.\n\n{}",
            chain_toml(chain, effects)
        );
        adverb_limits::write_atomic(&path, text.as_bytes(), false).map_err(io(&path))?;
        Ok(path)
    }

    /// Preset `name`, checked against the loaded effects.
    pub fn load(&self, name: &str, effects: &Effects) -> Result<Chain, PresetError> {
        let path = self.existing(name)?;
        Chain::load(&path, effects).map_err(|e| PresetError::Chain(Box::new(e)))
    }

    /// Renames preset `from` to `to` (refused over an existing one unless `replace`).
    pub fn rename(&self, from: &str, to: &str, replace: bool) -> Result<PathBuf, PresetError> {
        let old = self.existing(from)?;
        let new = self.path(to)?;
        if new.exists() && !replace {
            return Err(PresetError::Exists {
                name: to.into(),
                path: new,
            });
        }
        std::fs::rename(&old, &new).map_err(|source| PresetError::Io {
            path: new.clone(),
            source,
        })?;
        Ok(new)
    }

    /// Deletes preset `name`.
    pub fn delete(&self, name: &str) -> Result<(), PresetError> {
        let path = self.existing(name)?;
        std::fs::remove_file(&path).map_err(|source| PresetError::Io { path, source })
    }

    /// The path of preset `name`, which must exist (else the saved ones, and the nearest).
    pub fn existing(&self, name: &str) -> Result<PathBuf, PresetError> {
        let path = self.path(name)?;
        if path.is_file() {
            return Ok(path);
        }
        let known = self.list()?;
        Err(PresetError::NotFound {
            name: name.into(),
            dir: self.dir.clone(),
            suggestion: DidYouMean::among(name, known.iter().map(String::as_str)),
            known: match known.is_empty() {
                true => "none".into(),
                false => known.join(", "),
            },
        })
    }
}

/// Is `name` a preset name ([`adverb_limits::plain_name`])?
fn check_name(name: &str) -> Result<(), PresetError> {
    adverb_limits::plain_name(name).map_err(|why| PresetError::BadName {
        name: name.into(),
        why,
    })
}

/// `chain` as a chain file (`[[stage]]` tables, each parameter as its spec writes it: points as
/// `[[x, y], …]`), which [`Chain::parse`] reads back as the same chain.
pub fn chain_toml(chain: &Chain, effects: &Effects) -> String {
    let mut out = String::new();
    for stage in &chain.stages {
        let spec = effects.spec(&stage.effect);
        out.push_str(&format!("[[stage]]\neffect = {:?}\n", stage.effect));
        let params: Vec<String> = stage
            .params
            .iter()
            .map(|(k, v)| {
                let kind = spec.and_then(|s| s.param(k)).map(|p| &p.kind);
                format!("{k} = {}", toml_value(v, kind))
            })
            .collect();
        if !params.is_empty() {
            out.push_str(&format!("params = {{ {} }}\n", params.join(", ")));
        }
        out.push('\n');
    }
    out
}

/// One value in TOML: a float always with a point (so it reads back a float), points as pairs.
fn toml_value(v: &Value, kind: Option<&ParamKind>) -> String {
    let number = |x: f64| {
        let x = (x * 1e9).round() / 1e9;
        match x.fract() == 0.0 && x.abs() < 1e15 {
            true => format!("{x:.1}"),
            false => format!("{x}"),
        }
    };
    match (v, kind) {
        (Value::FloatList(flat), Some(ParamKind::Points { .. })) => {
            let pairs: Vec<String> = flat
                .chunks(2)
                .map(|p| {
                    format!(
                        "[{}, {}]",
                        number(p[0]),
                        number(p.get(1).copied().unwrap_or(0.0))
                    )
                })
                .collect();
            format!("[{}]", pairs.join(", "))
        }
        (Value::FloatList(xs), _) => {
            let xs: Vec<String> = xs.iter().map(|&x| number(x)).collect();
            format!("[{}]", xs.join(", "))
        }
        (Value::Float(x), _) => number(*x),
        (Value::Int(i), _) => i.to_string(),
        (Value::Bool(b), _) => b.to_string(),
        (Value::Text(t), _) => toml::Value::String(t.clone()).to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_plain_file_names() {
        for good in ["happy", "tired-2", "A_b.c"] {
            assert!(check_name(good).is_ok(), "{good}");
        }
        for (bad, why) in [
            ("", "it is empty"),
            (".hidden", "it starts with `.`"),
            ("../up", "it starts with `.`"),
            ("a/b", "it holds a character other than these"),
            ("two words", "it holds a character other than these"),
        ] {
            match check_name(bad) {
                Err(PresetError::BadName { why: w, .. }) => assert_eq!(w, why, "{bad}"),
                other => panic!("{bad}: {other:?}"),
            }
        }
        assert!(check_name(&"x".repeat(adverb_limits::MAX_NAME_CHARS + 1)).is_err());
    }

    #[test]
    fn values_are_written_as_they_read_back() {
        let points = ParamKind::Points {
            x: (0.0, 1.0),
            y: (0.0, 1.0),
            min_len: 0,
            max_len: 8,
        };
        assert_eq!(
            toml_value(&Value::FloatList(vec![0.0, 0.0, 0.5, 0.75]), Some(&points)),
            "[[0.0, 0.0], [0.5, 0.75]]"
        );
        assert_eq!(
            toml_value(&Value::FloatList(vec![1.0, 1.5]), None),
            "[1.0, 1.5]"
        );
        // A whole float keeps its point, so it reads back a float; noise from sums is rounded.
        assert_eq!(toml_value(&Value::Float(2.0), None), "2.0");
        assert_eq!(toml_value(&Value::Float(0.1 + 0.2), None), "0.3");
        assert_eq!(toml_value(&Value::Int(3), None), "3");
        assert_eq!(
            toml_value(&Value::Text("a \"b\"".into()), None),
            r#"'a "b"'"#
        );
    }

    #[test]
    fn a_missing_folder_lists_nothing_and_a_missing_preset_lists_the_saved() {
        let dir = tempfile::tempdir().unwrap();
        let presets = Presets::in_data(dir.path());
        assert!(presets.list().unwrap().is_empty());
        std::fs::create_dir_all(presets.dir()).unwrap();
        std::fs::write(presets.dir().join("happy.toml"), "").unwrap();
        std::fs::write(presets.dir().join(".happy.toml.1.tmp"), "").unwrap();
        std::fs::write(presets.dir().join("notes.txt"), "").unwrap();
        assert_eq!(presets.list().unwrap(), ["happy"]);
        let e = presets.existing("hapy").unwrap_err().to_string();
        assert!(
            e.contains("no preset `hapy`") && e.contains("did you mean `happy`? saved: happy"),
            "{e}"
        );
        presets.delete("happy").unwrap();
        assert!(presets.existing("happy").is_err());
    }
}
