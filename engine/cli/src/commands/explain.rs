//! `adverb explain`: runs sentences through the interaction rules and shows why the robot does
//! what it does.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use adverb_cognition::{Input, Memory, Mind, Mood, Person, Response, Rules, State, build_chain};
use adverb_core::effects::Effects;

/// The `explain` command's arguments.
#[derive(Args)]
pub struct ExplainArgs {
    /// The sentences, one turn each, in order.
    #[arg(required = true, value_name = "SENTENCE")]
    pub sentences: Vec<String>,
    /// The rules: a bundled name (`default`) or a path to a rules .toml file.
    #[arg(long, default_value = "default")]
    pub rules: String,
    /// Start from this state: EMOTION:INTENSITY[:PHYSICAL], e.g. anger:0.5:tired (a region name
    /// such as rage stands for its emotion).
    #[arg(long, value_name = "STATE")]
    pub state: Option<String>,
    /// Treat the first sentence as the start of an interaction (rule 2 fires).
    #[arg(long)]
    pub new: bool,
    /// The chatbot's reply to capture context from, for every turn, instead of the AIML's own
    /// (which explain otherwise runs and prints, as a conversation would answer).
    #[arg(long, value_name = "TEXT")]
    pub reply: Option<String>,
    #[command(flatten)]
    pub bot: super::aiml::BotArgs,
    /// Who is talking; with --data, a person the robot remembers starts where they left off.
    #[arg(long, value_name = "NAME")]
    pub person: Option<String>,
    /// The person memory folder (its `memory.sqlite`), read only by explain.
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// When each sentence is said, in seconds from the first (comma-separated, one per
    /// sentence, ascending): the silence between them decays the mood by the rules'
    /// `intensity.decay_per_second`. Default: no time passes.
    #[arg(long, value_name = "SECONDS", value_delimiter = ',')]
    pub at: Vec<f64>,
}

fn parse_state(text: &str, rules: &Rules) -> Result<State> {
    let parts: Vec<&str> = text.split(':').collect();
    let (emotion, intensity, physical) = match parts.as_slice() {
        [e, i] => (*e, *i, rules.start_physical.as_str()),
        [e, i, p] => (*e, *i, *p),
        _ => bail!("--state {text}: write EMOTION:INTENSITY[:PHYSICAL], e.g. anger:0.5:tired"),
    };
    // An emotion, or one of its regions (`rage` is anger), as GUESS takes them.
    let Some(emotion) = rules
        .emotions
        .iter()
        .find(|e| e.name == emotion || e.regions.iter().any(|r| r == emotion))
        .map(|e| e.name.as_str())
    else {
        let known: Vec<&str> = rules.emotions.iter().map(|e| e.name.as_str()).collect();
        bail!(
            "--state: no emotion or region `{emotion}` in {} (emotions: {})",
            rules.path.display(),
            known.join(", ")
        );
    };
    if !rules.physical.contains_key(physical) {
        bail!(
            "--state: no physical state `{physical}` in {}",
            rules.path.display()
        );
    }
    let intensity: f64 = intensity
        .parse()
        .ok()
        .filter(|i| (0.0..=1.0).contains(i))
        .with_context(|| {
            format!("--state: intensity `{intensity}` is not a number within 0..=1")
        })?;
    Ok(State {
        mood: Mood {
            emotion: emotion.into(),
            intensity,
        },
        physical: physical.into(),
    })
}

