//! `adverb aiml`: AIML transcripts and an interactive prompt.

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use adverb_dialogue::{
    Backend, Bot, Session, Speaker, bundled_bot, compare, parse_properties, transcript,
};

/// Which bot to load.
#[derive(Args)]
pub struct BotArgs {
    /// A folder of AIML files (searched recursively) [default: the bundled personality].
    #[arg(long, value_name = "DIR")]
    pub aiml: Option<PathBuf>,
    /// Bot properties, `key=value` lines [default: `robot.properties` in the --aiml folder,
    /// else the bundled personality's].
    #[arg(long, value_name = "FILE")]
    pub bot_file: Option<PathBuf>,
    /// Seed for `<random>`, so a transcript is repeatable.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

impl BotArgs {
    /// Loads the bot, printing load warnings and the time taken.
    pub fn load(&self) -> Result<Bot> {
        let started = Instant::now();
        // A folder of AIML is a personality: its properties are beside it, as the bundled one's.
        let beside = self.aiml.as_ref().map(|dir| dir.join("robot.properties"));
        let file = self
            .bot_file
            .clone()
            .or_else(|| beside.clone().filter(|f| f.is_file()));
        let properties = match &file {
            Some(f) => parse_properties(
                &std::fs::read_to_string(f).with_context(|| f.display().to_string())?,
            ),
            None => Default::default(),
        };
        if let (None, Some(beside)) = (&file, &beside) {
            eprintln!(
                "note: no {} and no --bot-file: the bot's properties (its name, …) are empty",
                beside.display()
            );
        }
        let (bot, warnings) = match &self.aiml {
            None => bundled_bot(self.seed, properties),
            Some(dir) => {
                let mut bot = Bot::new(properties, self.seed);
                let warnings = bot
                    .load_dir(dir)
                    .with_context(|| dir.display().to_string())?;
                (bot, warnings)
            }
        };
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        eprintln!(
            "loaded {} categories in {:.2} s",
            bot.size(),
            started.elapsed().as_secs_f64()
        );
        Ok(bot)
    }
}

/// `adverb aiml …`
#[derive(Subcommand)]
pub enum AimlCommand {
    /// Replay an inputs file and print the transcript (`> input` / `< response` lines).
    Transcript {
        #[command(flatten)]
        bot: BotArgs,
        /// The inputs, one per line (`#` lines are copied, `#@session NAME` starts afresh).
        inputs: PathBuf,
    },
    /// Compare two transcripts of the same inputs answer by answer (e.g. adverb's against
    /// python-aiml's), skipping answers marked #@nocompare or #@quirk. Exit 1 on any
    /// disagreement.
    Compare {
        /// The reference transcript.
        expected: PathBuf,
        /// The transcript to check.
        actual: PathBuf,
    },
    /// Talk to the bot at a prompt (an empty line or end of input quits).
    Chat {
        #[command(flatten)]
        bot: BotArgs,
        /// Speak the replies.
        #[arg(long, default_value = "none", value_parser = super::choice(&Backend::ALL, Backend::name, Backend::summary))]
        speak: Backend,
    },
}

/// Runs one `adverb aiml` command.
pub fn aiml(command: &AimlCommand) -> Result<()> {
    match command {
        AimlCommand::Transcript { bot, inputs } => {
            let mut bot = bot.load()?;
            let text =
                std::fs::read_to_string(inputs).with_context(|| inputs.display().to_string())?;
            print!("{}", transcript(&mut bot, &text));
            for w in bot.warnings.drain(..) {
                eprintln!("warning: {w}");
            }
        }
        AimlCommand::Compare { expected, actual } => {
            let read =
                |p: &PathBuf| std::fs::read_to_string(p).with_context(|| p.display().to_string());
            let c = compare(&read(expected)?, &read(actual)?)
                .with_context(|| format!("{} against {}", expected.display(), actual.display()))?;
            println!("{c}");
            if !c.disagreements.is_empty() {
                bail!("{} answers disagree", c.disagreements.len());
            }
        }
        AimlCommand::Chat { bot, speak } => {
            let mut bot = bot.load()?;
            let speaker = Speaker::new(*speak);
            let mut session = Session::new("chat");
            let stdin = std::io::stdin();
            loop {
                print!("> ");
                std::io::stdout().flush()?;
                let mut line = String::new();
                if stdin.lock().read_line(&mut line)? == 0 || line.trim().is_empty() {
                    break;
                }
                let reply = bot.respond(&mut session, line.trim());
                println!("{reply}");
                if let Err(e) = speaker.say(&reply) {
                    eprintln!("warning: {e}");
                }
                for w in bot.warnings.drain(..) {
                    eprintln!("warning: {w}");
                }
            }
        }
    }
    Ok(())
}
