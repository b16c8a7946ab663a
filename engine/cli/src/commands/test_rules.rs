//! `adverb test-rules`: conversation tests of a personality (rules and AIML together).

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;

use adverb_chat::rule_tests::TestFile;
use adverb_cognition::Rules;
use adverb_core::effects::Effects;

/// The `test-rules` command's arguments.
#[derive(Args)]
pub struct TestRulesArgs {
    /// Conversation tests files (TOML; docs/cognition.md gives the format) [default: the
    /// bundled personality's tests].
    #[arg(value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Test these rules (a bundled name or a path) instead of each file's `rules`.
    #[arg(long)]
    pub rules: Option<String>,
    /// Test with this folder of AIML instead of each file's `aiml`.
    #[arg(long, value_name = "DIR")]
    pub aiml: Option<PathBuf>,
    /// Seed for `<random>`, so the replies are repeatable.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs `adverb test-rules`: each file's tests, a line per test and the failures in full;
/// fails when any test does.
pub fn test_rules(args: &TestRulesArgs, effects: &Effects) -> Result<()> {
    let files = match args.files.is_empty() {
        true => adverb_cognition::bundled::RULE_TESTS
            .iter()
            .map(|(name, text)| {
                let path = Path::new("effect-specs/rules/tests").join(name);
                TestFile::parse(text, &path)
            })
            .collect::<Result<Vec<_>, _>>()?,
        false => args
            .files
            .iter()
            .map(|f| TestFile::read(f))
            .collect::<Result<Vec<_>, _>>()?,
    };
    let (mut passed, mut failed) = (0, 0);
    for file in &files {
        let rules = Rules::resolve(args.rules.as_deref().unwrap_or(&file.rules))?;
        rules.check_effects(effects)?;
        rules.check_robot(effects, &adverb_motion::robot::RobotProfile::khr1())?;
        for w in &rules.warnings {
            eprintln!("{w}");
        }
        let bot = super::aiml::BotArgs {
            aiml: args.aiml.clone().or_else(|| file.aiml.clone()),
            bot_file: None,
            seed: args.seed,
        };
        let mut bot = bot.load()?;
        println!(
            "{}: {} tests of {}",
            file.path.display(),
            file.tests.len(),
            rules.path.display()
        );
        for outcome in file.run(&rules, &mut bot) {
            let turns = match outcome.turns {
                1 => "1 turn".to_string(),
                n => format!("{n} turns"),
            };
            match &outcome.failure {
                None => {
                    passed += 1;
                    println!("  ok    {} ({turns})", outcome.name);
                }
                Some(lines) => {
                    failed += 1;
                    println!("  FAIL  {} (line {})", outcome.name, outcome.line);
                    for l in lines {
                        println!("        {l}");
                    }
                }
            }
        }
    }
    println!("{passed} passed, {failed} failed");
    if failed > 0 {
        bail!("{failed} conversation test(s) failed");
    }
    Ok(())
}
