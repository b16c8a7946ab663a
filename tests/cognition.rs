//! Scenario tests of the interaction rules: sequences of inputs through the bundled default
//! rules, checking emotion, intensity, bpm, motion and the concrete chain after each turn. The
//! expected numbers are worked by hand from the default rules file (step 0.25, decay 0.25,
//! opposite 2 steps, flip 1 − previous, 70..130 bpm, the chain tables).

use adverb_cognition::{
    Command, Flow, Input, Memory, Mind, Mood, Person, Rules, State, TurnRecord,
};
use adverb_core::Value;

fn mind() -> Mind {
    Mind::new(Rules::default_rules())
}

fn say(text: &str) -> Input {
    Input {
        sentence: Some(text.into()),
        ..Input::default()
    }
}

/// (emotion, intensity, bpm, motion) after a turn.
fn after(mind: &mut Mind, text: &str) -> (String, f64, f64, Option<String>) {
    let r = mind.turn(&say(text));
    (
        r.state.mood.emotion,
        r.state.mood.intensity,
        r.bpm,
        r.motion,
    )
}

fn param(r: &adverb_cognition::Response, effect: &str, key: &str) -> Value {
    r.chain.iter().find(|s| s.effect == effect).unwrap().params[key].clone()
}

fn close(v: &Value, want: f64) -> bool {
    matches!(v, Value::Float(x) if (x - want).abs() < 1e-9)
}

#[test]
fn rule_1_starts_neutral_with_low_joy() {
    let m = mind();
    assert_eq!(
        m.state().mood,
        Mood {
            emotion: "joy".into(),
            intensity: 0.25
        }
    );
    assert_eq!(m.state().physical, "neutral");
    assert_eq!(m.region(&m.state().mood), "serenity");
}

#[test]
fn rule_2_joy_rises_when_an_interaction_starts() {
    // By the first input...
    let mut m = mind();
    let (e, i, bpm, _) = after(&mut m, "what is the weather");
    // joy 0.25 + 0.25; the start counts as stirred, so no decay; 70 + 60 * 0.5 bpm.
    assert_eq!((e.as_str(), i, bpm), ("joy", 0.5, 100.0));
    // ...or by a face appearing, which also greets.
    let mut m = mind();
    let r = m.turn(&Input {
        faces: Some(1),
        ..Input::default()
    });
    assert_eq!(r.state.mood.intensity, 0.5);
    assert_eq!(r.motion.as_deref(), Some("greet"));
    // Only once per interaction.
    let r = m.turn(&Input {
        faces: Some(1),
        ..Input::default()
    });
    assert_eq!((r.state.mood.intensity, r.motion), (0.5, None));
}

#[test]
fn rule_3_keywords_trigger_actions_and_commands_work() {
    let mut m = mind();
    m.set_interacting(true);
    let r = m.turn(&say("let's dance!"));
    assert_eq!(r.motion.as_deref(), Some("dance"));
    assert_eq!(r.flow, adverb_cognition::Flow::Bound);
    for greeting in ["Hello robot", "hi", "ok bye", "Goodbye!"] {
        assert_eq!(
            m.turn(&say(greeting)).motion.as_deref(),
            Some("greet"),
            "{greeting}"
        );
    }
    let r = m.turn(&say("SET MOOD TIRED"));
    assert_eq!((r.state.physical.as_str(), r.motion), ("tired", None));
    let r = m.turn(&say("set emotion anger 0.75"));
    assert_eq!(
        r.state.mood,
        Mood {
            emotion: "anger".into(),
            intensity: 0.75
        }
    );
    assert_eq!(r.region, "rage");
    assert_eq!(m.turn(&say("SHOW STATE")).command, Some(Command::ShowState));
    assert_eq!(m.turn(&say("HIDE STATE")).command, Some(Command::HideState));
    assert_eq!(m.turn(&say("QUIT")).command, Some(Command::Quit));
    let r = m.turn(&say("PLAY push-ups"));
    assert_eq!(r.motion.as_deref(), Some("push-ups"));
    assert!(!r.chain.is_empty());
    assert_eq!(r.flow, Flow::Free);
    // PLAY of the dance action's motion is bound, as the action is (it said "free flow").
    assert_eq!(m.turn(&say("PLAY dance")).flow, Flow::Bound);
    // Commands change nothing else: the state is as SET EMOTION left it.
    assert_eq!(r.state.mood.intensity, 0.75);
    let r = m.turn(&say("SET EMOTION glee 0.5"));
    assert!(r.fired[0].contains("no emotion `glee`"), "{:?}", r.fired);
    assert_eq!(r.state.mood.emotion, "anger");
}

#[test]
fn rule_4_ordinary_conversation_plays_gestures_in_turn() {
    let mut m = mind();
    m.set_interacting(true);
    let motions: Vec<_> = ["the weather", "the news", "the time", "my car"]
        .iter()
        .map(|s| m.turn(&say(s)).motion.unwrap())
        .collect();
    assert_eq!(
        motions,
        ["wave-right-arm", "flap-arms", "bow", "wave-right-arm"]
    );
}

#[test]
fn rule_5_the_same_mood_again_raises_it() {
    let mut m = mind();
    m.set_interacting(true);
    // joy 0.25 → anger replaces it at one step (annoyance), then a second insult: anger 0.5.
    let (e, i, _, motion) = after(&mut m, "you are stupid");
    assert_eq!(
        (e.as_str(), i, motion.as_deref()),
        ("anger", 0.25, Some("push-ups"))
    );
    assert_eq!(m.region(&m.state().mood), "annoyance");
    let (e, i, bpm, _) = after(&mut m, "you idiot");
    assert_eq!((e.as_str(), i, bpm), ("anger", 0.5, 100.0));
    assert_eq!(m.region(&m.state().mood), "anger");
}

#[test]
fn rule_6_nothing_stirred_decays_to_zero_and_stays() {
    let mut m = mind();
    m.set_state(State {
        mood: Mood {
            emotion: "anger".into(),
            intensity: 0.75,
        },
        physical: "neutral".into(),
    });
    m.set_interacting(true);
    let seq: Vec<f64> = (0..5).map(|_| after(&mut m, "hmm okay").1).collect();
    assert_eq!(seq, [0.5, 0.25, 0.0, 0.0, 0.0]);
    assert_eq!(m.region(&m.state().mood), "calm");
    assert_eq!(m.bpm(0.0), 70.0);
}

#[test]
fn rule_7_the_opposite_lowers_twice_then_flips() {
    let mut m = mind();
    m.set_interacting(true);
    m.set_state(State {
        mood: Mood {
            emotion: "joy".into(),
            intensity: 1.0,
        },
        physical: "neutral".into(),
    });
    // 1.0 − 2 × 0.25 = 0.5: still joy.
    assert_eq!(after(&mut m, "that is sad").0, "joy");
    assert_eq!(m.state().mood.intensity, 0.5);
    // 0.5 − 0.5 = 0: still joy, at 0 (not below).
    assert_eq!(after(&mut m, "my cat died").1, 0.0);
    // From 0 nothing is felt: sadness starts at one step.
    assert_eq!(after(&mut m, "so sad").0, "sadness");
    assert_eq!(m.state().mood.intensity, 0.25);
    // Sadness 0.25, then joy: 0.25 − 0.5 < 0 → flips to joy at 1 − 0.25 = 0.75 (the thesis).
    let (e, i, bpm, _) = after(&mut m, "you are clever");
    assert_eq!((e.as_str(), i, bpm), ("joy", 0.75, 115.0));
    assert_eq!(m.region(&m.state().mood), "ecstasy");
}

