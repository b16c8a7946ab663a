//! `adverb chat` end to end: scripted sessions through a pipe, checked in the transcript, the
//! simulator's frame log and the person memory; experiment mode and its report; a failing
//! plugin and a vanishing serial line survived.

use std::io::Write;
use std::path::Path;
use std::process::{Child, Output};

use adverb_cognition::Memory;
use adverb_motion::robot::RobotProfile;

use crate::support::{
    adverb, interrupt, khr1_home, repo, signal, sim_log_rows, spawn_adverb, start_sim,
    wait_for_turns,
};

/// Starts `adverb chat ARGS` with its input, output and errors piped.
fn spawn_chat(args: &[&str]) -> Child {
    spawn_adverb(&[&["chat"], args].concat())
}

/// Runs `adverb chat ARGS` with `input` piped in.
fn chat(args: &[&str], input: &str) -> Output {
    let mut child = spawn_chat(args);
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `adverb chat` on the bundled rules with `from` replaced by `to` (saved as `rules.toml` in
/// the folder returned), a fresh data folder there and `--record` into its `rec/`, with
/// `input` piped in.
fn chat_with_edited_rules(from: &str, to: &str, input: &str) -> (Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let rules = crate::support::default_rules();
    assert!(rules.contains(from), "{from}");
    let file = dir.path().join("rules.toml");
    std::fs::write(&file, rules.replacen(from, to, 1)).unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let args = [
        "--rules".to_string(),
        path("rules.toml"),
        "--data".into(),
        path("data"),
        "--record".into(),
        path("rec"),
    ];
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    (chat(&args, input), dir)
}

/// The state line printed after the turn whose input was `input` (the first such turn).
fn state_after<'a>(stdout: &'a str, input: &str) -> &'a str {
    answer_to(stdout, input)
        .into_iter()
        .find(|l| l.trim_start().starts_with('['))
        .unwrap_or_else(|| panic!("no state line after `{input}` in:\n{stdout}"))
}

/// The lines printed in answer to the first turn whose input was `input`. The performer's
/// notes are left out: they come from its own thread when a motion starts, so an earlier turn's
/// "motion played with limits" may land after any later input.
fn answer_to<'a>(stdout: &'a str, input: &str) -> Vec<&'a str> {
    let mut lines = stdout.lines().skip_while(|l| *l != format!("> {input}"));
    lines
        .next()
        .unwrap_or_else(|| panic!("no turn `{input}` in:\n{stdout}"));
    lines
        .take_while(|l| !l.starts_with("> "))
        .filter(|l| !l.starts_with("  note: motion played"))
        .collect()
}

/// A number after `key` in a state line (`bpm` comes after its number: `100 bpm`).
fn number(line: &str, key: &str) -> f64 {
    let words: Vec<&str> = line.split([' ', '·', '[', ']']).collect();
    let i = words
        .iter()
        .position(|w| w.starts_with(key))
        .unwrap_or_else(|| panic!("no `{key}` in {line}"));
    let w = if key == "bpm" {
        words[i - 1]
    } else {
        &words[i][key.len()..]
    };
    w.split(',').next().unwrap().parse().unwrap()
}

