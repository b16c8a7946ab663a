//! The bodies of the fuzz targets, one function per reader or loader: each takes arbitrary
//! bytes and must return (an `Err` is fine), never panic, hang or allocate without bound.
//!
//! `fuzz_targets/<name>.rs` hands libFuzzer's input to `<name>` (`cargo +nightly fuzz run
//! <name>` from `engine/`); `tests/fuzz_replay.rs` in the main workspace runs every function
//! over its committed corpus (`engine/fuzz/corpus/<name>/`) and the seed files on stable, so a
//! regression fails `cargo test`. `TARGETS` names them all, with where their seeds come from.

use std::path::Path;
use std::sync::{Mutex, OnceLock};

use adverb_core::chain::Chain;
use adverb_core::effects::{Effects, LoadOptions};
use adverb_core::host::{HostOptions, PluginHost};
use adverb_core::spec::EffectSpec;
use adverb_dialogue::{Bot, Session};
use adverb_motion::formats::{bvh, csv, h2h, scr};
use adverb_motion::robot::RobotProfile;

/// Every target: its name, its function, and where its seeds are: `(folder, extension)`
/// pairs, the folder walked recursively, from the repository's top folder.
pub const TARGETS: &[Target] = &[
    (
        "csv",
        csv_motion,
        &[("motions", "csv"), ("tests/golden", "csv")],
    ),
    ("h2h", h2h_motion, &[("motions", "csv")]),
    ("scr", scr_motion, &[("tests/fixtures/kondo", "scr")]),
    ("bvh", bvh_motion, &[("tests/fixtures/bvh", "bvh")]),
    ("chain", chain_toml, &[("tests/golden", "toml")]),
    (
        "rules",
        rules_toml,
        &[
            ("effect-specs/rules", "toml"),
            ("tests/fixtures/shy-robot", "toml"),
        ],
    ),
    (
        "rules_turns",
        rules_turns,
        &[("engine/fuzz/seeds/rules_turns", "txt")],
    ),
    (
        "rule_tests",
        rule_tests,
        &[
            ("effect-specs/rules/tests", "toml"),
            ("tests/fixtures/shy-robot", "toml"),
        ],
    ),
    (
        "spec",
        spec_toml,
        &[("effect-specs", "toml"), ("tests/fixtures/specs", "toml")],
    ),
    ("robot", robot_toml, &[("motions/robots", "toml")]),
    (
        "plugin",
        plugin_wasm,
        &[("target/plugin-build/wasm32-unknown-unknown/plugin", "wasm")],
    ),
    (
        "aiml_load",
        aiml_load,
        &[("effect-specs/aiml", "aiml"), ("tests/aiml", "aiml")],
    ),
    ("aiml_input", aiml_input, &[("tests/aiml", "txt")]),
    ("rcb1_reply", rcb1_reply, &[]),
    ("urdf", urdf, &[("motions/robots", "urdf")]),
    (
        "dynamixel_line",
        dynamixel_line,
        &[("engine/fuzz/seeds/dynamixel_line", "bin")],
    ),
    (
        "studio_messages",
        studio_messages,
        &[("engine/fuzz/seeds/studio_messages", "jsonl")],
    ),
];

/// A target's name, body and seed folders.
pub type Target = (
    &'static str,
    fn(&[u8]),
    &'static [(&'static str, &'static str)],
);

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

fn khr1() -> &'static RobotProfile {
    static ROBOT: OnceLock<RobotProfile> = OnceLock::new();
    ROBOT.get_or_init(RobotProfile::khr1)
}

/// Loads what the targets share (the bundled effects, compiled: seconds in an instrumented
/// build) before fuzzing starts, so libFuzzer's per-input timeout does not count it.
pub fn warm_up() {
    effects();
    khr1();
    default_rules();
}

/// The bundled effects, loaded once (compiled without a cache).
fn effects() -> &'static Effects {
    static EFFECTS: OnceLock<Effects> = OnceLock::new();
    EFFECTS.get_or_init(|| {
        let options = LoadOptions {
            host: HostOptions::default(),
            ..LoadOptions::default()
        };
        Effects::load(&options).0
    })
}

