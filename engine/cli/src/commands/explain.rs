//! `adverb explain`: runs sentences through the interaction rules and shows why the robot does
//! what it does.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use adverb_cognition::{Input, Memory, Mind, Person, Response, Rules, State, build_chain};
use adverb_core::effects::Effects;

/// The `explain` command's arguments.
#[derive(Args)]
pub struct ExplainArgs {
    /// The sentences, one turn each, in order.
    #[arg(required_unless_present = "lint", value_name = "SENTENCE")]
    pub sentences: Vec<String>,
    /// Instead of sentences: play every motion the rules can play in every state they can
    /// reach (each emotion at each intensity step, in each physical state) through its chain on
    /// the robot, and report every joint-limit clamp and velocity stretch with the stage that
    /// causes it.
    #[arg(long, conflicts_with_all = ["state", "new", "reply", "person", "data", "at"])]
    pub lint: bool,
    /// The robot profile: the rules' channel names are its joints, and the lint plays on it.
    #[arg(long, default_value = "khr1")]
    pub robot: String,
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
    /// The data folder: its person memory (`memory.sqlite`, read only by explain) and its
    /// saved motions.
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// When each sentence is said, in seconds from the first (comma-separated, one per
    /// sentence, ascending): the silence between them decays the mood by the rules'
    /// `intensity.decay_per_second`. Default: no time passes.
    #[arg(long, value_name = "SECONDS", value_delimiter = ',')]
    pub at: Vec<f64>,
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

/// `explain --lint`: the lint's findings, a line each, and a summary.
fn lint(
    rules: &Rules,
    effects: &Effects,
    robot: &adverb_motion::robot::RobotProfile,
) -> Result<()> {
    let started = std::time::Instant::now();
    eprintln!(
        "linting: every motion the rules can play in every state they can reach, on {}…",
        robot.name
    );
    let lint = adverb_chat::lint::lint(rules, effects, robot);
    println!(
        "lint: {} motions ({}) in {} states: {} runs of a motion through a chain, {:.1} s",
        lint.motions.len(),
        lint.motions.join(", "),
        lint.states,
        lint.runs,
        started.elapsed().as_secs_f64()
    );
    for f in &lint.failures {
        println!("failed {f}");
    }
    for f in &lint.findings {
        println!("{f}");
    }
    match lint.findings.len() {
        0 => println!("no clamps and no stretches"),
        n => println!(
            "{n} findings: a clamp loses the motion's shape at that joint, a stretch slows it; \
             change the stage named (its line), or narrow it to fewer states"
        ),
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
    // Saved motions are found by name in this data folder.
    if let Some(data) = &args.data {
        adverb_limits::set_data_dir(data.clone());
    }
    let rules = Rules::resolve(&args.rules)?;
    rules.check_effects(effects)?;
    let robot = adverb_motion::robot::RobotProfile::resolve(&args.robot)?;
    rules.check_robot(effects, &robot)?;
    for w in &rules.warnings {
        eprintln!("{w}");
    }
    println!("rules: {}", rules.path.display());
    if args.lint {
        return lint(&rules, effects, &robot);
    }
    let mut mind = Mind::new(rules);
    if let Some(s) = &args.state {
        let state = State::parse(s, mind.rules()).map_err(|e| anyhow::anyhow!("--state: {e}"))?;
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
        let input = Input {
            sentence: Some(sentence.clone()),
            reply: args.reply.clone(),
            faces: None,
            person: person.clone(),
        };
        let words = words.as_mut().map(|(bot, session)| (bot, session));
        let taken = adverb_chat::take_turn(&mut mind, words, input);
        if !taken.mood.is_empty() {
            let r = &taken.response;
            let shown: Vec<String> = taken.mood.iter().map(|(k, v)| format!("{k}={v}")).collect();
            println!("reply: {}", r.reply.as_deref().unwrap_or(""));
            println!("  (the AIML saw {})", shown.join(", "));
            for w in &taken.warnings {
                println!("  (dialogue: {w})");
            }
        }
        let r = taken.response;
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
