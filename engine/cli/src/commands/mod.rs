//! The `adverb` binary's subcommands, one module per family; `main.rs` only dispatches.

pub mod aiml;
pub mod author;
pub mod chat;
pub mod effects;
pub mod explain;
#[cfg(feature = "vision")]
pub mod faces;
pub mod history;
pub mod install;
pub mod kinematics;
pub mod motion;
pub mod preset;
pub mod robot;
pub mod shutdown;
pub mod studio;
pub mod test_rules;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};

/// A parser for a library's plain enum (the libraries do not depend on clap): its values and
/// their one-line summaries show in `--help`, as `ValueEnum` would show them.
pub fn choice<T: Copy + Send + Sync + 'static>(
    all: &'static [T],
    name: fn(T) -> &'static str,
    summary: fn(T) -> &'static str,
) -> impl TypedValueParser<Value = T> {
    let values = all
        .iter()
        .map(move |&v| PossibleValue::new(name(v)).help(summary(v)));
    PossibleValuesParser::new(values).map(move |typed| {
        *all.iter()
            .find(|&&v| name(v) == typed)
            .expect("clap accepts only the listed values")
    })
}