#[test]
fn a_scripted_session_greets_gets_angry_slouches_and_is_remembered() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let record = dir.path().join("rec");
    let args = [
        "--data",
        data.to_str().unwrap(),
        "--record",
        record.to_str().unwrap(),
        "--user",
        "ada",
    ];
    let script = "hello\nyou are stupid\nyou are stupid\nSET MOOD TIRED\ntell me about dancing\n";
    let o = chat(&args, script);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}\n{}", text(&o.stderr));

    // "hello" greets.
    let hello = state_after(&out, "hello");
    assert!(hello.contains("· greet (free flow)"), "{hello}");
    assert!(
        out.contains("Kay: "),
        "the bundled personality answers:\n{out}"
    );
    // Insults raise anger and the heartbeat, and make the gestures bigger and faster: the
    // resample rate (speed) and the middle multires gains (amplitude) rise with the intensity.
    let first = state_after(&out, "you are stupid");
    let second = out
        .split("> you are stupid")
        .nth(2)
        .and_then(|rest| rest.lines().find(|l| l.trim_start().starts_with('[')))
        .unwrap();
    assert!(first.contains("[anger 0.25 (annoyance)"), "{first}");
    assert!(second.contains("[anger 0.5 (anger)"), "{second}");
    assert!(number(second, "bpm") > number(first, "bpm"));
    assert!(number(second, "rate=") > number(first, "rate="));
    let gain = |l: &str| -> f64 {
        let g = l.split("gains=").nth(1).unwrap();
        g.split(',').nth(1).unwrap().parse().unwrap()
    };
    assert!(gain(second) > gain(first), "{first}\n{second}");
    // SET MOOD TIRED: the next motion slouches (the tired posture is its last stage).
    let tired = state_after(&out, "tell me about dancing");
    assert!(tired.contains("· tired ·"), "{tired}");
    assert!(
        tired.ends_with("→ posture posture=tired weight=0.8]"),
        "{tired}"
    );

    // The simulator's log holds the frames. The last motion's last frame slouches: the left
    // knee (slot 14, home 115; the tired posture's 133 at weight 0.8) is bent about 14 degrees
    // beyond home. Then the session's end sends the robot home: the last row is the home pose.
    let log = std::fs::read_to_string(record.join("sim-log.csv")).unwrap();
    let rows: Vec<Vec<f64>> = log
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 40, "{} frames logged", rows.len());
    let robot = RobotProfile::khr1();
    let knee = robot.joint("left_knee").unwrap().slot;
    let home = robot.home_positions();
    let slouch = rows[rows.len() - 2][3 + knee];
    let want = f64::from(home[knee]) + 0.8 * (133.0 - f64::from(home[knee]));
    assert!((slouch - want).abs() <= 1.0, "knee {slouch}, want {want}");
    let last: Vec<u8> = rows.last().unwrap()[3..].iter().map(|&v| v as u8).collect();
    assert_eq!(last, home, "the robot went home at the end");
    // Each turn's motion and a figure of the last one were recorded, labelled with the turn,
    // the emotion and the chain.
    let greet = std::fs::read_to_string(record.join("turn-001-joy-greet.csv")).unwrap();
    assert!(
        greet.starts_with("# turn 1: joy 0.5 (joy) · neutral · 100 bpm · greet · kb-interp "),
        "{greet}"
    );
    let figure = std::fs::read_to_string(record.join("last-motion.svg")).unwrap();
    // Turn 5 ("tell me about dancing") stirs nothing: anger 0.5 decays to 0.25.
    assert!(
        figure.contains("turn 5: anger 0.25 (annoyance) · tired · 85 bpm · wave-right-arm"),
        "the figure's title"
    );

    // The person memory: one ended interaction with the turns (not the command), keywords
    // and the state it ended in.
    let memory = Memory::open(&data.join("memory.sqlite")).unwrap();
    let i = memory.last_interaction("ada").unwrap().unwrap();
    assert!(i.ended.is_some());
    assert_eq!(i.turns, 4);
    assert!(
        i.keywords.contains(&"insult".to_string()),
        "{:?}",
        i.keywords
    );
    assert!(
        i.keywords.contains(&"greet".to_string()),
        "{:?}",
        i.keywords
    );
    assert_eq!(i.state.physical, "tired");
    let turns = memory.turns(i.id).unwrap();
    assert_eq!(turns[0].0.as_deref(), Some("hello"));

    // The next session with ada starts where this one ended (annoyed, tired), not afresh.
    let o = chat(&args, "hello again\n");
    let out = text(&o.stdout);
    let again = state_after(&out, "hello again");
    assert!(again.contains("· tired ·"), "{again}");
    assert!(again.trim_start().starts_with("[anger"), "{again}");
}

#[test]
fn experiment_mode_hides_the_state_logs_trials_and_reports() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("trials.csv");
    let args = [
        "--data",
        dir.path().to_str().unwrap(),
        "--experiment",
        "--log",
        log.to_str().unwrap(),
        "--no-wait",
    ];
    // Three motions: greet (joy), push-ups (anger), bow (sadness, via "sad"); two right guesses
    // (one as a region name), one wrong, and a word that is no emotion.
    // A bare GUESS is neither a trial nor a question to the chatbot.
    let script = "hello\nGUESS joy\nyou are stupid\nGUESS annoyance\nSHOW STATE\ni am sad\nGUESS happy\nGUESS\nGUESS fear\n";
    let o = chat(&args, script);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}");
    assert!(!out.contains("[joy"), "the state is hidden:\n{out}");
    assert!(
        text(&o.stderr).contains("GUESS <emotion> after each motion"),
        "the banner says how to guess"
    );
    // SHOW STATE says once why it is refused (it also said "command: show state" before).
    assert_eq!(
        answer_to(&out, "SHOW STATE"),
        ["  note: the state stays hidden in experiment mode"],
        "{out}"
    );
    let bare = answer_to(&out, "GUESS");
    assert!(
        bare.first().is_some_and(|l| l
            .starts_with("  note: GUESS needs the emotion you saw: GUESS <emotion> (one of: joy,")),
        "{out}"
    );
    assert!(!bare.iter().any(|l| l.starts_with("Kay:")), "{out}");
    assert!(out.contains("`happy` is no emotion of the rules"), "{out}");
    assert!(out.contains("guess recorded: anger"), "{out}");

    let r = adverb(&["experiment", "report", log.to_str().unwrap()]);
    let report = text(&r.stdout);
    assert!(r.status.success(), "{}", text(&r.stderr));
    // By hand: joy 1/1, anger 1/1, sadness 0/1 -> 2 of 3 = 66.7 %, short of 75 %.
    assert!(report.contains("| joy | 1 | 1 | 1 | 100.0 % |"), "{report}");
    assert!(
        report.contains("| sadness | 1 | 1 | 0 | 0.0 % |"),
        "{report}"
    );
    assert!(
        report.contains("success rate 66.7 % falls short of the thesis's criterion of 75 %"),
        "{report}"
    );
    let missing = adverb(&["experiment", "report", "no-such-log.csv"]);
    assert_eq!(missing.status.code(), Some(1));
}

