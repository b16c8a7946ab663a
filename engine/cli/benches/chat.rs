//! `cargo bench --bench chat`: text in → first servo frame on the wire, for `adverb chat`'s
//! turn (chatbot, rules, the WebAssembly chain, the performer) on the KHR-1 simulator with the
//! line's 11,520 bytes/s and 0.5 ms reply latency emulated, and the person memory in a real
//! SQLite file. Speech is not in the path (it runs on its own thread).
//!
//! The clock starts when [`Chat::say`] gets the text and stops when both boards have
//! acknowledged the motion's first frame: 2 × (16-byte command + 2-byte reply) at 11,520 B/s plus
//! two reply latencies, 4.1 ms of it is the wire itself. Two cases of 200 scripted turns each:
//! the robot standing still, and the robot in the middle of the previous (free-flow) motion,
//! which the new one interrupts.
//!
//! `cargo bench --bench chat -- --quick` runs 40 turns a case (a smoke test).

use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use adverb_chat::{Chat, ChatOptions};
use adverb_cognition::{Memory, Rules};
use adverb_core::effects::{Effects, LoadOptions};
use adverb_dialogue::bundled_bot;
use adverb_motion::robot::RobotProfile;
use adverb_robot::driver::DriverOptions;
use adverb_robot::line::RobotPort;
use adverb_robot::performer::{Event, Performer};
use adverb_robot::sim::SimConfig;

/// What the scripted user says, in turn (no `dance`: its bound flow would make the next turn
/// wait for the whole dance, which is the rules' point, not latency).
const SCRIPT: &[&str] = &[
    "hello",
    "what is your name",
    "you are stupid",
    "you are great",
    "can you wave",
    "i am sad",
    "tell me about robots",
    "you are useless",
    "wow guess what",
    "thank you",
    "what are you",
    "nice weather today",
];

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn pick(sorted: &[Duration], q: f64) -> Duration {
    sorted[((sorted.len() as f64 - 1.0) * q).round() as usize]
}

/// Waits for cue `id`'s first frame; returns when it was acknowledged.
fn started(chat: &mut Chat<'_>, id: u64) -> Instant {
    loop {
        match chat.performer().next_event(Duration::from_secs(5)) {
            Some(Event::Started { id: i, at, .. }) if i == id => return at,
            Some(Event::Skipped { why, .. }) => panic!("motion skipped: {why}"),
            Some(Event::Lost(why)) => panic!("line lost: {why}"),
            Some(_) => {}
            None => panic!("no first frame within 5 s"),
        }
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let turns = if quick { 40 } else { 200 };
    let cache = tempfile::tempdir().expect("temp dir");
    let mut options = LoadOptions::default();
    options.host.cache_dir = Some(cache.path().to_path_buf());
    let (effects, errors) = Effects::load(&options);
    assert!(errors.is_empty(), "{errors:?}");
    let robot = RobotProfile::khr1();
    let data = tempfile::tempdir().expect("temp dir");

    println!("## Text in → first servo frame acknowledged ({turns} turns per case)\n");
    println!(
        "KHR-1 simulator, line timing on (11,520 B/s, 0.5 ms reply latency); the wire alone \
         takes 4.1 ms of it.\n"
    );
    println!("| robot | turn work p50 ms | p99 ms | text → first frame p50 ms | p99 ms | max ms |");
    println!("|---|---:|---:|---:|---:|---:|");
    let stop = AtomicBool::new(false);
    for moving in [false, true] {
        let performer = Performer::start(
            RobotPort::Sim(SimConfig::khr1(&robot)),
            &robot,
            DriverOptions::default(),
        )
        .expect("simulator");
        let memory =
            Memory::open(&data.path().join(format!("memory-{moving}.sqlite"))).expect("memory");
        let (bot, _) = bundled_bot(1, BTreeMap::new());
        let (mut chat, _) = Chat::new(
            &effects,
            adverb_chat::Parts {
                robot: robot.clone(),
                bot,
                rules: Rules::default_rules(),
                performer,
                memory: Some(memory),
            },
            ChatOptions::default(),
        );
        let mut work = Vec::new();
        let mut latency = Vec::new();
        let mut i = 0;
        while latency.len() < turns {
            let text = SCRIPT[i % SCRIPT.len()];
            i += 1;
            let turn = chat.say(text);
            work.push(turn.received.elapsed());
            let Some((id, _)) = turn.cue else { continue };
            latency.push(started(&mut chat, id) - turn.received);
            if moving {
                // The next sentence comes while this motion plays.
                std::thread::sleep(Duration::from_millis(150));
            } else {
                chat.performer().stop();
                chat.performer().wait_idle(&stop);
            }
        }
        let _ = chat.close();
        work.sort();
        latency.sort();
        println!(
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            if moving {
                "moving (interrupted)"
            } else {
                "standing still"
            },
            ms(pick(&work, 0.5)),
            ms(pick(&work, 0.99)),
            ms(pick(&latency, 0.5)),
            ms(pick(&latency, 0.99)),
            ms(*latency.last().unwrap()),
        );
    }
    println!("\ntarget: p99 ≤ 10 ms");
}
