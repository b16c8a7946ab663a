//! The session's loop: inputs (typed lines, face events) in, the robot's turns out, until the
//! input ends, someone says QUIT or the caller stops it. `adverb chat` wires a terminal, a pipe
//! and a camera to it; nothing here knows about either.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender};
use std::time::Duration;

use adverb_dialogue::{Backend, Speaker};

use crate::{Chat, Turn, describe};

/// One thing that happened for the session to answer.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// A line the user typed.
    Line(String),
    /// The input ended (end of file, Ctrl-D).
    End,
    /// The camera recognised a known person (it comes before the greeting it causes).
    Recognised(String),
    /// The number of faces changed; `event` says how, for the transcript.
    Faces { count: usize, event: String },
    /// Something about the inputs worth telling the user (a camera that failed, …).
    Note(String),
}

/// Where the session's lines go.
pub trait Transcript {
    /// Shows `lines` (each without its newline).
    fn show(&mut self, lines: Vec<String>);

    /// The width to lay the state line out in, when the transcript is a terminal (a pipe gets
    /// the line whole).
    fn width(&self) -> Option<usize> {
        None
    }

    /// Shows each of `notes` as a `  note: …` line.
    fn notes(&mut self, notes: Vec<String>) {
        if !notes.is_empty() {
            self.show(notes.into_iter().map(|n| format!("  note: {n}")).collect());
        }
    }
}

/// How the loop runs.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoopOptions {
    /// Write each line as `> line` before its answer (for a transcript read from a pipe).
    pub echo: bool,
    /// Wait for each motion to finish before reading the next line.
    pub wait: bool,
}

/// How the session ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Ended {
    /// Who it was with.
    pub person: String,
    /// The simulator's summary, when the robot was simulated.
    pub summary: Option<String>,
    /// Whether `stop` ended it (the last motion was not waited for).
    pub interrupted: bool,
}

/// Runs `chat` over `inputs` until they end, QUIT, or `stop` is set, then lets the motion in
/// progress finish (unless stopped; a motion waiting behind it is skipped), sends the robot
/// home and saves the session: one way out for every way a session ends. After each line's turn
/// it sends on `ack`, so a prompt is shown only after the answer; each reply goes to `voice`.
pub fn converse(
    mut chat: Chat<'_>,
    inputs: &Receiver<Input>,
    ack: &Sender<()>,
    transcript: &mut dyn Transcript,
    voice: Option<&Sender<String>>,
    stop: &AtomicBool,
    options: LoopOptions,
) -> Ended {
    let name = chat.name();
    let mut interrupted = false;
    loop {
        notes(
            transcript,
            chat.performer().events().iter().filter_map(describe),
        );
        if stop.load(Ordering::Relaxed) {
            interrupted = true;
            break;
        }
        let input = match inputs.recv_timeout(Duration::from_millis(50)) {
            Ok(i) => i,
            Err(RecvTimeoutError::Timeout) => continue,
            Err(RecvTimeoutError::Disconnected) => break,
        };
        let turn = match input {
            Input::End => break,
            Input::Note(message) => {
                notes(transcript, [message]);
                continue;
            }
            Input::Recognised(who) => {
                notes(transcript, chat.recognised(&who));
                continue;
            }
            Input::Faces { count, event } => {
                transcript.show(vec![format!("(camera: {event})")]);
                let turn = chat.faces(count);
                show_turn(transcript, &turn, &name);
                continue;
            }
            Input::Line(line) => {
                if options.echo {
                    transcript.show(vec![format!("> {line}")]);
                }
                if line.trim().is_empty() {
                    let _ = ack.send(());
                    continue;
                }
                chat.say(&line)
            }
        };
        show_turn(transcript, &turn, &name);
        if let (Some(voice), Some(reply)) = (voice, &turn.reply) {
            let _ = voice.send(reply.clone());
        }
        if options.wait {
            let events = chat.performer().wait_idle(stop);
            notes(transcript, events.iter().filter_map(describe));
        }
        if turn.quit {
            break;
        }
        let _ = ack.send(());
    }
    if !interrupted {
        // The motion in progress plays out before the robot goes home; none waiting behind it
        // begins.
        chat.performer().drop_waiting();
        let events = chat.performer().wait_idle(stop);
        notes(transcript, events.iter().filter_map(describe));
    }
    let person = chat.person().to_string();
    let (closing, summary) = chat.close();
    notes(transcript, closing);
    Ended {
        person,
        summary,
        interrupted,
    }
}

/// A turn as the transcript shows it: the reply, the state line, the notes.
fn show_turn(transcript: &mut dyn Transcript, turn: &Turn, name: &str) {
    let mut lines = Vec::new();
    if let Some(reply) = &turn.reply {
        lines.push(format!("{name}: {reply}"));
    }
    if let Some(line) = &turn.state_line {
        match transcript.width() {
            Some(width) => lines.extend(line.fit("  ", width)),
            None => lines.push(format!("  {line}")),
        }
    }
    lines.extend(turn.notes.iter().map(|n| format!("  note: {n}")));
    if !lines.is_empty() {
        transcript.show(lines);
    }
}

fn notes(transcript: &mut dyn Transcript, notes: impl IntoIterator<Item = String>) {
    transcript.notes(notes.into_iter().collect());
}

/// Speaks replies one after another on a thread of its own, so the next input is read
/// meanwhile; `None` for [`Backend::None`]. A failure to speak is printed to stderr.
pub fn speaker(backend: Backend) -> Option<Sender<String>> {
    if matches!(backend, Backend::None) {
        return None;
    }
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        let speaker = Speaker::new(backend);
        for text in rx {
            if let Err(e) = speaker.say(&text) {
                eprintln!("note: speech: {e}");
            }
        }
    });
    Some(tx)
}
