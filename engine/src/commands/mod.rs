//! Subcommands of the `adverb` binary that have grown past a few lines.

pub mod aiml;
pub mod chat;
pub mod explain;
#[cfg(feature = "vision")]
pub mod faces;
pub mod robot;