#[test]
fn rule_7_flip_is_configurable() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../effect-specs/rules/default.toml"
    ))
    .unwrap()
    .replace("flip = \"one-minus-previous\"", "flip = \"remainder\"");
    let rules = Rules::parse(&text, std::path::Path::new("r.toml")).unwrap();
    let mut m = Mind::new(rules);
    m.set_interacting(true);
    m.set_state(State {
        mood: Mood {
            emotion: "sadness".into(),
            intensity: 0.25,
        },
        physical: "neutral".into(),
    });
    // 0.25 − 0.5 = −0.25: flips with the remainder, 0.25.
    assert_eq!(after(&mut m, "you are clever").1, 0.25);
}

#[test]
fn rule_8_the_heartbeat_is_proportional_to_intensity() {
    let m = mind();
    let bpm: Vec<f64> = [0.0, 0.25, 0.5, 0.75, 1.0]
        .iter()
        .map(|&i| m.bpm(i))
        .collect();
    assert_eq!(bpm, [70.0, 85.0, 100.0, 115.0, 130.0]);
}

#[test]
fn rule_9_intensity_sets_the_chain_and_the_emotion_the_motion() {
    let mut m = mind();
    m.set_interacting(true);
    m.set_state(State {
        mood: Mood {
            emotion: "anger".into(),
            intensity: 0.75,
        },
        physical: "neutral".into(),
    });
    let r = m.turn(&say("you are stupid"));
    // anger 1.0: rate 2.5, gains [1, 1.5, 1.5], tension −0.3.
    assert_eq!(r.state.mood.intensity, 1.0);
    assert_eq!(r.motion.as_deref(), Some("push-ups"));
    assert!(close(&param(&r, "resample", "rate"), 2.5));
    assert!(close(&param(&r, "kb-interp", "tension"), -0.3));
    assert_eq!(
        param(&r, "multires", "gains"),
        Value::FloatList(vec![1.0, 1.5, 1.5])
    );
    // Joy at the same intensity: the same size and speed (the shared chain), another motion;
    // only rage adds its shake (the stage limited to it, issue 19), the last stage.
    m.set_state(State {
        mood: Mood {
            emotion: "joy".into(),
            intensity: 0.75,
        },
        physical: "neutral".into(),
    });
    let r2 = m.turn(&say("you are great"));
    assert_eq!(r2.motion.as_deref(), Some("flap-arms"));
    assert_eq!(r2.chain[..], r.chain[..r.chain.len() - 1]);
    assert_eq!(r.chain.last().unwrap().effect, "waveshape");
    // Low intensity: smaller and slower. joy 0.25 (after a joy trigger from 0): rate between
    // 0.7 (at 0) and 1.2 (at 0.5) → 0.95; gains 0.7 + 0.5 × 0.4 = 0.9.
    m.set_state(State {
        mood: Mood {
            emotion: "joy".into(),
            intensity: 0.0,
        },
        physical: "neutral".into(),
    });
    let r3 = m.turn(&say("nice"));
    assert!(close(&param(&r3, "resample", "rate"), 0.95));
    let Value::FloatList(g) = param(&r3, "multires", "gains") else {
        panic!("gains are a list")
    };
    assert!((g[1] - 0.9).abs() < 1e-9, "{g:?}");
}

#[test]
fn tired_adds_the_slouch_and_shifts_the_chain_down() {
    let mut m = mind();
    m.set_interacting(true);
    m.set_state(State {
        mood: Mood {
            emotion: "joy".into(),
            intensity: 0.5,
        },
        physical: "tired".into(),
    });
    let r = m.turn(&say("you are great"));
    // joy 0.75, tired shift −0.25 → the chain at 0.5: rate 1.2.
    assert!(close(&param(&r, "resample", "rate"), 1.2));
    let last = r.chain.last().unwrap();
    assert_eq!(last.effect, "posture");
    assert_eq!(last.params["posture"], Value::Text("tired".into()));
}

#[test]
fn context_variables_and_trends() {
    let mut m = mind();
    m.set_interacting(true);
    m.turn(&Input {
        sentence: Some("my name is Ada".into()),
        reply: Some("Nice to meet you, I am happy".into()),
        ..Input::default()
    });
    assert_eq!(m.context()["Username"], "Ada");
    assert_eq!(m.context()["Robotmood"], "happy");
    m.turn(&say("tell me about music"));
    let r = m.turn(&say("tell me about football"));
    assert_eq!(m.context()["Topic"], "football");
    assert!(
        r.fired
            .iter()
            .any(|f| f.contains("subject changes to football")),
        "{:?}",
        r.fired
    );
    // Three insults in five turns: the trend raises anger one more step.
    for _ in 0..2 {
        m.turn(&say("stupid"));
    }
    let r = m.turn(&say("idiot"));
    // anger 0.25, 0.5, then 0.75 from the trigger and 1.0 from the trend.
    assert_eq!(r.state.mood.intensity, 1.0);
    assert!(
        r.fired
            .iter()
            .any(|f| f.contains("trend `repeated insults`")),
        "{:?}",
        r.fired
    );
}

#[test]
fn a_returning_person_starts_where_they_left_off() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("memory.sqlite");
    {
        let mut mem = Memory::open(&path).unwrap();
        let sour = State {
            mood: Mood {
                emotion: "sadness".into(),
                intensity: 0.5,
            },
            physical: "tired".into(),
        };
        let id = mem.begin("Ada", &sour).unwrap();
        mem.record_turn(
            id,
            &TurnRecord {
                input: Some("bye"),
                reply: Some("bye"),
                keywords: vec!["greet".into()],
                ..TurnRecord::default()
            },
            &sour,
        )
        .unwrap();
        mem.end(id, &sour).unwrap();
    }
    let mem = Memory::open(&path).unwrap();
    let last = mem.last_interaction("Ada").unwrap().unwrap();
    assert_eq!(last.turns, 1);
    let mut m = mind();
    let r = m.turn(&Input {
        faces: Some(1),
        person: Some(Person {
            name: "Ada".into(),
            last: Some(last.state),
        }),
        ..Input::default()
    });
    // Unhappy at once, not joy + 1.
    assert_eq!(
        r.state.mood,
        Mood {
            emotion: "sadness".into(),
            intensity: 0.5
        }
    );
    assert_eq!(r.state.physical, "tired");
    assert!(r.fired[0].contains("Ada is back"), "{:?}", r.fired);
    // A stranger gets the ordinary greeting.
    assert!(mem.last_interaction("Bob").unwrap().is_none());

    // A state remembered under other rules: an undeclared physical state becomes the rules'
    // start, said; an undeclared emotion means a fresh start, said.
    let back = |emotion: &str, physical: &str| {
        mind().turn(&Input {
            faces: Some(1),
            person: Some(Person {
                name: "Ada".into(),
                last: Some(State {
                    mood: Mood {
                        emotion: emotion.into(),
                        intensity: 0.5,
                    },
                    physical: physical.into(),
                }),
            }),
            ..Input::default()
        })
    };
    let r = back("sadness", "sleepy");
    assert_eq!(
        (r.state.mood.emotion.as_str(), r.state.physical.as_str()),
        ("sadness", "neutral")
    );
    assert!(
        r.fired[0].contains(
            "their last physical state `sleepy` is not in these rules: `neutral` instead"
        ),
        "{:?}",
        r.fired
    );
    let r = back("ennui", "tired");
    assert_eq!(r.state.mood.emotion, "joy");
    assert!(r.fired[0].contains("last emotion `ennui` is not in these rules: a fresh start"));
}