/// adverb CSV; what it reads is written and read back unchanged.
pub fn csv_motion(data: &[u8]) {
    let Some(text) = text(data) else { return };
    if let Ok(m) = csv::parse(text, Path::new("f.csv")) {
        let again = csv::parse(&csv::write(&m), Path::new("f.csv")).expect("its own output");
        assert_eq!(again.channels.len(), m.channels.len());
    }
}

/// Heart-to-Heart CSV through the KHR-1 profile; what it reads can be written.
pub fn h2h_motion(data: &[u8]) {
    let Some(text) = text(data) else { return };
    if let Ok((m, _)) = h2h::parse(text, Path::new("f.csv"), khr1()) {
        let _ = h2h::write(&m, khr1(), Path::new("f.csv"));
    }
}

/// Fusion `.scr` through the KHR-1 profile; what it reads can be written.
pub fn scr_motion(data: &[u8]) {
    let Some(text) = text(data) else { return };
    if let Ok((m, _)) = scr::parse(text, Path::new("f.scr"), khr1()) {
        for form in [scr::ScrForm::Stream, scr::ScrForm::Upload { motion_no: 0 }] {
            // The upload form refuses more positions than board memory holds; what it writes,
            // and the streaming form always, reads back.
            if let Ok(again) = scr::write(&m, khr1(), form, Path::new("f.scr")) {
                let (back, _) =
                    scr::parse(&again, Path::new("f.scr"), khr1()).expect("its own output");
                assert_eq!(back.frames(), m.frames());
            }
        }
    }
}

/// BVH; what it reads is written back.
pub fn bvh_motion(data: &[u8]) {
    let Some(text) = text(data) else { return };
    if let Ok((skeleton, m)) = bvh::parse(text, Path::new("f.bvh")) {
        let _ = bvh::write(&skeleton, &m, Path::new("f.bvh"));
    }
}

/// A chain file against the bundled effects.
pub fn chain_toml(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let _ = Chain::parse(text, Path::new("f.toml"), effects());
}

/// A rules file, checked against the bundled effects when it parses.
pub fn rules_toml(data: &[u8]) {
    let Some(text) = text(data) else { return };
    if let Ok(rules) = adverb_cognition::Rules::parse(text, Path::new("f.toml")) {
        let _ = rules.check_effects(effects());
    }
}

/// Guards and blends: the input's first part (up to a `---` line) is TOML put before the
/// bundled rules (actions with alternatives, emotions' alternatives, `[transitions]`), its
/// second part sentences, one a line; the rules that load take the sentences turn by turn, and
/// every blend a turn asks for is built and cross-faded on the motion it plays.
pub fn rules_turns(data: &[u8]) {
    use adverb_cognition::{Input, Mind};
    static DEFAULT: &str = include_str!("../../../effect-specs/rules/default.toml");
    let Some(input) = text(data) else { return };
    let (fragment, sentences) = input
        .split_once("\n---\n")
        .unwrap_or((input, "dance\nhello"));
    let Ok(rules) =
        adverb_cognition::Rules::parse(&format!("{fragment}\n{DEFAULT}"), Path::new("f.toml"))
    else {
        return;
    };
    if rules.check_effects(effects()).is_err() {
        return;
    }
    let mut mind = Mind::new(rules);
    for sentence in sentences.lines().take(32) {
        let r = mind.turn(&Input {
            sentence: Some(sentence.into()),
            ..Input::default()
        });
        if let (Some(blend), Some(motion)) = (&r.blend, &r.motion) {
            let path = &mind.rules().path;
            let old = adverb_cognition::build_chain(&blend.from, path, effects());
            let new = adverb_cognition::build_chain(&r.chain, path, effects());
            let (Ok(old), Ok(new), Ok(m)) =
                (old, new, adverb_motion::formats::basic_motion(motion))
            else {
                continue;
            };
            let from = old.run(effects(), m.clone(), Some(khr1())).motion;
            let to = new.run(effects(), m, Some(khr1())).motion;
            let blended = adverb_motion::blend::cross_fade(&from, &to, blend.seconds);
            assert_eq!(blended.frames(), to.frames());
            // Two results within the limits blend within them.
            assert_eq!(khr1().clamp_report(&blended).total(), 0);
        }
    }
}