/// The bundled rules with a trapping stage in the chain.
fn rules_with_a_trapping_stage(dir: &Path) -> std::path::PathBuf {
    let rules = std::fs::read_to_string(repo().join("effect-specs/rules/default.toml")).unwrap()
        + "\n[[chain.stage]]\neffect = \"hostile\"\nparams = { mode = \"trap\" }\n";
    let path = dir.join("rules.toml");
    std::fs::write(&path, rules).unwrap();
    path
}

#[test]
fn a_trapping_plugin_and_a_vanishing_line_never_end_the_session() {
    let dir = tempfile::tempdir().unwrap();
    let rules = rules_with_a_trapping_stage(dir.path());
    let specs = repo().join("tests/fixtures/specs");
    let o = chat(
        &[
            "--specs",
            specs.to_str().unwrap(),
            "--rules",
            rules.to_str().unwrap(),
            "--data",
            dir.path().to_str().unwrap(),
            "--vanish-after",
            "10",
        ],
        "hello\nyou are great\nwhat is your name\n",
    );
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}\n{}", text(&o.stderr));
    assert!(
        out.contains("note: plugin `hostile`: panicked: hostile plugin traps on purpose"),
        "the failing stage is named:\n{out}"
    );
    assert!(out.contains("stage skipped"));
    assert!(
        out.contains("serial line lost") && out.contains("continuing without motion"),
        "{out}"
    );
    // After the line is gone, the conversation goes on (and says the motion was not played).
    let after = out.split("> what is your name").nth(1).unwrap();
    assert!(after.contains("Kay: My name is Kay."), "{out}");
    assert!(after.contains("motion not played: no robot on"), "{out}");
}

#[test]
fn port_sim_is_the_simulator_as_for_play() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().to_str().unwrap();
    let o = chat(&["--port", "sim", "--data", data], "hello\n");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert!(
        format!("{stdout}{stderr}").contains(" simulator on "),
        "{stdout}{stderr}"
    );
    assert!(
        state_after(&stdout, "hello").contains("greet (free flow)"),
        "{stdout}"
    );
}

#[test]
fn bad_options_are_errors_before_the_session() {
    let o = chat(&["--rules", "no-such-rules"], "hello\n");
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("no bundled rules `no-such-rules`"));
    let o = chat(&["--port", "/dev/no-such-robot"], "hello\n");
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("/dev/no-such-robot"),
        "{}",
        text(&o.stderr)
    );
    let o = chat(&["--experiment"], "");
    assert_eq!(o.status.code(), Some(2), "clap: --experiment needs --log");
}

#[test]
fn ctrl_c_ends_the_session_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = spawn_chat(&["--data", dir.path().to_str().unwrap(), "--no-wait"]);
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(b"hello\n").unwrap();
    // The input stays open: only Ctrl-C (SIGINT) ends this session, mid-motion.
    let memory_file = dir.path().join("memory.sqlite");
    wait_for_turns(&memory_file, "guest", 1);
    interrupt(&child);
    let o = child.wait_with_output().unwrap();
    drop(stdin);
    assert_eq!(o.status.code(), Some(130), "{}", text(&o.stderr));
    let i = Memory::open(&memory_file)
        .unwrap()
        .last_interaction("guest")
        .unwrap()
        .unwrap();
    assert!(i.ended.is_some(), "the interaction was closed");
    assert!(text(&o.stderr).contains("session with guest saved"));
}