#[test]
fn all_faces_gone_ends_the_interaction() {
    let mut m = mind();
    m.turn(&Input {
        faces: Some(1),
        ..Input::default()
    });
    let r = m.turn(&Input {
        faces: Some(0),
        ..Input::default()
    });
    assert!(r.ended);
    // The next face starts a new interaction: joy rises again.
    let r = m.turn(&Input {
        faces: Some(2),
        ..Input::default()
    });
    assert_eq!(r.state.mood.intensity, 0.75);
}

#[test]
fn malformed_rule_files_name_the_line_and_key() {
    let good = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../effect-specs/rules/default.toml"
    ))
    .unwrap();
    let err = |from: &str, to: &str| {
        assert!(good.contains(from), "{from}");
        let text = good.replacen(from, to, 1);
        Rules::parse(&text, std::path::Path::new("rules.toml"))
            .unwrap_err()
            .to_string()
    };
    let line_of = |needle: &str| good.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let e = err("opposite = \"sadness\"", "opposite = \"fear\"");
    assert!(
        e.contains("`emotion.joy.opposite`") && e.contains("`fear`'s opposite is `anger`"),
        "{e}"
    );
    let e = err("pattern = '\\bdance\\b'", "pattern = '(dance'");
    assert!(
        // At the key's own line, not the [[action]] header's.
        e.starts_with(&format!(
            "rules.toml:{}:",
            line_of("pattern = '\\bdance\\b'")
        )),
        "{e}"
    );
    assert!(
        e.contains("`action.dance.pattern`: not a valid regex"),
        "{e}"
    );
    let e = err("step = 0.25", "step = 0");
    assert!(
        e.starts_with(&format!(
            "rules.toml:{}:8: `intensity.step`",
            line_of("step = 0.25")
        )),
        "{e}"
    );
    let e = err("emotion = \"anger\"\n", "emotion = \"wrath\"\n");
    assert!(e.contains("unknown emotion `wrath`"), "{e}");
    let e = err("flip = \"one-minus-previous\"", "flip = \"sideways\"");
    assert!(e.contains("`intensity.flip`"), "{e}");
    let e = err(
        "rate = { intensity = [[0.0, 0.7], [0.5, 1.2], [1.0, 2.5]] }",
        "rate = { intensity = [[0.5, 0.7], [0.2, 1.2]] }",
    );
    assert!(
        e.contains("`chain.stage.resample.params.rate`: intensities must ascend"),
        "{e}"
    );
    let e = err("[heartbeat]", "[heartbeat]\ncolour = 1");
    assert!(e.contains("unknown field `colour`"), "{e}");
    let e = err("quit = '^\\s*(quit|exit)\\s*$'", "");
    assert!(e.contains("`commands.quit`: missing"), "{e}");
}

/// Not a test on its own: the child process of `memory_survives_sigkill`, which runs it with
/// `ADVERB_MEMORY_CHILD` set. It records turns until it is killed.
#[test]
fn memory_child_writer() {
    let Ok(path) = std::env::var("ADVERB_MEMORY_CHILD") else {
        return;
    };
    use std::io::Write;
    let mut mem = Memory::open(std::path::Path::new(&path)).unwrap();
    let state = State {
        mood: Mood {
            emotion: "joy".into(),
            intensity: 0.5,
        },
        physical: "neutral".into(),
    };
    let id = mem.begin("Ada", &state).unwrap();
    for n in 1..=100_000 {
        let input = format!("sentence {n}");
        mem.record_turn(
            id,
            &TurnRecord {
                input: Some(&input),
                reply: Some("ok"),
                keywords: vec![],
                ..TurnRecord::default()
            },
            &state,
        )
        .unwrap();
        // Said only after the commit returned: every turn announced must survive the kill.
        println!("committed {n}");
        std::io::stdout().flush().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

#[test]
fn memory_survives_sigkill() {
    use std::io::{BufRead, BufReader};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("memory.sqlite");
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "cognition::memory_child_writer",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("ADVERB_MEMORY_CHILD", &path)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut committed = 0;
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    while committed < 40 {
        let line = lines.next().expect("the child stopped early").unwrap();
        if let Some(n) = line.strip_prefix("committed ") {
            committed = n.parse().unwrap();
        }
    }
    // Mid-session, without warning.
    child.kill().unwrap();
    child.wait().unwrap();
    let mem = Memory::open(&path).unwrap();
    let last = mem.last_interaction("Ada").unwrap().unwrap();
    assert!(
        last.turns >= committed,
        "{} turns kept, {committed} committed",
        last.turns
    );
    let turns = mem.turns(last.id).unwrap();
    assert_eq!(turns.len() as i64, last.turns);
    for (i, (input, _)) in turns.iter().enumerate() {
        assert_eq!(
            input.as_deref(),
            Some(format!("sentence {}", i + 1).as_str())
        );
    }
    assert_eq!(
        last.ended, None,
        "killed mid-session: the interaction never ended"
    );
}

#[test]
fn memory_migrates_and_refuses_a_newer_schema() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("memory.sqlite");
    let mut mem = Memory::open(&path).unwrap();
    assert_eq!(mem.version().unwrap(), 3);
    let state = State {
        mood: Mood {
            emotion: "joy".into(),
            intensity: 0.5,
        },
        physical: "neutral".into(),
    };
    mem.begin("Ada", &state).unwrap();
    mem.set_predicate("Ada", "topic", "music").unwrap();
    mem.set_predicate("Ada", "topic", "robots").unwrap();
    assert_eq!(
        mem.predicates("Ada").unwrap(),
        [("topic".to_string(), "robots".to_string())]
    );
    drop(mem);
    // Reopening runs no migration twice and keeps the data.
    let mem = Memory::open(&path).unwrap();
    assert_eq!(mem.predicates("Ada").unwrap().len(), 1);
    drop(mem);
    let db = rusqlite::Connection::open(&path).unwrap();
    db.pragma_update(None, "user_version", 99).unwrap();
    drop(db);
    let e = Memory::open(&path).err().unwrap().to_string();
    assert!(
        e.contains("schema version 99 is newer than this adverb's 3"),
        "{e}"
    );
}

/// Every parameter type varies with intensity: an int table rounds, words go by threshold, a
/// points table moves point by point; the effects accept every corner at load.
#[test]
fn every_parameter_type_varies_with_intensity() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../effect-specs/rules/default.toml"
    ))
    .unwrap()
    .replace(
        "params = { steps = 3, keep_duration = true,",
        "params = { steps = { intensity = [[0, 2], [1, 6]] }, keep_duration = true,",
    )
    .replace(
        "params = { gains = { intensity =",
        "params = { boundary = { intensity = [[0.0, \"clamp\"], [0.6, \"reflect\"]] }, gains = { intensity =",
    );
    let rules = Rules::parse(&text, std::path::Path::new("r.toml")).unwrap();
    let effects = crate::support::effects_with_fixtures();
    rules.check_effects(effects).unwrap();
    let mut m = Mind::new(rules);
    let at = |m: &mut Mind, intensity: f64| {
        m.set_state(State {
            mood: Mood {
                emotion: "anger".into(),
                intensity,
            },
            physical: "neutral".into(),
        });
        let chain = m.chain();
        (
            chain[0].params["steps"].clone(),
            chain[2].params["boundary"].clone(),
        )
    };
    // 2 + 0.5 x 4 = 4; 2 + 0.75 x 4 = 5.
    assert_eq!(
        at(&mut m, 0.5),
        (Value::Int(4), Value::Text("clamp".into()))
    );
    assert_eq!(
        at(&mut m, 0.75),
        (Value::Int(5), Value::Text("reflect".into()))
    );
    // A word the effect does not take is caught at load, with the corner that has it.
    let bad = text.replace("\"reflect\"]] }", "\"mirror\"]] }");
    let rules = Rules::parse(&bad, std::path::Path::new("r.toml")).unwrap();
    let e = rules.check_effects(effects).unwrap_err().to_string();
    assert!(e.contains("mirror"), "{e}");
    assert!(e.contains("(in the shared chain, at intensity 0.6)"), "{e}");
}