fn print_response(mind: &Mind, r: &Response, effects: &Effects) -> Result<()> {
    println!("fired:");
    for f in &r.fired {
        println!("  - {f}");
    }
    if r.fired.is_empty() {
        println!("  (nothing)");
    }
    println!("after: {}", mind.state_text(&r.state, ", "));
    if let Some(c) = &r.command {
        println!("command: {c:?}");
    }
    match &r.motion {
        Some(m) => println!("motion: {m} ({} flow)", r.flow),
        None => println!("motion: none"),
    }
    if !r.chain.is_empty() {
        // Built against the loaded effects, so a bad value is reported here, not at play time.
        build_chain(&r.chain, &mind.rules().path, effects)?;
        let (which, reasons) = r.chain_why.split_first().unzip();
        println!("chain: {}", which.map_or("", String::as_str));
        for s in &r.chain {
            println!("  --effect {}", s.args(effects));
        }
        for why in reasons.unwrap_or_default() {
            println!("  ({why})");
        }
    }
    Ok(())
}

/// Runs `adverb explain`.
pub fn explain(args: &ExplainArgs, effects: &Effects) -> Result<()> {
    if !args.at.is_empty() {
        if args.at.len() != args.sentences.len() {
            let times = match args.at.len() {
                1 => "1 time".to_string(),
                n => format!("{n} times"),
            };
            bail!(
                "--at gives {times} for {} sentences: give one time per sentence",
                args.sentences.len()
            );
        }
        if let Some(t) = args.at.iter().find(|t| !t.is_finite() || **t < 0.0) {
            bail!("--at: {t} is not a time in seconds");
        }
        if let Some(w) = args.at.windows(2).find(|w| w[1] < w[0]) {
            bail!("--at: the times must ascend ({} after {})", w[1], w[0]);
        }
    }
    let rules = Rules::resolve(&args.rules)?;
    rules.check_effects(effects)?;
    for w in &rules.warnings {
        eprintln!("{w}");
    }
    println!("rules: {}", rules.path.display());
    let mut mind = Mind::new(rules);
    if let Some(s) = &args.state {
        let state = parse_state(s, mind.rules())?;
        mind.set_state(state);
    }
    mind.set_interacting(!args.new);
    let last = match (&args.person, &args.data) {
        (Some(name), Some(dir)) => {
            let memory = Memory::open(&dir.join("memory.sqlite"))?;
            memory.last_interaction(name)?.map(|i| i.state)
        }
        _ => None,
    };
    let person = args.person.as_ref().map(|name| Person {
        name: name.clone(),
        last,
    });
    // The words: the chatbot a conversation would use, told the mood before each reply.
    let mut words = match &args.reply {
        Some(_) => None,
        None => Some((
            args.bot.load()?,
            adverb_dialogue::Session::new(args.person.as_deref().unwrap_or("guest")),
        )),
    };
    for (i, sentence) in args.sentences.iter().enumerate() {
        println!();
        match args.at.get(i) {
            Some(t) => println!("turn {} at {t} s: {sentence:?}", i + 1),
            None => println!("turn {}: {sentence:?}", i + 1),
        }
        let silence = match (i, args.at.get(i)) {
            (1.., Some(t)) => mind.pass_time(t - args.at[i - 1]),
            _ => None,
        };
        if let Some(what) = silence {
            println!("silence: {what}");
        }
        println!("before: {}", mind.state_text(mind.state(), ", "));
        let command = mind.rules().commands.matches(sentence);
        let reply = match &mut words {
            Some((bot, session)) if !command => {
                let mood = adverb_chat::tell_the_mood(&mind, session);
                let reply = bot.respond(session, sentence);
                let shown: Vec<String> = mood.iter().map(|(k, v)| format!("{k}={v}")).collect();
                println!("reply: {reply}");
                println!("  (the AIML saw {})", shown.join(", "));
                for w in bot.warnings.drain(..) {
                    println!("  (dialogue: {w})");
                }
                Some(reply)
            }
            _ => args.reply.clone(),
        };
        let input = Input {
            sentence: Some(sentence.clone()),
            reply,
            faces: None,
            person: person.clone(),
        };
        let r = mind.turn(&input);
        print_response(&mind, &r, effects)?;
    }
    if !mind.context().is_empty() {
        println!();
        println!("context:");
        for (k, v) in mind.context() {
            println!("  {k} = {v}");
        }
    }
    Ok(())
}
