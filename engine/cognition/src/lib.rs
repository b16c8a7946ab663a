//! Cognition: the thesis's interaction rule system, declared in a TOML rules file.
//!
//! Perception and dialogue give an [`Input`] (faces, who it is, the user's sentence, the bot's
//! reply); [`Mind::turn`] applies the [`Rules`] — Plutchik emotions with intensity in steps,
//! the heartbeat, physical states, keyword actions and triggers, context capture, trends — and
//! gives a [`Response`]: the motion, its adverb chain with concrete parameters, the flow and the
//! new state, with every rule that fired named. [`Memory`] keeps each person across sessions in
//! SQLite.

mod memory;
mod mind;
pub mod palette;
mod rules;

/// The bundled interaction rules, compiled in from `effect-specs/rules/`, and their
/// conversation tests from `effect-specs/rules/tests/`.
pub mod bundled {
    include!(concat!(env!("OUT_DIR"), "/bundled.rs"));
}

pub use memory::{
    Exchange, Interaction, Memory, MemoryError, PastTurn, TurnRecord, default_data_dir,
};
pub use mind::{
    Blend, Command, Input, Mind, Mood, Person, Response, State, TOPIC, USERNAME, region_band,
};
pub use rules::{
    Alternative, Commands, Flip, Flow, ParamRule, PostureEffect, Rules, StagePlan, StageRule, When,
    build_chain,
};