#[test]
fn an_out_of_range_corner_of_a_table_names_its_chain_and_intensity() {
    let effects = crate::support::effects_with_fixtures();
    let text = default_text();
    // Sadness's resample rate: 1 at calm, then 6 at intensity 1 (the spec allows 0.2..5).
    let bad = text.replacen(
        "params = { rate = { intensity = [[0.0, 1.0], [1.0, 0.5]] } }",
        "params = { rate = { intensity = [[0.0, 1.0], [1.0, 6.0]] } }",
        1,
    );
    assert_ne!(bad, text);
    let rules = Rules::parse(&bad, std::path::Path::new("r.toml")).unwrap();
    let e = rules.check_effects(effects).unwrap_err().to_string();
    assert!(
        e.contains("6 is outside")
            && e.contains("(in the chain of emotion sadness, at intensity 1)"),
        "{e}"
    );
}

/// The default rules' text, for tests that edit a copy.
fn default_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../effect-specs/rules/default.toml"
    ))
    .unwrap()
}

fn at(m: &mut Mind, emotion: &str, intensity: f64, physical: &str) -> (Vec<String>, Vec<String>) {
    m.set_state(State {
        mood: Mood {
            emotion: emotion.into(),
            intensity,
        },
        physical: physical.into(),
    });
    let (chain, why) = m.chain_with_reasons();
    let effects = crate::support::effects_with_fixtures();
    (chain.iter().map(|s| s.args(effects)).collect(), why)
}

#[test]
fn chains_by_emotion_region_and_physical_state() {
    let mut m = mind();
    // Calm is neutral: whatever the emotion, the motion as authored, only smoothed.
    for e in ["joy", "sadness", "anger"] {
        let (chain, why) = at(&mut m, e, 0.0, "neutral");
        assert_eq!(chain, ["kb-interp keep_duration=true steps=3"], "{e}");
        assert!(why[0].starts_with("the chain of region calm"), "{why:?}");
    }
    // Sadness has its own chain: slower (rate 1 - 0.75 x 0.5) and sinking (posture 0.75 x 0.6).
    let (chain, why) = at(&mut m, "sadness", 0.75, "neutral");
    assert!(
        why[0].starts_with("the chain of emotion sadness, at intensity 0.75"),
        "{why:?}"
    );
    assert!(
        chain.contains(&"resample rate=0.625".to_string()),
        "{chain:?}"
    );
    assert!(
        chain.contains(&"posture posture=tired weight=0.45".to_string()),
        "{chain:?}"
    );
    // Anger moves by the shared chain; the rage shake applies only in rage, and says so.
    let (chain, why) = at(&mut m, "anger", 0.5, "neutral");
    assert_eq!(chain.len(), 3, "{chain:?}");
    assert!(why[0].starts_with("the shared chain"), "{why:?}");
    assert!(
        why[1].contains("left out waveshape")
            && why[1].contains("only for region rage (now anger)"),
        "{why:?}"
    );
    let (chain, why) = at(&mut m, "anger", 1.0, "neutral");
    // amplitude at 1.0: the table's last point, 0.1.
    assert!(
        chain[3].starts_with("waveshape amplitude=0.1 "),
        "{chain:?}"
    );
    assert!(
        why[1].contains("applies: for emotion anger, region rage"),
        "{why:?}"
    );
    // Each of the eight emotions moves differently at the same intensity.
    let mut chains: Vec<Vec<String>> = Vec::new();
    for e in [
        "joy",
        "sadness",
        "acceptance",
        "disgust",
        "fear",
        "anger",
        "surprise",
        "curiosity",
    ] {
        let (chain, _) = at(&mut m, e, 0.75, "neutral");
        assert!(
            !chains.contains(&chain),
            "{e} moves like another: {chain:?}"
        );
        chains.push(chain);
    }

    // A stage limited by physical state, and by a list of emotions, in a designer's copy.
    let text = default_text().replace(
        "# Rage shakes:",
        "[[chain.stage]]\neffect = \"resample\"\nphysical = \"tired\"\nemotion = [\"joy\", \"anger\"]\nparams = { rate = 0.8 }\n\n# Rage shakes:",
    );
    let mut m = Mind::new(Rules::parse(&text, std::path::Path::new("r.toml")).unwrap());
    let (chain, _) = at(&mut m, "joy", 0.5, "tired");
    assert!(
        chain.contains(&"resample rate=0.8".to_string()),
        "{chain:?}"
    );
    let (chain, why) = at(&mut m, "joy", 0.5, "neutral");
    assert!(
        !chain.contains(&"resample rate=0.8".to_string()),
        "{chain:?}"
    );
    assert!(
        why.iter()
            .any(|w| w.contains("only for physical tired (now neutral)")),
        "{why:?}"
    );
    let (chain, _) = at(&mut m, "curiosity", 0.5, "tired");
    assert!(
        !chain.contains(&"resample rate=0.8".to_string()),
        "{chain:?}"
    );
}

