//! `adverb preset`: chains kept by name in the data folder (`adverb_core::presets`).

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Subcommand;

use adverb_core::chain::Chain;
use adverb_core::effects::Effects;
use adverb_core::presets::{Presets, chain_toml};

/// `adverb preset …`
#[derive(Subcommand)]
pub enum PresetCommand {
    /// Save a chain under a name: a chain file's stages, then any --effect stages.
    Save {
        /// The preset's name (letters, digits, `-`, `_`, `.`).
        name: String,
        /// A chain file (or another preset's name) to start from.
        #[arg(long, value_name = "FILE|NAME")]
        chain: Option<String>,
        #[command(flatten)]
        effects: super::motion::EffectStages,
        /// Replace a preset of that name.
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        data: DataArg,
    },
    /// The saved presets, one a line.
    List {
        #[command(flatten)]
        data: DataArg,
    },
    /// A preset's chain file.
    Show {
        name: String,
        #[command(flatten)]
        data: DataArg,
    },
    /// Rename a preset.
    Rename {
        from: String,
        to: String,
        /// Replace a preset called TO.
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        data: DataArg,
    },
    /// Delete a preset.
    Delete {
        name: String,
        #[command(flatten)]
        data: DataArg,
    },
}

/// Where the presets are.
#[derive(clap::Args)]
pub struct DataArg {
    /// The data folder (its `presets/`) [default: $ADVERB_DATA_DIR, else
    /// ~/.local/share/adverb].
    #[arg(long, value_name = "DIR")]
    data: Option<PathBuf>,
}

impl DataArg {
    fn presets(&self) -> Presets {
        let data = self
            .data
            .clone()
            .unwrap_or_else(adverb_cognition::default_data_dir);
        Presets::in_data(&data)
    }
}

/// The chain `--chain` names: a `.toml` file, else a preset of the default data folder.
pub fn resolve_chain(chain: &str, effects: &Effects) -> Result<Chain> {
    if chain.ends_with(".toml") {
        return Ok(Chain::load(std::path::Path::new(chain), effects)?);
    }
    let data = DataArg { data: None };
    Ok(data.presets().load(chain, effects)?)
}

/// Runs `adverb preset …`.
pub fn preset(command: &PresetCommand, effects: &Effects) -> Result<()> {
    match command {
        PresetCommand::Save {
            name,
            chain,
            effects: stages,
            force,
            data,
        } => {
            let mut built = match chain {
                Some(c) => resolve_chain(c, effects)?,
                None => Chain::default(),
            };
            for words in stages.stages() {
                built.stages.push(Chain::stage_from_args(words, effects)?);
            }
            if built.stages.is_empty() {
                bail!("nothing to save: give --chain FILE or --effect stages");
            }
            let path = data.presets().save(name, &built, effects, *force)?;
            println!(
                "saved preset `{name}` ({} stages) to {}",
                built.stages.len(),
                path.display()
            );
        }
        PresetCommand::List { data } => {
            let presets = data.presets();
            let names = presets.list()?;
            if names.is_empty() {
                eprintln!(
                    "no presets in {} (save one with `adverb preset save NAME --effect …`)",
                    presets.dir().display()
                );
            }
            for name in names {
                println!("{name}");
            }
        }
        PresetCommand::Show { name, data } => {
            let chain = data.presets().load(name, effects)?;
            print!("{}", chain_toml(&chain, effects));
        }
        PresetCommand::Rename {
            from,
            to,
            force,
            data,
        } => {
            let path = data.presets().rename(from, to, *force)?;
            println!("renamed preset `{from}` to `{to}` ({})", path.display());
        }
        PresetCommand::Delete { name, data } => {
            data.presets().delete(name)?;
            println!("deleted preset `{name}`");
        }
    }
    Ok(())
}
