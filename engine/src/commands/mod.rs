//! Subcommands of the `adverb` binary that have grown past a few lines.

pub mod explain;
pub mod robot;