/// A service manager's stop (SIGTERM) and a closed terminal (SIGHUP) end a session as QUIT
/// does: the interaction closed with the chatbot's predicates, the robot sent home, the last
/// line said; the exit status is 128 + the signal.
#[test]
fn sigterm_and_sighup_end_a_session_as_quit_does() {
    for (name, number) in [("TERM", 15), ("HUP", 1)] {
        let dir = tempfile::tempdir().unwrap();
        let sim_log = dir.path().join("sim-log.csv");
        let mut child = spawn_chat(&[
            "--data",
            dir.path().to_str().unwrap(),
            "--user",
            "bob",
            "--sim-log",
            sim_log.to_str().unwrap(),
        ]);
        let mut stdin = child.stdin.take().unwrap();
        stdin
            .write_all(b"hello\nmy name is bob\nyou are stupid\n")
            .unwrap();
        // The input stays open: only the signal ends this session.
        let memory_file = dir.path().join("memory.sqlite");
        wait_for_turns(&memory_file, "bob", 3);
        signal(&child, name);
        let o = child.wait_with_output().unwrap();
        drop(stdin);
        assert_eq!(
            o.status.code(),
            Some(128 + number),
            "SIG{name}: {}",
            text(&o.stderr)
        );
        assert!(
            text(&o.stderr).contains("session with bob saved"),
            "SIG{name}: {}",
            text(&o.stderr)
        );
        let memory = Memory::open(&memory_file).unwrap();
        let i = memory.last_interaction("bob").unwrap().unwrap();
        assert!(i.ended.is_some(), "SIG{name}: the interaction was closed");
        let kept = memory.predicates("bob").unwrap();
        assert!(
            kept.contains(&("name".to_string(), "Bob".to_string())),
            "SIG{name}: the chatbot's predicates were kept: {kept:?}"
        );
        let last = sim_log_rows(&sim_log).last().map(|r| r[3..].to_vec());
        assert_eq!(last, Some(khr1_home()), "SIG{name}: the robot went home");
    }
}

/// `--no-wait`: each new motion cuts the one playing short, whatever its flow (the dance is
/// bound), so nothing piles up and the session ends soon after QUIT. Before, 50 lines with four
/// `PLAY dance` took 67 s to exit (the dances queued behind each other); a queue would take
/// minutes, so a bound of 30 s says which behaviour this is, on a slow machine too.
#[test]
fn a_session_that_does_not_wait_never_queues_its_motions() {
    let dir = tempfile::tempdir().unwrap();
    let mut input = String::new();
    for i in 0..50 {
        input.push_str(match i % 12 {
            3 => "PLAY dance\n",
            7 => "you are stupid\n",
            _ => "hello\n",
        });
    }
    input.push_str("QUIT\n");
    let started = std::time::Instant::now();
    let o = chat(
        &["--data", dir.path().to_str().unwrap(), "--no-wait"],
        &input,
    );
    let took = started.elapsed();
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("> QUIT"));
    assert!(took < std::time::Duration::from_secs(30), "took {took:?}");
}

fn stop(mut sim: Child) {
    interrupt(&sim);
    sim.wait().unwrap();
}

/// `--port` to a robot that goes away and comes back (a second simulator behind the same
/// symlink, as a replugged USB adapter comes back under /dev/serial/by-id): the loss is reported,
/// the conversation goes on without motion, and the next motion finds the robot again.
#[test]
fn a_lost_port_is_reported_and_reconnected() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("robot");
    let (sim, path) = start_sim(&[]);
    std::os::unix::fs::symlink(&path, &link).unwrap();
    let mut child = spawn_chat(&[
        "--port",
        link.to_str().unwrap(),
        "--data",
        dir.path().to_str().unwrap(),
    ]);
    let mut stdin = child.stdin.take().unwrap();
    let stdout = crate::support::Output::read(child.stdout.take().unwrap());
    stdin.write_all(b"hello\n").unwrap();
    // The turn is over when its state line is printed; its motion may still be playing when the
    // robot goes away, which is a loss all the same.
    stdout.wait_for("\n  [", 1, 60);
    stop(sim);
    stdin.write_all(b"you are great\n").unwrap();
    stdout.wait_for("serial line lost", 1, 60);
    let (sim, path) = start_sim(&[]);
    std::fs::remove_file(&link).unwrap();
    std::os::unix::fs::symlink(&path, &link).unwrap();
    stdin.write_all(b"what is your name\n").unwrap();
    drop(stdin);
    let o = child.wait_with_output().unwrap();
    stop(sim);
    let out = stdout.finish();
    assert!(o.status.success(), "{out}\n{}", text(&o.stderr));
    let lost = out.find("serial line lost").expect(&out);
    let back = out.find("the robot is back on").expect(&out);
    assert!(lost < back, "{out}");
    let after = &out[back..];
    assert!(!after.contains("motion not played"), "{out}");
}