#[test]
fn the_whole_file_is_checked_at_load() {
    let good = default_text();
    let path = std::path::Path::new("rules.toml");
    let line_of =
        |text: &str, needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let err = |from: &str, to: &str| {
        assert!(good.contains(from), "{from}");
        let text = good.replacen(from, to, 1);
        let e = Rules::parse(&text, path).unwrap_err().to_string();
        (e, text)
    };
    // Motion names: in actions, emotions, gestures and greet_motion, with the nearest.
    let (e, text) = err("motion = \"dance\"", "motion = \"dnace\"");
    assert!(
        e.starts_with(&format!(
            "rules.toml:{}:1: `action.dance.motion`",
            line_of(&text, "motion = \"dnace\"")
        )),
        "{e}"
    );
    assert!(
        e.contains("no bundled `dnace` (did you mean `dance`? bundled: bow, cower, dance,"),
        "{e}"
    );
    let (e, _) = err(
        "gestures = [\"wave-right-arm\",",
        "gestures = [\"wave-left-arm\",",
    );
    assert!(
        e.contains(
            "`conversation.gestures`: no bundled `wave-left-arm` (did you mean `wave-right-arm`?"
        ),
        "{e}"
    );
    let (e, _) = err("greet_motion = \"greet\"", "greet_motion = \"greeet\"");
    assert!(
        e.contains("`start.greet_motion`") && e.contains("did you mean `greet`?"),
        "{e}"
    );
    let (e, _) = err("motion = \"push-ups\"", "motion = \"pushups\"");
    assert!(
        e.contains("`emotion.anger.motion`") && e.contains("did you mean `push-ups`?"),
        "{e}"
    );
    let (e, _) = err("motion = \"dance\"", "motion = \"/no/such/move.csv\"");
    assert!(
        e.contains("`action.dance.motion`: /no/such/move.csv"),
        "{e}"
    );
    // Duplicate names, naming the first.
    let (e, text) = err("name = \"praise\"", "name = \"insult\"");
    assert!(
        e.contains(&format!(
            "`trigger.insult.name`: `insult` is declared twice (first at line {})",
            line_of(&text, "name = \"insult\"") - 1
        )),
        "{e}"
    );
    let (e, _) = err("name = \"greet\"", "name = \"dance\"");
    assert!(
        e.contains("`action.dance.name`: `dance` is declared twice"),
        "{e}"
    );
    // A command whose pattern captures less than it needs.
    let (e, _) = err(
        "set_mood = '^\\s*set mood (\\w+)\\s*$'",
        "set_mood = '^\\s*set mood \\w+\\s*$'",
    );
    assert!(
        e.contains("`commands.set_mood`: needs 1 group ( … ) to capture the physical state, has 0"),
        "{e}"
    );
    let (e, _) = err(
        "set_emotion = '^\\s*set emotion (\\w+) ([0-9.]+)\\s*$'",
        "set_emotion = '^\\s*set emotion (\\w+) [0-9.]+\\s*$'",
    );
    assert!(
        e.contains("needs 2 groups ( … ) to capture the emotion and the intensity, has 1"),
        "{e}"
    );
    // Opposites: the emotion that is wrong is blamed; an unknown one lists the declared.
    let (e, text) = err("opposite = \"anger\"", "opposite = \"fear\"");
    assert!(
        e.starts_with(&format!(
            "rules.toml:{}:1: `emotion.fear.opposite`: `fear` cannot be its own opposite",
            line_of(&text, "name = \"fear\"") + 1
        )),
        "{e}"
    );
    let (e, _) = err("opposite = \"anger\"", "opposite = \"angr\"");
    assert!(
        e.contains("no emotion `angr` is declared (did you mean `anger`? declared: joy, sadness,"),
        "{e}"
    );
    // An unknown posture: its line, one prefix, the bundled ones.
    let (e, text) = err(
        "posture = \"tired\"\nweight",
        "posture = \"downcast\"\nweight",
    );
    assert_eq!(
        e,
        format!(
            "rules.toml:{}:1: `physical.tired.posture`: no bundled `downcast` (bundled: energetic, neutral, tired; or give a path to a .csv file)",
            line_of(&text, "posture = \"downcast\"")
        )
    );
    // ...and one a chain stage names, with the stage's key.
    let (e, _) = err(
        "posture = \"tired\", weight = { intensity",
        "posture = \"tird\", weight = { intensity",
    );
    assert!(e.contains("`chain.emotion.sadness.stage.posture.params.posture`: no bundled `tird` (did you mean `tired`?"), "{e}");
    // Stage limits name declared things.
    let (e, _) = err("region = \"rage\"", "region = \"rgae\"");
    assert!(
        e.contains("`chain.stage.waveshape.region`: unknown region `rgae` (did you mean `rage`?"),
        "{e}"
    );
    let (e, _) = err(
        "[[chain.emotion.fear.stage]]",
        "[[chain.emotion.faer.stage]]",
    );
    assert!(
        e.contains("`chain.emotion.faer`: unknown emotion `faer` (did you mean `fear`?"),
        "{e}"
    );
    let (e, _) = err("emotion = \"anger\"\nregion", "emotion = \"angry\"\nregion");
    assert!(
        e.contains("unknown emotion `angry` (did you mean `anger`?"),
        "{e}"
    );
    // A trigger that overlaps another: a warning with the phrase that fires both.
    assert!(
        Rules::default_rules().warnings.is_empty(),
        "{:?}",
        Rules::default_rules().warnings
    );
    let text = good.replace(
        "# Context variables",
        "[[trigger]]\nname = \"scary\"\npattern = '\\b(scary|spooky)\\b'\nemotion = \"fear\"\n\n# Context variables",
    );
    let rules = Rules::parse(&text, path).unwrap();
    assert_eq!(
        rules.warnings,
        [format!(
            "rules.toml:{}: warning: trigger `scary` and trigger `threat` (line {}) both fire on \"scary\": fear moves two steps",
            line_of(&text, "name = \"scary\"") - 1,
            line_of(&text, "name = \"threat\"") - 1
        )]
    );
    // Known lists are plain words, not Rust's debug format.
    let mut m = Mind::new(Rules::default_rules());
    let r = m.turn(&say("set mood sleepy"));
    assert_eq!(
        r.fired,
        ["no physical state `sleepy` (known: energetic, neutral, tired)"]
    );
}

#[test]
fn two_sessions_on_one_memory_file_lose_no_turn() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("memory.sqlite");
    Memory::open(&path).unwrap();
    let state = State {
        mood: Mood {
            emotion: "joy".into(),
            intensity: 0.25,
        },
        physical: "neutral".into(),
    };
    // Two sessions (two `chat`s, or chat and the studio) writing turns as fast as they can.
    let sessions: Vec<_> = ["Ada", "Bo"]
        .into_iter()
        .map(|name| {
            let (path, state) = (path.clone(), state.clone());
            std::thread::spawn(move || {
                let mut mem = Memory::open(&path).unwrap();
                let id = mem.begin(name, &state).unwrap();
                for i in 0..300 {
                    let input = format!("line {i}");
                    let turn = TurnRecord {
                        input: Some(&input),
                        ..TurnRecord::default()
                    };
                    mem.record_turn(id, &turn, &state).unwrap();
                }
                mem.end(id, &state).unwrap();
            })
        })
        .collect();
    for s in sessions {
        s.join().expect("no turn failed with `database is locked`");
    }
    let mem = Memory::open(&path).unwrap();
    assert_eq!(mem.history(None).unwrap().len(), 600);
}