/// A conversation tests file; what parses runs against the bundled rules and a small AIML
/// (its `rules` and `aiml` names are not followed: fuzz input reads no files).
pub fn rule_tests(data: &[u8]) {
    use adverb_chat::rule_tests::TestFile;
    let Some(text) = text(data) else { return };
    let Ok(file) = TestFile::parse(text, Path::new("f.toml")) else {
        return;
    };
    // Bounded work: at most 64 turns an input.
    if file.tests.iter().map(|t| t.turns.len()).sum::<usize>() > 64 {
        return;
    }
    let mut bot = Bot::new(Default::default(), 1);
    let _ = bot.add_text(AIML, Path::new("fuzz.aiml"));
    let outcomes = file.run(default_rules(), &mut bot);
    assert_eq!(outcomes.len(), file.tests.len());
}

/// An effect spec.
pub fn spec_toml(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let _ = EffectSpec::parse(text, Path::new("f.toml"));
}

/// A robot profile.
pub fn robot_toml(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let _ = RobotProfile::parse(text, Path::new("f.toml"));
}

/// URDF text read, and a link pose computed when it reads.
pub fn urdf(data: &[u8]) {
    let Some(text) = text(data) else { return };
    if let Ok(urdf) = adverb_motion::robot::urdf::Urdf::parse(text, Path::new("f.urdf")) {
        let _ = urdf.link_poses(|_| Some(0.5));
    }
}

/// Bytes on a Dynamixel line, read packet by packet in either protocol as the driver and the
/// bus simulator read them: each packet as a request and as a status, the requests answered by
/// a bus of servos.
pub fn dynamixel_line(data: &[u8]) {
    use adverb_robot::dynamixel::servo::Bus;
    use adverb_robot::dynamixel::{Protocol, Read, Request, Status, model::Model, read};
    for protocol in [Protocol::V1, Protocol::V2] {
        let model = Model::named(if protocol == Protocol::V1 {
            "MX-28"
        } else {
            "XM430-W350"
        });
        let mut bus = Bus::new(protocol, &[(1, model.expect("a known model"))]);
        let mut rest = data;
        while !rest.is_empty() {
            match read(protocol, rest) {
                Read::Packet(p, n) => {
                    let _ = Status::from_packet(protocol, &p);
                    if let Ok(r) = Request::from_packet(protocol, &p) {
                        let _ = r.encode(protocol);
                    }
                    let _ = bus.answer(&p);
                    bus.step(0.01);
                    rest = &rest[n..];
                }
                Read::Bad { skip, .. } => rest = &rest[skip.max(1)..],
                Read::More => break,
            }
        }
    }
}

/// Plugin bytes (a core module or a component) loaded against the passthrough spec.
pub fn plugin_wasm(data: &[u8]) {
    static HOST: OnceLock<(PluginHost, EffectSpec)> = OnceLock::new();
    let (host, spec) = HOST.get_or_init(|| {
        let spec = effects().spec("passthrough").expect("bundled").clone();
        (PluginHost::new(HostOptions::default()), spec)
    });
    let _ = host.load(spec.clone(), data);
}

/// AIML text loaded; what loaded answers.
pub fn aiml_load(data: &[u8]) {
    let Some(text) = text(data) else { return };
    let mut bot = Bot::new(Default::default(), 1);
    let _ = bot.add_text(text, Path::new("fuzz.aiml"));
    let mut session = Session::new("fuzz");
    let _ = bot.respond(&mut session, "hello there. how are you");
}

const AIML: &str = r#"<aiml version="1.0.1">
<category><pattern>HELLO</pattern><template>Hi! What is your name?</template></category>
<category><pattern>*</pattern><that>WHAT IS YOUR NAME</that>
  <template><think><set name="name"><star/></set></think>Hello <get name="name"/>.</template></category>
<category><pattern>_ ROBOT *</pattern><template><srai><star index="2"/></srai> <person><star/></person></template></category>
<category><pattern>I * YOU</pattern><template><person2><star/></person2> <gender><star/></gender></template></category>
<category><pattern>* AGAIN</pattern><template><srai><star/> AGAIN</srai></template></category>
<category><pattern>* * * * * * ZZZ</pattern><template>deep</template></category>
<category><pattern>MOOD *</pattern><template><set name="topic"><star/></set>
  <condition name="name"><li value="* * *">three</li><li value="*">known</li><li>unknown</li></condition></template></category>