/// The words agree with the mood: before each reply the session sets the AIML predicates
/// `emotion`, `intensity`, `region` and `physical`, and the bundled personality answers "how are
/// you" and "are you tired" by them. They describe the robot, so the person memory keeps none.
#[test]
fn the_robot_says_how_it_feels() {
    let dir = tempfile::tempdir().unwrap();
    let o = chat(
        &["--data", dir.path().to_str().unwrap(), "--user", "Ada"],
        "how are you\nyou are stupid\nyou are stupid\nhow are you\nSET MOOD TIRED\nare you tired\nI am hungry\n",
    );
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}\n{}", text(&o.stderr));
    let reply_after = |input: &str| {
        let mut lines = out.lines().skip_while(|l| *l != format!("> {input}"));
        lines.next();
        lines.next().unwrap_or_default().to_string()
    };
    // The session starts in low joy (rule 2); two insults make it anger 0.5.
    assert_eq!(
        reply_after("how are you"),
        "Kay: I feel happy today. And you?",
        "{out}"
    );
    let later = out.split("> you are stupid").nth(2).unwrap();
    assert!(later.contains("Kay: Not good. You made me angry."), "{out}");
    assert!(state_after(&out, "SET MOOD TIRED").contains("tired"));
    assert_eq!(
        reply_after("are you tired"),
        "Kay: Yes, very. My knees are bending."
    );
    let memory = Memory::open(&dir.path().join("memory.sqlite")).unwrap();
    let kept = memory.predicates("Ada").unwrap();
    assert!(
        kept.iter().any(|(k, _)| k == "usermood"),
        "the person's own: {kept:?}"
    );
    for robot_state in adverb_chat::MOOD_PREDICATES {
        assert!(
            kept.iter().all(|(k, _)| k != robot_state),
            "{robot_state} kept: {kept:?}"
        );
    }
}

/// The person memory made by the schema before the turns kept their state (version 2, by the
/// adverb of commit f82a721: `chat --user ada` of "hello", "you are stupid", "how are you").
const MEMORY_V2: &str = "tests/fixtures/memory-v2.sqlite";

