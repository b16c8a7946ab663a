//! `adverb studio`: the web page over the whole system (the `adverb-studio` crate); this module
//! only loads what it serves, as `chat` loads it.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Args;

use adverb_chat::{Chat, ChatOptions};
use adverb_core::effects::Effects;
use adverb_studio::{Folders, Session};

use adverb_chat::conversation::speaker;

use super::chat::{ConversationArgs, load_parts, memory_file};
use super::shutdown::{self, STOP, catch_signals};

/// The `studio` command's arguments.
#[derive(Args)]
pub struct StudioArgs {
    /// The address to serve on.
    #[arg(long, value_name = "ADDR:PORT", default_value = "127.0.0.1:8737")]
    pub listen: SocketAddr,
    /// The token every request needs, on loopback too (it is in the printed address; the page
    /// keeps it as a cookie) [default: 128 random bits from the OS].
    #[arg(long, value_name = "TEXT", value_parser = token)]
    pub token: Option<String>,
    /// Serve without a token: any user of this machine can then drive the studio, play on
    /// the robot and rewrite the rules file. Loopback only.
    #[arg(long, conflicts_with = "token")]
    pub no_token: bool,
    #[command(flatten)]
    pub conversation: ConversationArgs,
    /// The interaction rules file the page edits (saved there) [default: the bundled rules,
    /// edited in memory only].
    #[arg(long, value_name = "FILE")]
    pub rules: Option<PathBuf>,
    /// Motion files to offer beside the bundled ones (.csv, .scr, .bvh, searched recursively)
    /// [default: ./motions when there is one].
    #[arg(long, value_name = "DIR")]
    pub motions: Option<PathBuf>,
    /// The golden cases the page lists and runs [default: ./tests/golden when there is one].
    #[arg(long, value_name = "DIR")]
    pub golden: Option<PathBuf>,
}

fn token(text: &str) -> Result<String, String> {
    adverb_studio::check_token(text).map(|()| text.to_string())
}

/// A folder given, or the default one when it exists here.
fn folder(given: &Option<PathBuf>, default: &str) -> Result<Option<PathBuf>> {
    match given {
        Some(dir) if !dir.is_dir() => bail!("{}: no such folder", dir.display()),
        Some(dir) => Ok(Some(dir.clone())),
        None => Ok(Some(PathBuf::from(default)).filter(|d| d.is_dir())),
    }
}

/// Runs `adverb studio` until Ctrl-C.
pub fn studio(args: &StudioArgs, effects: &Effects) -> Result<ExitCode> {
    let rules_name = args
        .rules
        .as_ref()
        .map_or_else(|| "default".to_string(), |p| p.display().to_string());
    let (parts, data) = load_parts(&args.conversation, &rules_name, None, effects, "studio")?;
    let rules_text = match &args.rules {
        Some(path) => adverb_limits::read_text(path).with_context(|| path.display().to_string())?,
        None => adverb_cognition::bundled::RULES
            .iter()
            .find(|(f, _)| *f == "default.toml")
            .map(|(_, t)| t.to_string())
            .unwrap_or_default(),
    };
    let folders = Folders {
        motions: folder(&args.motions, "motions")?,
        rules: args.rules.clone(),
        golden: folder(&args.golden, "tests/golden")?,
        autosave: Some(adverb_studio::autosave::folder(&data)),
    };
    let options = ChatOptions {
        user: args.conversation.user.clone(),
        ..ChatOptions::default()
    };
    let robot = parts.robot.clone();
    let (chat, notes) = Chat::new(effects, parts, options);
    for n in notes {
        eprintln!("note: {n}");
    }
    let voice = speaker(args.conversation.speak);
    let speak = voice.map(|tx| {
        Box::new(move |text: &str| {
            let _ = tx.send(text.to_string());
        }) as adverb_studio::session::Speak<'_>
    });
    let session = Session::new(effects, robot, chat, folders, rules_text, speak);
    let token = match (&args.token, args.no_token) {
        (_, true) if !args.listen.ip().is_loopback() => bail!(
            "--no-token serves loopback only: beyond it anyone on the network could drive the robot"
        ),
        (_, true) => {
            eprintln!(
                "warning: --no-token: every user of this machine can drive this studio, play on \
                 the robot and rewrite its rules file"
            );
            None
        }
        (Some(t), false) => Some(t.clone()),
        (None, false) => Some(adverb_studio::new_token()?),
    };
    catch_signals();
    let session = adverb_studio::serve(session, args.listen, token.clone(), &STOP, |bound| {
        // The first line of stdout is the address, for scripts and tests.
        println!("{}", adverb_studio::url(bound, token.as_deref()));
        eprintln!(
            "adverb studio: open the address above in a browser; Ctrl-C (or SIGTERM) ends the session"
        );
    })?;
    let (notes, summary) = session.close();
    for n in notes {
        eprintln!("note: {n}");
    }
    eprintln!("session saved in {}", memory_file(&data).display());
    if let Some(s) = summary {
        eprintln!("simulator: {s}");
    }
    Ok(shutdown::status())
}