#[test]
fn a_damaged_memory_file_is_refused_untouched_with_how_to_recover_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("memory.sqlite");
    {
        let mut mem = Memory::open(&path).unwrap();
        let state = State {
            mood: Mood {
                emotion: "joy".into(),
                intensity: 0.25,
            },
            physical: "neutral".into(),
        };
        for name in 0..200 {
            mem.begin(&format!("person {name}"), &state).unwrap();
        }
    }
    // Into the WAL's checkpointed file: overwrite one page (4096 bytes) past the header.
    let mut bytes = std::fs::read(&path).unwrap();
    assert!(bytes.len() > 3 * 4096, "{} bytes", bytes.len());
    bytes[2 * 4096..3 * 4096].fill(0x5a);
    std::fs::write(&path, &bytes).unwrap();
    let e = Memory::open(&path)
        .err()
        .expect("a damaged file is refused")
        .to_string();
    assert!(
        e.contains("is damaged") && e.contains(".recover | sqlite3 recovered.sqlite"),
        "{e}"
    );
    assert_eq!(
        std::fs::read(&path).unwrap(),
        bytes,
        "nothing written to it"
    );
}

#[test]
fn rules_that_would_eat_memory_or_time_are_refused_at_their_line() {
    let parse = |text: &str| Rules::parse(text, std::path::Path::new("r.toml"));
    let default = default_text();
    let trigger = |pattern: &str| {
        format!(
            "[[trigger]]\nname = \"huge\"\npattern = '{pattern}'\nemotion = \"fear\"\n\n{default}"
        )
    };
    // One pattern that compiles to megabytes: refused, at its trigger.
    let e = parse(&trigger(r"\w{50}x")).unwrap_err().to_string();
    assert!(
        e.starts_with("r.toml:3:1: `trigger.huge.pattern`: compiles to more than 256 KiB"),
        "{e}"
    );
    // An ordinary pattern is far inside the limit.
    parse(&trigger(r"\b(scared|afraid|frightened)\b")).unwrap();
    // Too many patterns.
    let many: String = (0..1001)
        .map(|i| format!("[[trigger]]\nname = \"t{i}\"\npattern = 'w{i}'\nemotion = \"fear\"\n\n"))
        .collect();
    let e = parse(&format!("{many}{default}")).unwrap_err().to_string();
    assert!(
        e.contains("patterns (actions, triggers and captures): a rules file holds at most 1000"),
        "{e}"
    );
    // An intensity table of 200 000 points: refused at its key, not evaluated for 27 s.
    let points: Vec<String> = (0..200_000)
        .map(|i| format!("[{}, 1.0]", i as f64 / 200_000.0))
        .collect();
    let at = default.find("params = { rate = { intensity = ").unwrap();
    let end = at + default[at..].find('\n').unwrap();
    let long = format!(
        "{}params = {{ rate = {{ intensity = [{}] }} }}{}",
        &default[..at],
        points.join(", "),
        &default[end..]
    );
    let started = std::time::Instant::now();
    let e = parse(&long).unwrap_err().to_string();
    assert!(
        e.contains("200000 points: an intensity table has at most 1000"),
        "{e}"
    );
    let line = default[..at].lines().count() + 1;
    assert!(e.starts_with(&format!("r.toml:{line}:")), "{e}");
    println!("refused in {:.2} s", started.elapsed().as_secs_f64());
}