#[test]
fn history_shows_each_turns_state_and_old_memories_upgrade() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::copy(repo().join(MEMORY_V2), data.join("memory.sqlite")).unwrap();
    let data_arg = data.to_str().unwrap();
    let o = chat(
        &["--sim", "--data", data_arg, "--user", "ada"],
        "you are stupid\nyou are stupid\nyou are stupid\nI am sad\n",
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let svg = dir.path().join("history.svg");
    let o = adverb(&[
        "history",
        "--data",
        data_arg,
        "--person",
        "ada",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    // The old turns are there, without a state; the new ones with theirs. The second session
    // starts where the first ended (anger 0, calm: "how are you" decayed it), so the insults
    // raise it to 0.25, 0.5, then 0.75 and, three insults in the trend window, 1 (rage: its
    // shake applies); "I am sad" replaces it at 0.25.
    assert!(
        out.contains("ada · interaction 1 · started 2026-12-18"),
        "{out}"
    );
    assert!(out.contains("> how are you"), "{out}");
    assert_eq!(out.matches("[state not recorded").count(), 3, "{out}");
    assert!(out.contains("ada · interaction 2"), "{out}");
    for want in [
        "[anger 0.25 (annoyance) · neutral · 85 bpm · push-ups · kb-interp ",
        "[anger 0.5 (anger) · neutral · 100 bpm · push-ups · kb-interp ",
        "[anger 1 (rage) · neutral · 130 bpm · push-ups · kb-interp ",
        "| waveshape amplitude=0.1 ",
        "[sadness 0.25 (pensiveness) · neutral · 85 bpm · bow · kb-interp bias=0.125 ",
    ] {
        assert!(out.contains(want), "{want}\n{out}");
    }
    // The chart: intensity per emotion (a legend entry each) and the heartbeat.
    let chart = std::fs::read_to_string(&svg).unwrap();
    for want in [
        "intensity by emotion over 7 turns",
        "\nanger\n",
        "\nsadness\n",
        "heartbeat",
    ] {
        assert!(chart.contains(want), "{want} in the chart");
    }
    let o = adverb(&["history", "--data", data_arg, "--person", "bob"]);
    assert!(
        text(&o.stderr).contains("no turns with `bob`"),
        "{}",
        text(&o.stderr)
    );
}

/// Reads the terminal's output until `needle` appears (true) or `within` passes (false).
fn read_until(
    master: &mut serialport::TTYPort,
    seen: &mut String,
    needle: &str,
    within: std::time::Duration,
) -> bool {
    use std::io::Read;
    let deadline = std::time::Instant::now() + within;
    let mut buf = [0u8; 4096];
    while !seen.contains(needle) {
        if std::time::Instant::now() > deadline {
            return false;
        }
        match master.read(&mut buf) {
            Ok(n) => seen.push_str(&String::from_utf8_lossy(&buf[..n])),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(e) => panic!("reading the terminal: {e}"),
        }
    }
    true
}

/// On a terminal (a real pseudo-terminal pair, the line editor on), a line that arrives whole,
/// as a paste or `tmux send-keys "…" Enter` sends it, while a motion plays, is read whole and
/// answered (rustyline 17 showed its first character and waited for another key: its issue
/// #976, fixed in 19).
#[test]
fn a_pasted_line_on_a_terminal_is_read_whole_while_a_motion_plays() {
    use serialport::SerialPort;
    use std::io::Write;
    use std::time::Duration;
    let (mut master, slave) = serialport::TTYPort::pair().unwrap();
    master.set_timeout(Duration::from_millis(100)).unwrap();
    let tty = slave.name().unwrap();
    let open = || {
        std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(&tty)
            .unwrap()
    };
    let dir = tempfile::tempdir().unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args([
            "chat",
            "--sim",
            "--data",
            dir.path().to_str().unwrap(),
            "--speak",
            "none",
        ])
        .current_dir(repo())
        .env("ADVERB_CACHE_DIR", crate::support::shared_cache())
        .env(
            "ADVERB_EFFECTS_DIR",
            crate::support::shared_cache().join("installed"),
        )
        .env("TERM", "xterm")
        .stdin(open())
        .stdout(open())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut seen = String::new();
    let long = Duration::from_secs(60);
    assert!(
        read_until(&mut master, &mut seen, "you> ", long),
        "no prompt:\n{seen}"
    );
    // The dance is bound and lasts seconds: the next line arrives while it plays.
    master.write_all(b"dance\r").unwrap();
    assert!(
        read_until(&mut master, &mut seen, "dance (bound flow)", long),
        "{seen}"
    );
    seen.clear();
    assert!(
        read_until(&mut master, &mut seen, "you> ", long),
        "no prompt after dance:\n{seen}"
    );
    // One write: the whole line and Enter at once.
    master.write_all(b"what is your name\r").unwrap();
    let answered = read_until(
        &mut master,
        &mut seen,
        "My name is Kay",
        Duration::from_secs(20),
    );
    let _ = child.kill();
    let _ = child.wait();
    drop(slave);
    assert!(answered, "the pasted line was not answered:\n{seen}");
}

#[test]
fn the_words_follow_the_mood_an_angry_robot_is_not_sad() {
    let data = tempfile::tempdir().unwrap();
    let data = data.path().to_str().unwrap();
    let o = chat(
        &["--data", data, "--speak", "none"],
        "I hate you\nSET EMOTION anger 1\nI hate you\n",
    );
    let out = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let calm = answer_to(&out, "I hate you").join("\n");
    assert!(calm.contains("Oh. That makes me sad."), "{calm}");
    // At rage the reply is angry, as the motion is.
    let rage = out.rsplit("> I hate you").next().unwrap();
    assert!(
        rage.contains("And I am angry with you. Leave me alone!"),
        "{rage}"
    );
    assert!(!rage.contains("makes me sad"), "{rage}");
}

#[test]
fn history_charts_by_seconds_and_its_legend_covers_no_point() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let data_arg = data.to_str().unwrap();
    let o = chat(
        &["--data", data_arg, "--speak", "none"],
        "you are stupid\nyou are stupid\nI am sad\n",
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    // The third turn comes after 57 s of silence.
    let db = rusqlite::Connection::open(data.join("memory.sqlite")).unwrap();
    let first: String = db
        .query_row("SELECT at FROM turn ORDER BY rowid LIMIT 1", [], |r| {
            r.get(0)
        })
        .unwrap();
    let first: f64 = first.parse().unwrap();
    for (rowid, after) in [(1, 0.0), (2, 1.0), (3, 58.0)] {
        db.execute(
            "UPDATE turn SET at = ?1 WHERE rowid = ?2",
            rusqlite::params![format!("{:.3}", first + after), rowid],
        )
        .unwrap();
    }
    drop(db);
    let chart = |by: &str| {
        let svg = dir.path().join(format!("{by}.svg"));
        let o = adverb(&[
            "history",
            "--data",
            data_arg,
            "--by",
            by,
            "-o",
            svg.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        std::fs::read_to_string(svg).unwrap()
    };
    // The intensity panel's points (the top 300 pixels), and the legend's box.
    let points = |svg: &str| -> Vec<f64> {
        svg.split("<circle cx=\"")
            .skip(1)
            .filter_map(|c| {
                let (x, rest) = c.split_once('"')?;
                let y: f64 = rest.split('"').nth(1)?.parse().ok()?;
                (y < 300.0).then(|| x.parse().unwrap())
            })
            .collect()
    };
    let legend_left = |svg: &str| -> f64 {
        let at = svg
            .find("opacity=\"0.8\" fill=\"#FFFFFF\"")
            .expect("a legend box");
        let rect = &svg[svg[..at].rfind("<rect").unwrap()..at];
        rect.split("x=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let seconds = chart("seconds");
    let xs = points(&seconds);
    assert_eq!(xs.len(), 3, "{xs:?}");
    assert!(
        xs[2] - xs[1] > 20.0 * (xs[1] - xs[0]),
        "57 s of silence is wider than 1 s: {xs:?}"
    );
    assert!(
        seconds.contains("\nseconds\n"),
        "the axis says what it counts"
    );
    for svg in [&seconds, &chart("turns")] {
        let xs = points(svg);
        assert!(xs[xs.len() - 1] + 3.0 < legend_left(svg), "{xs:?}");
    }
}

#[test]
fn the_readmes_guarded_dance_is_what_chat_prints() {
    // The README's transcript of the guard, line for line: the lines after "> dance" and
    // "> you are a monster" in its text block are the session's.
    let readme = std::fs::read_to_string(crate::support::repo().join("README.md")).unwrap();
    let start = readme
        .find("$ printf 'hello\\nyou are a monster\\ndance\\n' | adverb chat")
        .unwrap();
    let block = &readme[start..start + readme[start..].find("```").unwrap()];
    let data = tempfile::tempdir().unwrap();
    let o = chat(
        &["--data", data.path().to_str().unwrap()],
        "hello\nyou are a monster\ndance\n",
    );
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}{}", text(&o.stderr));
    for input in ["you are a monster", "dance"] {
        assert_eq!(answer_to(block, input), answer_to(&out, input), "{input}");
    }
}

#[test]
fn a_change_of_mood_blends_the_played_motion_from_the_old_chain() {
    use adverb_cognition::{Input, Mind, Rules, build_chain};
    use adverb_motion::formats::{basic_motion, csv};
    let (o, dir) = chat_with_edited_rules(
        "# Reserved direct commands",
        "[transitions]\nblend_s = 0.5\n\n# Reserved direct commands",
        "that is sad\n",
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (rules_file, record) = (dir.path().join("rules.toml"), dir.path().join("rec"));
    let rules_text = std::fs::read_to_string(&rules_file).unwrap();
    let played = std::fs::read_to_string(record.join("turn-001-joy-flap-arms.csv")).unwrap();
    let played = csv::parse(&played, std::path::Path::new("played.csv")).unwrap();

    // The same turn by the rules alone: joy 0.25 (serenity) before; rule 2 raises it to 0.5
    // and the sad news lowers it two steps, to 0 (calm, which has a chain of its own); rule 9
    // shows joy as flap-arms, through each chain.
    let rules = Rules::parse(&rules_text, &rules_file).unwrap();
    let mut mind = Mind::new(rules);
    let r = mind.turn(&Input {
        sentence: Some("that is sad".into()),
        ..Input::default()
    });
    let blend = r.blend.expect("serenity to calm blends");
    assert_eq!(r.motion.as_deref(), Some("flap-arms"));
    let (effects, robot) = (
        crate::support::effects_with_fixtures(),
        adverb_motion::robot::RobotProfile::khr1(),
    );
    let through = |plan: &[adverb_cognition::StagePlan]| {
        let chain = build_chain(plan, &rules_file, effects).unwrap();
        let mut m = basic_motion("flap-arms").unwrap();
        chain.widen_postures(&mut m, &robot);
        chain.run(effects, m, Some(&robot)).motion
    };
    let (old, new) = (through(&blend.from), through(&r.chain));
    assert_ne!(old, new);
    // Each played sample: before 0.5 s, (1 − w) old(t) + w new(t) with w the smoothstep of
    // t / 0.5 and old(t) read linearly between its frames; from 0.5 s on, the new chain's.
    let (old_t, new_t) = (old.start_times(), new.start_times());
    assert_eq!(played.frames(), new.frames());
    let mut blended = 0;
    for (c, channel) in played.channels.iter().enumerate() {
        let old_c = old.channel(&channel.name).unwrap();
        for (i, &t) in new_t.iter().enumerate() {
            let want = if t < 0.5 {
                let u = t / 0.5;
                let w = u * u * (3.0 - 2.0 * u);
                let k = old_t.iter().rposition(|&x| x <= t).unwrap();
                let was = match old_t.get(k + 1) {
                    Some(&t1) => {
                        let (a, b) = (old_c.samples[k] as f64, old_c.samples[k + 1] as f64);
                        a + (b - a) * (t - old_t[k]) / (t1 - old_t[k])
                    }
                    None => old_c.samples[k] as f64,
                };
                blended += 1;
                (1.0 - w) * was + w * new.channels[c].samples[i] as f64
            } else {
                new.channels[c].samples[i] as f64
            };
            let got = channel.samples[i] as f64;
            assert!(
                (got - want).abs() < 1e-3,
                "{} frame {i} ({t} s): {got} vs {want}",
                channel.name
            );
        }
    }
    assert!(blended > 0);
}

#[test]
fn a_rules_file_can_mirror_a_motion() {
    use adverb_motion::formats::csv;
    // Terror's own chain mirrors: a right-arm wave played in terror waves the left arm (the
    // left channels are the right's keyframes mirrored, 180 - x; docs/effects.md).
    let (o, dir) = chat_with_edited_rules(
        "# Calm (intensity 0",
        "[[chain.region.terror.stage]]\neffect = \"mirror\"\n\n# Calm (intensity 0",
        "SET EMOTION FEAR 1\nPLAY wave-right-arm\n",
    );
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}{}", text(&o.stderr));
    assert!(
        out.contains("wave-right-arm (free flow) · mirror]"),
        "{out}"
    );
    let record = dir.path().join("rec");
    let played = std::fs::read_to_string(record.join("turn-002-fear-wave-right-arm.csv")).unwrap();
    let played = csv::parse(&played, std::path::Path::new("played.csv")).unwrap();
    let column = |name: &str| played.channel(name).unwrap().samples.clone();
    // motions/wave-right-arm.csv: right_elbow 90, 90, 60, 20, 60, 20, 60, 20, 60, 90, 90.
    assert_eq!(
        column("left_elbow"),
        [
            90.0, 90.0, 120.0, 160.0, 120.0, 160.0, 120.0, 160.0, 120.0, 90.0, 90.0
        ]
    );
    assert_eq!(column("right_elbow"), [90.0; 11]);
}

/// The bundled rules run on the Poppy Humanoid: its robot file's own motions and postures stand
/// in for the KHR-1's of the same names, every motion the rules choose plays on its simulated
/// Dynamixel buses, and the tired posture is the Poppy's.
#[test]
fn the_bundled_rules_play_on_the_poppys_own_motions() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().to_str().unwrap();
    let input = "hello\nSET MOOD TIRED\ndance\nQUIT\n";
    let o = chat(&["--robot", "poppy-humanoid", "--data", data], input);
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("Poppy Humanoid simulator on lower=/dev/"),
        "{stderr}"
    );
    assert!(
        state_after(&stdout, "hello").contains("greet (free flow)"),
        "{stdout}"
    );
    assert!(
        state_after(&stdout, "dance").contains("dance (bound flow)"),
        "{stdout}"
    );
    assert!(stdout.contains("posture posture=tired"), "{stdout}");
    assert!(
        !format!("{stdout}{stderr}").contains("not played"),
        "{stdout}{stderr}"
    );
    // Every frame went out as one sync write a bus (the buses say how many they took).
    let writes = |bus: &str| -> u64 {
        let at = stderr
            .find(&format!("{bus}: "))
            .expect("the simulator's summary");
        let rest = &stderr[at..];
        let open = rest.find('(').unwrap();
        rest[open + 1..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    // The summary is read as the session ends: the last pose (the way home) may still be on its
    // way to one bus's simulator.
    let (lower, upper) = (writes("lower"), writes("upper"));
    assert!(lower > 50 && lower.abs_diff(upper) <= 1, "{stderr}");
}