<topic name="*"><category><pattern>*</pattern><template><topicstar/> <thatstar/> <sentence><input/></sentence></template></category></topic>
<category><pattern>*</pattern><template><formal><star/></formal> <uppercase><that/></uppercase></template></category>
</aiml>"#;

/// User input against a bot that uses wildcards, srai, that, topic, conditions and the person
/// swaps; the session carries over from input to input.
pub fn aiml_input(data: &[u8]) {
    static BOT: Mutex<Option<(Bot, Session)>> = Mutex::new(None);
    let Some(input) = text(data) else { return };
    let mut guard = BOT.lock().unwrap_or_else(|e| e.into_inner());
    let (bot, session) = guard.get_or_insert_with(|| {
        let mut bot = Bot::new(Default::default(), 1);
        let warnings = bot.add_text(AIML, Path::new("fuzz.aiml"));
        assert!(warnings.is_empty(), "{warnings:?}");
        (bot, Session::new("fuzz"))
    });
    let _ = bot.respond(session, input);
    bot.warnings.clear();
}

/// The bytes as a reply to every kind of request (as the driver reads a line), and as a
/// command (as the simulator reads one).
pub fn rcb1_reply(data: &[u8]) {
    use adverb_robot::rcb1::Request;
    let board = data.first().copied().unwrap_or(0) % 2;
    let requests = [
        Request::GetBoardId,
        Request::SetPositions {
            board,
            speed: 4,
            positions: [90; 12],
        },
        Request::GetPositions { board },
        Request::GetHome { board },
        Request::ReadMotionPosition {
            board,
            motion: 0,
            position: 0,
        },
        Request::GetMotionCount { board, motion: 0 },
        Request::GetRemoteKey { board, key: 0 },
        Request::GetTrims { board },
    ];
    for request in requests {
        let _ = request.decode_reply(data);
    }
    if let Ok(request) = Request::decode(data) {
        let encoded = request.encode().expect("a decoded request is valid");
        assert_eq!(encoded, data, "decode then encode is the identity");
    }
}

/// The bundled rules, parsed once (their patterns compile to regexes: most of a session's start).
fn default_rules() -> &'static adverb_cognition::Rules {
    static RULES: OnceLock<adverb_cognition::Rules> = OnceLock::new();
    RULES.get_or_init(adverb_cognition::Rules::default_rules)
}

/// Lines of the studio page's messages (`{"op": …}` JSON, one a line), each read as the web side
/// reads it and handed to a fresh studio session, as one tab's: what does not parse is answered
/// with an error, what does is applied (chain edits, runs, undo, rules, the conversation, plays on
/// the simulator), and none of it may panic.
pub fn studio_messages(data: &[u8]) {
    use adverb_robot::driver::DriverOptions;
    use adverb_robot::line::RobotPort;
    use adverb_robot::sim::SimConfig;
    use adverb_studio::protocol::ClientMessage;
    use adverb_studio::session::Request;
    use std::sync::atomic::AtomicBool;
    let Some(text) = text(data) else { return };
    let robot = khr1().clone();
    let mut sim = SimConfig::khr1(&robot);
    sim.bytes_per_s = None;
    let performer = adverb_robot::performer::Performer::start(
        RobotPort::Sim(sim),
        &robot,
        DriverOptions::default(),
    )
    .expect("the simulator starts");
    let (bot, _) = adverb_dialogue::bundled_bot(1, Default::default());
    let (chat, _) = adverb_chat::Chat::new(
        effects(),
        adverb_chat::Parts {
            robot: robot.clone(),
            bot,
            rules: default_rules().clone(),
            performer,
            memory: None,
        },
        adverb_chat::ChatOptions::default(),
    );
    let mut session = adverb_studio::Session::new(
        effects(),
        robot,
        chat,
        adverb_studio::Folders::default(),
        String::new(),
        None,
    );
    let (tx, rx) = std::sync::mpsc::channel();
    let (out, _inbox) = adverb_studio::outbox::queue();
    tx.send(Request::Open(1, out)).expect("the session listens");
    for line in text.lines().take(64) {
        tx.send(Request::Message(1, ClientMessage::parse(line)))
            .expect("the session listens");
    }
    drop(tx);
    session.run(&rx, &AtomicBool::new(false));
}