#[test]
fn a_backspace_pattern_is_warned_about_and_paths_are_from_the_rules_folder() {
    let dir = tempfile::tempdir().unwrap();
    let default = default_text();
    // `\b` in double quotes is a backspace: the file loads, the warning says why it never fires.
    let text = format!(
        "[[trigger]]\nname = \"kind\"\npattern = \"\\b(kind|sweet)\\b\"\nemotion = \"joy\"\n\n{default}"
    );
    let rules = Rules::parse(&text, &dir.path().join("r.toml")).unwrap();
    let warning = rules
        .warnings
        .iter()
        .find(|w| w.contains("trigger.kind.pattern"))
        .unwrap_or_else(|| panic!("{:?}", rules.warnings));
    assert!(
        warning.contains("r.toml:1: warning:")
            && warning.contains("U+0008")
            && warning.contains("write the pattern in single quotes"),
        "{warning}"
    );
    // Other patterns no typed line matches as meant: a space at the trimmed sentence's edge,
    // and one that matches the empty sentence (so every sentence).
    for (pattern, says) in [
        (
            r"^\s+hello",
            "wants a space at the sentence's edge (`^\\s`)",
        ),
        (r"bye $", "wants a space at the sentence's edge (` $`)"),
        (
            r"(kind|)",
            "matches an empty sentence, so it fires on every sentence",
        ),
    ] {
        let text = format!(
            "[[trigger]]\nname = \"kind\"\npattern = '{pattern}'\nemotion = \"joy\"\n\n{default}"
        );
        let rules = Rules::parse(&text, &dir.path().join("r.toml")).unwrap();
        assert!(
            rules.warnings.iter().any(|w| w.starts_with(&format!(
                "{}:1: warning: `trigger.kind.pattern` {says}",
                dir.path().join("r.toml").display()
            ))),
            "{pattern}: {:?}",
            rules.warnings
        );
    }
    // `^\s*` allows no space: no warning.
    let text = format!(
        "[[trigger]]\nname = \"kind\"\npattern = '^\\s*kind'\nemotion = \"joy\"\n\n{default}"
    );
    let rules = Rules::parse(&text, &dir.path().join("r.toml")).unwrap();
    assert!(
        !rules.warnings.iter().any(|w| w.contains("trigger.kind")),
        "{:?}",
        rules.warnings
    );
    // The bundled rules warn about none of their patterns.
    assert!(Rules::default_rules().warnings.is_empty());
    // A motion named by a relative path is found beside the rules file, wherever adverb runs.
    let folder = dir.path().join("shy");
    std::fs::create_dir_all(folder.join("motions")).unwrap();
    std::fs::copy(
        crate::support::repo().join("motions/bow.csv"),
        folder.join("motions/hide.csv"),
    )
    .unwrap();
    let with_motion = default.replacen(
        "greet_motion = \"greet\"",
        "greet_motion = \"motions/hide.csv\"",
        1,
    );
    assert_ne!(with_motion, default);
    let rules = Rules::parse(&with_motion, &folder.join("shy.toml")).unwrap();
    let hide = folder.join("motions/hide.csv").display().to_string();
    assert_eq!(rules.greet_motion, hide);
    adverb_motion::formats::basic_motion(&rules.greet_motion).unwrap();
    // Not found: the message names where it looked.
    let e = Rules::parse(&with_motion, &dir.path().join("elsewhere.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&dir.path().join("motions/hide.csv").display().to_string()),
        "{e}"
    );
}

#[test]
fn guards_pick_an_alternative_by_the_state_before_the_sentence() {
    let mut m = mind();
    m.set_interacting(true);
    // Joy: the dance plays, bound, and nothing stirred it (rule 6: 0.25 − 0.25 = 0).
    let r = m.turn(&say("dance"));
    assert_eq!((r.motion.as_deref(), r.flow), (Some("dance"), Flow::Bound));
    assert!(r.fired[0].contains("the fallback at line"), "{:?}", r.fired);
    assert_eq!(r.state.mood.intensity, 0.0);
    // Afraid (a threat: fear starts at one step, 0.25), the robot cowers, free, and the
    // refusal stirs fear one more step (0.5) instead of letting it decay.
    let r = m.turn(&say("you are a monster"));
    assert_eq!(r.state.mood.emotion, "fear");
    let r = m.turn(&say("dance for me"));
    assert_eq!((r.motion.as_deref(), r.flow), (Some("cower"), Flow::Free));
    assert_eq!(
        (r.state.mood.emotion.as_str(), r.state.mood.intensity),
        ("fear", 0.5)
    );
    assert!(
        r.fired[0].contains("cower (the alternative at line")
            && r.fired[0].contains("for emotion fear"),
        "{:?}",
        r.fired
    );
    assert!(
        r.fired.iter().all(|f| !f.contains("nothing stirred")),
        "{:?}",
        r.fired
    );
    assert_eq!(r.keywords, ["dance"]);
}

#[test]
fn guards_are_checked_at_load() {
    let good = default_text();
    let path = std::path::Path::new("rules.toml");
    let err = |from: &str, to: &str| {
        assert!(good.contains(from), "{from}");
        Rules::parse(&good.replacen(from, to, 1), path)
            .unwrap_err()
            .to_string()
    };
    let line_of = |needle: &str| good.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let guard = "when = { emotion = \"fear\" }";
    // An unknown name in `when`, at its line, with the nearest.
    let e = err(guard, "when = { emotion = \"faer\" }");
    assert!(
        // The key's own line and column, inside the inline table.
        e.contains(&format!(
            "rules.toml:{}:10: `action.dance.alternative.1.when.emotion`",
            line_of(guard)
        )) && e.contains("did you mean `fear`"),
        "{e}"
    );
    let e = err(guard, "when = { region = \"terrorr\" }");
    assert!(e.contains("unknown region `terrorr`"), "{e}");
    // A `stir` of an emotion that is not declared.
    let e = err("stir = \"fear\"", "stir = \"dread\"");
    assert!(
        e.contains("`action.dance.alternative.1.stir`: unknown emotion `dread`"),
        "{e}"
    );
    // An alternative after an unguarded one is never chosen.
    let e = err(guard, "");
    assert!(
        e.contains("has no `when`, so it always applies") || e.contains("never chosen"),
        "{e}"
    );
    // An action without any motion.
    let e = err("goodbye)\\b'\nmotion = \"greet\"", "goodbye)\\b'");
    assert!(
        e.contains("`action.greet.motion`: an action needs a motion"),
        "{e}"
    );
    // Alternatives without a fallback are fine: the action fires only in their states.
    let only_afraid = good.replacen("motion = \"dance\"\nflow = \"bound\"\n", "", 1);
    let mut m = Mind::new(Rules::parse(&only_afraid, path).unwrap());
    m.set_interacting(true);
    let r = m.turn(&say("dance"));
    assert_eq!(r.motion.as_deref(), Some("wave-right-arm"), "{:?}", r.fired);
    assert!(
        r.fired[0].starts_with("action `dance` matches, but none of its alternatives applies"),
        "{:?}",
        r.fired
    );
    // `flow` without a motion of its own.
    let e = err("motion = \"dance\"\n", "");
    assert!(
        e.contains("`action.dance.flow`: belongs with a motion"),
        "{e}"
    );
    // An emotion's alternative: by region, not stirring.
    let fear = "motion = \"bow\"\n\n[[emotion]]\nname = \"anger\"";
    let shows = "motion = \"bow\"\n\n[[emotion.alternative]]\nwhen = { region = \"terror\" }\nmotion = \"cower\"\n\n[[emotion]]\nname = \"anger\"";
    let rules = Rules::parse(&good.replacen(fear, shows, 1), path).unwrap();
    let mut m = Mind::new(rules);
    m.set_interacting(true);
    let r = m.turn(&say("you are a monster"));
    assert_eq!(
        r.motion.as_deref(),
        Some("bow"),
        "apprehension: {:?}",
        r.fired
    );
    m.set_state(State {
        mood: Mood {
            emotion: "fear".into(),
            intensity: 0.5,
        },
        physical: "neutral".into(),
    });
    let r = m.turn(&say("you are a monster"));
    assert_eq!(r.state.mood.intensity, 0.75);
    assert_eq!(r.motion.as_deref(), Some("cower"), "terror: {:?}", r.fired);
    let e = Rules::parse(
        &good.replacen(
            fear,
            &shows.replace("motion = \"cower\"", "motion = \"cower\"\nstir = \"fear\""),
            1,
        ),
        path,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`emotion.fear.alternative.1.stir`"), "{e}");
}

#[test]
fn a_change_of_chain_blends_when_the_rules_say_so() {
    // Default: no blend, the thesis's behaviour.
    let mut m = mind();
    m.set_interacting(true);
    assert_eq!(m.turn(&say("you are stupid")).blend, None);
    // With blend_s, a turn that changes the emotion and the chain (joy 0.25 to sadness: the
    // opposite lowers joy below 0, it flips to sadness 0.75, which has a chain of its own)
    // blends from joy's; joy to anger at one intensity shares the shared chain: no blend.
    let text = default_text().replace(
        "# Reserved direct commands",
        "[transitions]\nblend_s = 0.5\n\n# Reserved direct commands",
    );
    let rules = Rules::parse(&text, std::path::Path::new("blend.toml")).unwrap();
    assert_eq!(rules.blend_s, 0.5);
    let mut m = Mind::new(rules.clone());
    m.set_interacting(true);
    let joy = m.chain();
    let r = m.turn(&say("that is sad"));
    assert_eq!(r.state.mood.emotion, "sadness");
    let blend = r.blend.expect("joy to sadness blends");
    assert_eq!((blend.from, blend.seconds), (joy, 0.5));
    assert!(
        r.chain_why
            .iter()
            .any(|w| w.contains("blends in over 0.5 s from the chain of joy (serenity, neutral)")),
        "{:?}",
        r.chain_why
    );
    let mut m = Mind::new(rules);
    m.set_interacting(true);
    let r = m.turn(&say("you are stupid"));
    assert_eq!((r.state.mood.emotion.as_str(), r.blend), ("anger", None));
    m.set_state(State {
        mood: Mood {
            emotion: "anger".into(),
            intensity: 0.5,
        },
        physical: "neutral".into(),
    });
    // "hello" greets and stirs nothing: anger decays 0.5 → 0.25, annoyance: a new region.
    assert!(m.turn(&say("hello")).blend.is_some());
    // The same region again (annoyance 0.25, a gesture that stirs nothing decays it to 0 —
    // calm is a region too); so set it and ask for a motion by command instead.
    m.set_state(State {
        mood: Mood {
            emotion: "anger".into(),
            intensity: 0.25,
        },
        physical: "neutral".into(),
    });
    assert_eq!(m.turn(&say("play greet")).blend, None);
    for bad in ["-1", "11"] {
        let text = default_text().replace(
            "# Reserved direct commands",
            &format!("[transitions]\nblend_s = {bad}\n\n# Reserved direct commands"),
        );
        let e = Rules::parse(&text, std::path::Path::new("blend.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`transitions.blend_s`") && e.contains("within 0..=10 s"),
            "{e}"
        );
    }
}

#[test]
fn conversation_tests_run_rules_and_words_together_and_fail_readably() {
    use crate::support::adverb;
    // The bundled personality's tests and the thesis's rules 1-9, with no file named.
    let o = adverb(&["test-rules"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        out.contains("effect-specs/rules/tests/thesis.toml: 11 tests"),
        "{out}"
    );
    assert!(
        out.contains("  ok    rule 7: the opposite lowers two steps"),
        "{out}"
    );
    assert!(out.contains(" passed, 0 failed"), "{out}");
    // The shy robot: its own rules and AIML, from the tests file's folder.
    let o = adverb(&["test-rules", "tests/fixtures/shy-robot/shy.tests.toml"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains("6 passed, 0 failed"), "{out}");
    // A test that expects what the rules do not do: exit 1, the turn's line, every expectation
    // that failed, and what the robot did instead.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("wrong.toml");
    std::fs::write(
        &file,
        "[[test]]\nname = \"afraid, it dances anyway\"\nstart = \"fear:0.5\"\n\n\
         [[test.turn]]\nsay = \"dance\"\nmotion = \"dance\"\nintensity = 0.25\nreply = 'here I go'\n",
    )
    .unwrap();
    let o = adverb(&["test-rules", file.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    let at = format!("{}:5: turn 1 \"dance\":", file.display());
    for line in [
        "  FAIL  afraid, it dances anyway (line 1)",
        at.as_str(),
        "motion: expected dance, got cower",
        "intensity: expected 0.25 ± 0.000001, got 0.75",
        "reply: expected to match /here I go/, got \"No, please. I am too scared to dance right now.\"",
        "fired: rule 3, action `dance`: cower (the alternative at line",
        "0 passed, 1 failed",
    ] {
        assert!(out.contains(line), "{line}\n{out}");
    }
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 conversation test(s) failed"));
}

#[test]
fn the_lint_names_the_stage_behind_each_clamp_and_channels_are_checked_at_load() {
    use crate::support::adverb;
    // Terror's own chain is one posture that raises the left arm by 90° (arms-up: 90 against
    // the home's 0). Greet's highest keyframe holds left_shoulder_flexion at 150, so in terror
    // the arm is asked for 240: 60° past 180. The tired and energetic states add their own
    // postures after it (+8 × 0.8 and +15 × 0.8): 66.4 and 72, still blamed on stage 1.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("arms-up.csv"),
        "left_shoulder_flexion\n90\n",
    )
    .unwrap();
    let rules = default_text().replace(
        "# Calm (intensity 0",
        "[[chain.region.terror.stage]]\neffect = \"posture\"\nparams = { posture = \"arms-up.csv\", weight = 1.0 }\n\n# Calm (intensity 0",
    );
    let file = dir.path().join("rules.toml");
    std::fs::write(&file, &rules).unwrap();
    let line = rules
        .lines()
        .position(|l| l == "effect = \"posture\"")
        .unwrap()
        + 1;
    let o = adverb(&["explain", "--lint", "--rules", file.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let want = format!(
        "clamp  greet: left_shoulder_flexion up to 72.0° past its limits (0..180), from stage 1, \
         posture (line {line}); in fear 0.75 (terror), energetic; fear 0.75 (terror), neutral; \
         fear 0.75 (terror), tired; fear 1 (terror), energetic and 2 more states"
    );
    assert!(out.contains(&want), "{want}\n{out}");
    assert!(
        out.contains("lint: 8 motions (bow, cower, dance, flap-arms, greet, push-ups, shake-head, wave-right-arm) in 120 states"),
        "{out}"
    );
    // A channel name the robot does not have: refused at load, at the stage's line, with the
    // nearest joint and all of them.
    let typo = default_text().replace(
        "params = { mode = \"add\", preset = \"sine\", cycles_per_second = 3.0,",
        "params = { channels = \"rigth_elbow, neck\", mode = \"add\", preset = \"sine\", cycles_per_second = 3.0,",
    );
    std::fs::write(&file, &typo).unwrap();
    // The value's own line and column.
    let (line, text) = typo
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains("rigth_elbow"))
        .unwrap();
    let column = text.find("\"rigth").unwrap() + 1;
    let o = adverb(&["explain", "--rules", file.to_str().unwrap(), "hello"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        e.contains(&format!(
            "rules.toml:{}:{column}: `waveshape.params.channels`: no joint `rigth_elbow` on the KHR-1 \
             (did you mean `right_elbow`? its joints: left_shoulder_rotation,",
            line + 1
        )),
        "{e}"
    );
}

/// The rules are checked against the robot in use when they load: a posture or a motion of
/// another robot is an error that names it and its line, not a motion skipped at play time.
#[test]
fn the_rules_are_checked_against_the_robot_in_use() {
    use crate::support::{adverb, repo};
    // The Poppy's robot file without its own motions and postures (`motions = …`), beside its
    // URDF: a robot for which the bundled rules' motions and postures are the KHR-1's.
    let robots = tempfile::tempdir().unwrap();
    let bundled = repo().join("motions/robots");
    std::fs::copy(
        bundled.join("poppy-humanoid.urdf"),
        robots.path().join("poppy-humanoid.urdf"),
    )
    .unwrap();
    let file = std::fs::read_to_string(bundled.join("poppy-humanoid.toml")).unwrap();
    assert!(file.contains("\nmotions = \"poppy-humanoid\"\n"));
    let bare = robots.path().join("bare-poppy.toml");
    std::fs::write(
        &bare,
        file.replace("\nmotions = \"poppy-humanoid\"\n", "\n"),
    )
    .unwrap();
    let poppy = ["--robot", bare.to_str().unwrap()];
    // The bundled rules are the KHR-1's: the sadness chain's posture stage (its own line and
    // column) sets KHR-1 joints.
    let text = default_text();
    let (line, posture_line) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.starts_with("params = { posture = \"tired\""))
        .unwrap();
    let column = posture_line.find("\"tired\"").unwrap() + 1;
    let o = adverb(&[&["explain", "hello"][..], &poppy].concat());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        e.contains(&format!(
            "default.toml:{}:{column}: `posture.params.posture`: posture `tired` sets no joint \
             `left_shoulder_flexion` on the Poppy Humanoid",
            line + 1
        )),
        "{e}"
    );
    // Without the postures, the first motion the rules can play is the greeting's.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("rules.toml");
    let no_postures = text
        .replace("posture = \"tired\"\n", "posture = \"\"\n")
        .replace("posture = \"energetic\"\n", "posture = \"\"\n")
        .replace(
            "[[chain.emotion.sadness.stage]]\neffect = \"posture\"\nparams = { posture = \"tired\", weight = { intensity = [[0.0, 0.0], [1.0, 0.6]] } }\n",
            "",
        );
    assert!(!no_postures.contains("posture = \"tired\""));
    std::fs::write(&file, &no_postures).unwrap();
    let rules = file.to_str().unwrap();
    let o = adverb(&[&["explain", "--rules", rules, "hello"][..], &poppy].concat());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        e.contains(
            "`greet_motion`: motion `greet` drives no joint `left_shoulder_rotation` on the Poppy \
             Humanoid"
        ) && e.contains("it is another robot's motion"),
        "{e}"
    );
    // On the KHR-1 the same rules load, and on the bundled Poppy, whose own motions and
    // postures they then name.
    for robot in ["khr1", "poppy-humanoid"] {
        let o = adverb(&["explain", "--rules", rules, "--robot", robot, "hello"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}
