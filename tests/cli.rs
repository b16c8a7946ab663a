//! The `adverb` command's stable forms, run as a user runs them.

use std::path::Path;
use std::process::Command;

use crate::support::repo;

use crate::support::adverb;

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn apply_passthrough_returns_the_input_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let o = adverb(&[
        "apply",
        "motions/wave-right-arm.csv",
        "--effect",
        "passthrough",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let read = |p: &Path| {
        adverb_motion::formats::csv::parse(&std::fs::read_to_string(p).unwrap(), p).unwrap()
    };
    assert_eq!(read(&out), read(&repo().join("motions/wave-right-arm.csv")));
}

#[test]
fn apply_reports_bad_params_and_unknown_effects_and_exits_non_zero() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let o = adverb(&[
        "apply",
        "motions/wave-right-arm.csv",
        "--effect",
        "passthrough",
        "gain=2",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("effect `passthrough`, parameter `gain`: no such parameter"),
        "{}",
        text(&o.stderr)
    );
    let o = adverb(&[
        "apply",
        "motions/wave-right-arm.csv",
        "--effect",
        "sadly",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("unknown effect `sadly` (loaded effects:"),
        "{}",
        text(&o.stderr)
    );
    assert!(!out.exists(), "nothing is written on an error");
}

#[test]
fn a_failing_stage_is_a_warning_with_the_plugin_name_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let o = adverb(&[
        "--specs",
        "tests/fixtures/specs",
        "apply",
        "motions/wave-right-arm.csv",
        "--effect",
        "hostile",
        "mode=trap",
        "--effect",
        "passthrough",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr)
            .contains("warning: plugin `hostile`: panicked: hostile plugin traps on purpose"),
        "{}",
        text(&o.stderr)
    );
    assert!(
        out.exists(),
        "the rest of the chain ran and its result was written"
    );
}

#[test]
fn effects_lists_every_spec() {
    let o = adverb(&["effects"]);
    assert!(o.status.success());
    let listing = text(&o.stdout);
    for entry in std::fs::read_dir(repo().join("effect-specs"))
        .unwrap()
        .flatten()
    {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "toml") {
            let id = path.file_stem().unwrap().to_string_lossy().to_string();
            assert!(
                listing.lines().any(|l| l.starts_with(&format!("{id} "))),
                "{id} missing from:\n{listing}"
            );
        }
    }
}

#[test]
fn plot_writes_an_svg_with_one_panel_per_channel() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("plot.svg");
    let o = adverb(&[
        "plot",
        "motions/wave-right-arm.csv",
        "--effect",
        "passthrough",
        "--channels",
        "right_elbow,neck",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let body = std::fs::read_to_string(&svg).unwrap();
    assert!(body.starts_with("<svg"));
    let panel = |name: &str| body.contains(&format!(">\n{name}\n<"));
    assert!(
        panel("right_elbow") && panel("neck") && !panel("right_shoulder_flexion"),
        "{body}"
    );
    let o = adverb(&[
        "plot",
        "motions/wave-right-arm.csv",
        "--channels",
        "tail",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(
        text(&o.stderr).contains("no channel `tail`"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn golden_prints_a_line_per_case_and_a_summary() {
    let o = adverb(&["golden"]);
    let stdout = text(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", text(&o.stderr));
    assert!(
        stdout.lines().any(|l| l == "PASS passthrough/identity"),
        "{stdout}"
    );
    assert!(
        stdout
            .lines()
            .last()
            .unwrap()
            .ends_with(" passed, 0 failed"),
        "{stdout}"
    );

    let out = tempfile::tempdir().unwrap();
    let o = adverb(&[
        "golden",
        "tests/fixtures/golden-failing",
        "--write-actual",
        out.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains("FAIL off-by-one\n     channel `b`: 1 frames differ by more than 0.0001; the worst:\n       frame     2: expected    31.000000  actual    30.000000"),
        "{stdout}"
    );
    assert!(stdout.ends_with("0 passed, 1 failed\n"), "{stdout}");
    // What the chain gave, to look at: the CSV, and expected against actual for channel `b`.
    let case = out.path().join("off-by-one");
    let actual = std::fs::read_to_string(case.join("actual.csv")).unwrap();
    assert!(actual.lines().nth(4).unwrap().ends_with(",30"), "{actual}");
    let difference = std::fs::read_to_string(case.join("difference.svg")).unwrap();
    assert!(
        difference.contains("actual − expected"),
        "{difference:.300}"
    );
    let svg = std::fs::read_to_string(case.join("expected-vs-actual.svg")).unwrap();
    assert!(
        svg.contains("grey: expected (5 frames @ 20 Hz)") && svg.contains("\nb\n"),
        "{svg:.300}"
    );
}

#[test]
fn bvh_in_bvh_out_and_csv_with_skeleton() {
    let dir = tempfile::tempdir().unwrap();
    let bvh = crate::support::fixtures().join("bvh/bvhtools_test3_first120.bvh");
    let (csv, out) = (dir.path().join("m.csv"), dir.path().join("m.bvh"));
    let o = adverb(&["apply", bvh.to_str().unwrap(), "-o", csv.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = adverb(&["apply", csv.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(
        text(&o.stderr).contains("BVH output needs a hierarchy"),
        "{}",
        text(&o.stderr)
    );
    let o = adverb(&[
        "apply",
        csv.to_str().unwrap(),
        "--skeleton",
        bvh.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let p = |f: &Path| {
        adverb_motion::formats::bvh::parse(&std::fs::read_to_string(f).unwrap(), f).unwrap()
    };
    assert_eq!(p(&out), p(&bvh));
}

#[test]
fn malformed_input_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "a,b\n1,2\n3\n").unwrap();
    let o = adverb(&[
        "apply",
        bad.to_str().unwrap(),
        "-o",
        dir.path().join("o.csv").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("bad.csv:3: expected 2 comma-separated values"),
        "{}",
        text(&o.stderr)
    );
}

/// `adverb sim` in one process, `adverb play --port <pty> --chain …` in another: the frames the
/// simulator logged are the expected clamped frames.
#[test]
fn play_to_a_separate_sim_process_logs_the_expected_clamped_frames() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("frames.csv");
    let (mut sim, path) = crate::support::start_sim(&["--sim-log", log.to_str().unwrap()]);

    let input = dir.path().join("in.csv");
    std::fs::write(
        &input,
        "# rate_hz: 10\nneck,left_knee\n90,115\n100,115\n150,115\n",
    )
    .unwrap();
    let chain = dir.path().join("chain.toml");
    std::fs::write(
        &chain,
        "[[stage]]\neffect = \"posture\"\nparams = { offsets = [10, -180], weight = 0.5 }\n",
    )
    .unwrap();
    let o = adverb(&[
        "play",
        input.to_str().unwrap(),
        "--port",
        &path,
        "--chain",
        chain.to_str().unwrap(),
        "--speed",
        "2",
    ]);
    // Stop the simulator (SIGINT, as Ctrl-C) so it flushes its log: a clean close, 128 + 2.
    crate::support::interrupt(&sim);
    assert_eq!(sim.wait().unwrap().code(), Some(130));
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).starts_with("3 frames in "),
        "{}",
        text(&o.stdout)
    );

    // By hand: out = in + 0.5 * offset → neck 95, 105, 155; knee 25 everywhere (inside the
    // servos' 0..180). Every pose is sent whole; at 360 °/s the knee's first move from home
    // (115 → 25) needs 0.25 s and the neck's last (105 → 155) 0.139 s, longer than a 10 Hz
    // frame, so those two frames are stretched. Every other slot holds home.
    assert!(
        text(&o.stderr).contains("2 frames slowed to the 360 °/s velocity limit"),
        "{}",
        text(&o.stderr)
    );
    let home = [
        5, 0, 90, 0, 0, 90, 175, 180, 90, 0, 0, 0, 88, 115, 115, 90, 92, 0, 92, 65, 65, 90, 88, 0,
    ];
    let expected: Vec<String> = [(95, 25), (105, 25), (155, 25)]
        .iter()
        .map(|&(neck, knee)| {
            let mut s = home;
            s[5] = neck;
            s[14] = knee;
            let s: Vec<String> = s.iter().map(|v| v.to_string()).collect();
            format!("2,{}", s.join(","))
        })
        .collect();
    let text_log = std::fs::read_to_string(&log).unwrap();
    // time_s,speed,reached_s,p0..: the speed and the pose.
    let rows: Vec<String> = text_log
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            format!("{},{}", f[1], f[3..].join(","))
        })
        .collect();
    assert_eq!(rows, expected);
    let times: Vec<f64> = text_log
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(times[1] - times[0] >= 0.25 - 0.005, "{times:?}");
}

#[test]
fn robot_commands_work_against_the_in_process_simulator() {
    let o = adverb(&["robot", "--port", "sim", "get-pos"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains(" 5  neck                     90"), "{out}");
    assert!(out.contains(" 3  (unused)"), "{out}");
    let o = adverb(&[
        "robot",
        "--port",
        "sim",
        "upload",
        "motions/wave-right-arm.csv",
        "--slot",
        "40",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("motion slot 40 does not exist"),
        "{}",
        text(&o.stderr)
    );
    let o = adverb(&[
        "robot",
        "--port",
        "sim",
        "upload",
        "motions/wave-right-arm.csv",
        "--slot",
        "3",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("stored 11 positions as motion 3"));
    let o = adverb(&["robot", "--port", "/dev/nonexistent-tty", "get-pos"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("cannot open /dev/nonexistent-tty"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn play_stops_safely_when_the_port_vanishes() {
    let o = adverb(&[
        "play",
        "motions/wave-right-arm.csv",
        "--port",
        "sim",
        "--vanish-after",
        "3",
        "--rate-hz",
        "50",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.contains("the motion did not finish: stopped at frame 3 of 11"),
        "{err}"
    );
    assert!(err.contains("the port is gone"), "{err}");
}

#[test]
fn figure_draws_a_front_and_a_side_view_per_frame() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("figure.svg");
    let o = adverb(&[
        "figure",
        "motions/wave-right-arm.csv",
        "--frames",
        "0,3,6",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let svg = std::fs::read_to_string(&out).unwrap();
    for f in [
        "frame 0 (0.00 s), front",
        "frame 3 (0.75 s), side",
        "frame 6 (1.50 s), front",
    ] {
        assert!(svg.contains(f), "{f}");
    }
    let o = adverb(&[
        "figure",
        "motions/wave-right-arm.csv",
        "--frames",
        "99",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("frame 99 is past the motion's last frame 10"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn ctrl_c_stops_play_and_reports_the_frames_sent() {
    use std::io::{BufRead, BufReader, Read};
    let mut play = Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args([
            "play",
            "motions/wave-right-arm.csv",
            "--port",
            "sim",
            "--rate-hz",
            "2",
        ])
        .current_dir(repo())
        .env("ADVERB_CACHE_DIR", crate::support::shared_cache())
        .env(
            "ADVERB_EFFECTS_DIR",
            crate::support::shared_cache().join("installed"),
        )
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until it streams (11 frames at 2 Hz take 5.5 s), then interrupt after about two.
    let mut stderr = BufReader::new(play.stderr.take().unwrap());
    let mut err = String::new();
    while !err.contains("playing 11 frames") {
        assert!(stderr.read_line(&mut err).unwrap() > 0, "{err}");
    }
    std::thread::sleep(std::time::Duration::from_millis(800));
    crate::support::interrupt(&play);
    stderr.read_to_string(&mut err).unwrap();
    let o = play.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("stopped by Ctrl-C after"), "{err}");
    assert!(err.contains("the robot holds its pose"), "{err}");
    assert!(
        text(&o.stdout).contains("(interrupted)"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn explain_shows_the_rules_fired_and_a_chain_edited_in_toml() {
    let o = adverb(&["explain", "you are stupid", "--state", "anger:0.5"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("trigger `insult`: anger again, intensity rises to 0.75"),
        "{out}"
    );
    assert!(
        out.contains("after: anger 0.75 (rage), neutral, 115 bpm"),
        "{out}"
    );
    assert!(out.contains("motion: push-ups (free flow)"), "{out}");
    // A region name stands for its emotion, as GUESS takes it; an unknown one lists them.
    let rage = adverb(&["explain", "you are stupid", "--state", "rage:0.5"]);
    assert_eq!(text(&rage.stdout), out);
    let e = adverb(&["explain", "hi", "--state", "fury:0.5"]);
    assert!(
        text(&e.stderr).contains("no emotion or region `fury`")
            && text(&e.stderr).contains("(emotions: joy, "),
        "{}",
        text(&e.stderr)
    );
    // rate at 0.75: halfway between 1.2 (0.5) and 2.5 (1.0).
    assert!(
        out.contains("--effect resample keep_last=false rate=1.85")
            || out.contains("--effect resample rate=1.85"),
        "{out}"
    );

    // A rule author changes the rate mapping in a copy of the rules: no recompiling.
    let dir = tempfile::tempdir().unwrap();
    let rules = dir.path().join("my-rules.toml");
    let text_rules = std::fs::read_to_string(repo().join("effect-specs/rules/default.toml"))
        .unwrap()
        .replace(
            "rate = { intensity = [[0.0, 0.7], [0.5, 1.2], [1.0, 2.5]] }",
            "rate = { intensity = [[0.0, 0.5], [1.0, 3.0]] }",
        );
    std::fs::write(&rules, text_rules).unwrap();
    let o = adverb(&[
        "explain",
        "--rules",
        rules.to_str().unwrap(),
        "you are stupid",
        "--state",
        "anger:0.5",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // 0.5 + 0.75 × 2.5 = 2.375.
    assert!(
        text(&o.stdout).contains("rate=2.375"),
        "{}",
        text(&o.stdout)
    );

    // A value outside the effect's spec is caught with the stage's line.
    let bad = std::fs::read_to_string(&rules)
        .unwrap()
        .replace("steps = 3", "steps = 999");
    std::fs::write(&rules, bad).unwrap();
    let o = adverb(&["explain", "--rules", rules.to_str().unwrap(), "hello"]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.contains("my-rules.toml:") && err.contains("`steps`"),
        "{err}"
    );
}

#[test]
fn aiml_transcript_loads_a_folder_in_order_and_prints_the_exact_format() {
    let dir = tempfile::tempdir().unwrap();
    let aiml = dir.path().join("bot");
    std::fs::create_dir_all(aiml.join("b")).unwrap();
    let cat = |p: &str, t: &str| {
        format!("<category><pattern>{p}</pattern><template>{t}</template></category>")
    };
    // Sorted path order: a.aiml, then b/c.aiml, whose HI replaces a.aiml's.
    std::fs::write(
        aiml.join("a.aiml"),
        format!(
            "<aiml>{}{}</aiml>",
            cat("HI", "first"),
            cat("LEARN", "<learn>extra.xml</learn>ok")
        ),
    )
    .unwrap();
    std::fs::write(
        aiml.join("b/c.aiml"),
        format!(
            "<aiml>{}{}</aiml>",
            cat("HI", "Hello, <bot name=\"name\"/>!"),
            cat("BAD", "x<p>y</p>")
        ),
    )
    .unwrap();
    std::fs::write(
        aiml.join("extra.xml"),
        format!("<aiml>{}</aiml>", cat("NEW", "learned")),
    )
    .unwrap();
    std::fs::write(
        aiml.join("broken.aiml"),
        "<aiml><category><pattern>X</pattern></category></aiml>",
    )
    .unwrap();
    let props = dir.path().join("bot.properties");
    std::fs::write(&props, "# the name\nname = Kay\n").unwrap();
    let inputs = dir.path().join("inputs.txt");
    std::fs::write(
        &inputs,
        "#@session one\nhi\nnew\nlearn\nnew\n\nbad\nunknown words\n",
    )
    .unwrap();
    let o = adverb(&[
        "aiml",
        "transcript",
        "--aiml",
        aiml.to_str().unwrap(),
        "--bot-file",
        props.to_str().unwrap(),
        inputs.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        text(&o.stdout),
        "#@session one\n> hi\n< Hello, Kay!\n> new\n<\n> learn\n< ok\n> new\n< learned\n\n> bad\n< x\\ny\n> unknown words\n<\n"
    );
    assert!(
        text(&o.stderr).contains("broken.aiml:1: a category needs a <pattern> and a <template>"),
        "{}",
        text(&o.stderr)
    );
}

/// Real espeak-ng (Debian package espeak-ng; `.ci/run` installs it): a WAV with a real duration
/// comes out, on a machine with or without a sound card.
#[test]
fn espeak_writes_a_wav_with_a_duration() {
    use adverb_dialogue::{Backend, Speaker, wav_duration};
    let dir = tempfile::tempdir().unwrap();
    let mut speaker = Speaker::new(Backend::Espeak);
    speaker.wav_dir = dir.path().to_path_buf();
    let d = speaker
        .synthesize("Hello, I am Kay.", &dir.path().join("hello.wav"))
        .unwrap();
    assert!(d > std::time::Duration::from_millis(300), "{d:?}");
    let wav = speaker.say("Nice to meet you.").unwrap().unwrap();
    assert!(wav_duration(&wav).unwrap() > std::time::Duration::from_millis(300));
}

#[test]
fn near_misses_get_a_did_you_mean() {
    let run = |effect: &[&str]| {
        let mut args = vec![
            "apply",
            "motions/wave-right-arm.csv",
            "-o",
            "/dev/null",
            "--effect",
        ];
        args.extend(effect);
        text(&adverb(&args).stderr)
    };
    let e = run(&["kb-intrp"]);
    assert!(
        e.contains("unknown effect `kb-intrp` (did you mean `kb-interp`? loaded effects:"),
        "{e}"
    );
    let e = run(&["kb-interp", "tenson=0.3"]);
    assert!(
        e.contains("no such parameter (did you mean `tension`? it has"),
        "{e}"
    );
    let e = run(&["multires", "boundary=reflct"]);
    assert!(
        e.contains("`reflct` is not one of") && e.contains("(did you mean `reflect`?)"),
        "{e}"
    );
}

#[test]
fn a_specs_effect_that_does_not_load_is_an_error() {
    let o = adverb(&["--specs", "no/such/folder", "effects"]);
    assert_eq!(o.status.code(), Some(1));
    let e = text(&o.stderr);
    assert!(
        e.contains("effects not loaded:") && e.contains("no/such/folder"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("broken.toml"),
        "id = \"broken\"\nname = 3\n",
    )
    .unwrap();
    let o = adverb(&["--specs", dir.path().to_str().unwrap(), "effects"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("broken.toml:2"),
        "{}",
        text(&o.stderr)
    );
}

/// `adverb check PATH`: the generic checks and golden cases of the effect a spec names; exit 1
/// when any fails, with what failed.
#[test]
fn check_runs_the_generic_checks_and_the_golden_cases() {
    let o = adverb(&["check", "effect-specs/resample.toml"]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}{}", text(&o.stderr));
    assert!(
        out.starts_with("check resample (effect-specs/resample.toml)\n"),
        "{out}"
    );
    assert!(
        out.contains("  ok   deterministic, channels and rate kept"),
        "{out}"
    );
    assert!(out.contains("headroom: at most "), "{out}");
    assert!(out.contains("golden tests/golden/resample: "), "{out}");
    assert!(out.ends_with("PASS resample\n"), "{out}");

    let o = adverb(&["check", "tests/fixtures/specs"]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("FAIL every parameter's range corners are accepted"),
        "{out}"
    );
    assert!(out.contains("FAIL no golden cases"), "{out}");
    assert!(text(&o.stderr).contains("error: checks failed: hostile"));
    let o = adverb(&["check", "no/such/dir"]);
    assert!(text(&o.stderr).contains("no/such/dir: no such spec file or folder"));
}

#[test]
fn explain_at_shows_the_mood_decaying_in_silence() {
    let dir = tempfile::tempdir().unwrap();
    let rules = dir.path().join("slow-fade.toml");
    let fading = std::fs::read_to_string(repo().join("effect-specs/rules/default.toml"))
        .unwrap()
        .replace("decay_per_second = 0.0", "decay_per_second = 0.01");
    std::fs::write(&rules, fading).unwrap();
    let rules = rules.to_str().unwrap();
    let args = [
        "explain",
        "--rules",
        rules,
        "--state",
        "anger:0.75",
        "--at",
        "0,30,90",
        "you are stupid",
        "you are stupid",
        "hello",
    ];
    let o = adverb(&args);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    // By hand: 0.75 + 0.25 = 1; 30 s x 0.01 = 0.3 → 0.7, + 0.25 = 0.95; 60 s → 0.35, and
    // "hello" stirs nothing (rule 6): 0.35 − 0.25 = 0.1.
    for want in [
        "after: anger 1 (rage)",
        "silence: 30.0 s of silence (0.01 per second): intensity decays from 1 to 0.7",
        "after: anger 0.95 (rage)",
        "silence: 60.0 s of silence (0.01 per second): intensity decays from 0.95 to 0.35",
        "after: anger 0.1 (annoyance)",
    ] {
        assert!(out.contains(want), "{want}\n{out}");
    }
    // Off by default: the same times change nothing under the bundled rules.
    let o = adverb(&[
        "explain",
        "--state",
        "anger:0.75",
        "--at",
        "0,30",
        "you are stupid",
        "you are stupid",
    ]);
    assert!(!text(&o.stdout).contains("silence"), "{}", text(&o.stdout));
    let o = adverb(&["explain", "--at", "0", "a", "b"]);
    assert!(
        text(&o.stderr).contains("--at gives 1 time for 2 sentences"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn new_refuses_ids_of_adverbs_own_crates_and_of_bundled_effects() {
    let tmp = tempfile::tempdir().unwrap();
    for (id, says) in [
        ("adverb-plugin", "one of adverb's own crates"),
        ("adverb", "one of adverb's own crates"),
        ("kb-interp", "is the id of a loaded effect (bundled;"),
    ] {
        let dir = tmp.path().join(id);
        let o = adverb(&["new", id, "--dir", dir.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{id}: {stderr}");
        assert!(stderr.contains(says), "{id}: {stderr}");
        assert!(!dir.exists(), "{id}: nothing is made");
    }
}

#[test]
fn scr_upload_with_an_output_that_is_not_scr_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("wave.csv");
    let o = adverb(&[
        "apply",
        "motions/wave-right-arm.csv",
        "-o",
        out.to_str().unwrap(),
        "--scr-upload",
        "3",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("--scr-upload writes a .scr in the upload form")
            && stderr.contains("is csv"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn a_chain_explain_prints_pastes_back_into_apply_as_the_same_chain() {
    let tmp = tempfile::tempdir().unwrap();
    let rules = std::fs::read_to_string(repo().join("effect-specs/rules/default.toml")).unwrap();
    let at = rules.find("\n[[chain.stage]]\n").unwrap() + 1;
    let stage = "[[chain.stage]]\neffect = \"waveshape\"\nparams = { table = [[-1.0, -1.0], \
                 [0.0, 0.28], [1.0, 1.0]], mix = { intensity = [[0.0, 0.8125], [1.0, 0.8125]] } }\n\n";
    let path = tmp.path().join("rules.toml");
    std::fs::write(&path, format!("{}{stage}{}", &rules[..at], &rules[at..])).unwrap();
    let o = adverb(&[
        "explain",
        "--rules",
        path.to_str().unwrap(),
        "--state",
        "joy:0.5",
        "you are great",
    ]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Points as x:y, and 0.8125 whole (it printed 0.813, which reads back as another value).
    let waveshape = out
        .lines()
        .find_map(|l| l.trim().strip_prefix("--effect waveshape "))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        waveshape.contains("table=-1:-1,0:0.28,1:1") && waveshape.contains("mix=0.8125"),
        "{waveshape}"
    );
    // Every printed stage, pasted after --effect, is taken by apply as it is.
    let mut args = vec![
        "apply".to_string(),
        "motions/wave-right-arm.csv".to_string(),
    ];
    for stage in out
        .lines()
        .filter_map(|l| l.trim().strip_prefix("--effect "))
    {
        args.push("--effect".into());
        args.extend(stage.split(' ').map(String::from));
    }
    let result = tmp.path().join("out.csv");
    args.extend(["-o".into(), result.to_str().unwrap().into()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = adverb(&args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn a_folder_of_aiml_brings_its_own_robot_properties() {
    let dir = tempfile::tempdir().unwrap();
    let aiml = dir.path().join("shy");
    std::fs::create_dir_all(&aiml).unwrap();
    std::fs::write(
        aiml.join("shy.aiml"),
        "<aiml><category><pattern>WHAT IS YOUR NAME</pattern>\
         <template>My name is <bot name=\"name\"/>.</template></category></aiml>",
    )
    .unwrap();
    let inputs = dir.path().join("inputs.txt");
    std::fs::write(&inputs, "what is your name\n").unwrap();
    let transcript = || {
        let o = adverb(&[
            "aiml",
            "transcript",
            "--aiml",
            aiml.to_str().unwrap(),
            inputs.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        (text(&o.stdout), text(&o.stderr))
    };
    // Without properties it says so, instead of answering "My name is ." unexplained.
    let (out, err) = transcript();
    assert!(out.contains("< My name is .\n"), "{out}");
    assert!(
        err.contains(
            "robot.properties and no --bot-file: the bot's properties (its name, …) are empty"
        ),
        "{err}"
    );
    std::fs::write(aiml.join("robot.properties"), "name = Shy\n").unwrap();
    let (out, err) = transcript();
    assert!(out.contains("< My name is Shy.\n"), "{out}");
    assert!(!err.contains("note:"), "{err}");
}

#[test]
fn explain_shows_the_words_a_conversation_would_say() {
    let o = adverb(&[
        "explain",
        "--state",
        "anger:1",
        "what is your name",
        "I hate you",
    ]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The AIML's reply to each sentence, told the mood first, as chat tells it.
    assert!(out.contains("reply: My name is Kay.\n"), "{out}");
    assert!(
        out.contains("reply: And I am angry with you. Leave me alone!\n  (the AIML saw emotion=anger, intensity=0.75, region=rage, physical=neutral)"),
        "{out}"
    );
    // The reply is what the rules capture context from.
    assert!(out.contains("captured Robotmood = angry"), "{out}");
    // A given --reply replaces the AIML's.
    let o = adverb(&["explain", "--reply", "fine", "hello"]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success() && !out.contains("reply:"), "{out}");
}

/// The bundled profile's limits are the servos' whole 0..180, so a clamp that used the servo
/// range instead of the joint's would pass every other test. Under a profile with narrow limits
/// (`tests/fixtures/robots/khr1-narrow.toml`: neck 40..140, right elbow 30..150, the rest
/// 0..180) the output of `apply`, and the frames `play` sends, keep to the joint's limits.
#[test]
fn narrow_joint_limits_clamp_the_result_and_the_frames_sent() {
    let dir = tempfile::tempdir().unwrap();
    let narrow = repo().join("tests/fixtures/robots/khr1-narrow.toml");
    let input = dir.path().join("in.csv");
    std::fs::write(
        &input,
        "# rate_hz: 2\nneck,right_elbow,left_elbow\n90,90,90\n20,10,10\n160,170,170\n90,90,90\n",
    )
    .unwrap();
    let out = dir.path().join("out.csv");
    let o = adverb(&[
        "apply",
        input.to_str().unwrap(),
        "--robot",
        narrow.to_str().unwrap(),
        "--effect",
        "passthrough",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // By hand: neck 20 → 40 and 160 → 140, right elbow 10 → 30 and 170 → 150 (each 20°); the
    // left elbow's 0..180 lets 10 and 170 through.
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "# rate_hz: 2\nneck,right_elbow,left_elbow\n90,90,90\n40,30,10\n140,150,170\n90,90,90\n"
    );
    assert!(
        text(&o.stderr).contains(
            "4 samples clamped to joint limits (neck: 2 by up to 20.0°, right_elbow: 2 by up to \
             20.0°)"
        ),
        "{}",
        text(&o.stderr)
    );

    let log = dir.path().join("frames.csv");
    let (mut sim, path) = crate::support::start_sim(&["--sim-log", log.to_str().unwrap()]);
    let o = adverb(&[
        "play",
        input.to_str().unwrap(),
        "--port",
        &path,
        "--robot",
        narrow.to_str().unwrap(),
    ]);
    crate::support::interrupt(&sim);
    assert_eq!(sim.wait().unwrap().code(), Some(130));
    assert!(o.status.success(), "{}", text(&o.stderr));
    // Slots 5 (neck), 8 (right elbow) and 2 (left elbow), after time_s, speed and reached_s.
    let sent: Vec<[f64; 3]> = crate::support::sim_log_rows(&log)
        .iter()
        .map(|r| [r[3 + 5], r[3 + 8], r[3 + 2]])
        .collect();
    assert_eq!(
        sent,
        [
            [90.0, 90.0, 90.0],
            [40.0, 30.0, 10.0],
            [140.0, 150.0, 170.0],
            [90.0, 90.0, 90.0]
        ]
    );
}

#[test]
fn a_preset_saved_by_name_runs_as_its_stages_did_in_a_later_process() {
    let data = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
            .args(args)
            .current_dir(crate::support::repo())
            .env("ADVERB_CACHE_DIR", crate::support::shared_cache())
            .env(
                "ADVERB_EFFECTS_DIR",
                crate::support::shared_cache().join("installed"),
            )
            .env("ADVERB_DATA_DIR", data.path())
            .output()
            .unwrap()
    };
    // A stage of every kind of parameter: ints, floats, booleans, enums, lists, points, text.
    let stages: Vec<&str> = [
        "--effect kb-interp steps=4 tension=0.3 keep_duration=true",
        "--effect timewarp table=0:0,0.4:0.7,1:1",
        "--effect multires gains=1,1.3,0.8 boundary=reflect",
        "--effect waveshape mode=add preset=sine cycles_per_second=3 amplitude=0.05",
        "--effect posture posture=tired weight=0.5",
        "--effect mirror side=left-to-right",
    ]
    .iter()
    .flat_map(|s| s.split(' '))
    .collect();
    let o = run(&[&["preset", "save", "take-1"], &stages[..]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("saved preset `take-1` (6 stages)"));
    // Saving again under the name is refused; --force replaces.
    let o = run(&["preset", "save", "take-1", "--effect", "resample"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("pass --force to replace it"));
    assert_eq!(
        String::from_utf8_lossy(&run(&["preset", "list"]).stdout),
        "take-1\n"
    );
    let out = data.path().join("by-name.csv");
    let direct = data.path().join("direct.csv");
    let args = |o: &std::path::Path| -> Vec<String> {
        ["apply", "motions/dance.csv", "-o", o.to_str().unwrap()]
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    let by_name: Vec<String> = [args(&out), vec!["--chain".into(), "take-1".into()]].concat();
    let o = run(&by_name.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut straight = args(&direct);
    straight.extend(stages.iter().map(|s| s.to_string()));
    let o = run(&straight.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        std::fs::read_to_string(&direct).unwrap()
    );
    // Rename and delete; a name that is not there lists the saved ones.
    assert!(
        run(&["preset", "rename", "take-1", "take-2"])
            .status
            .success()
    );
    let o = run(&[
        "apply",
        "motions/dance.csv",
        "--chain",
        "take-1",
        "-o",
        "/dev/null",
    ]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("no preset `take-1`")
            && String::from_utf8_lossy(&o.stderr).contains("did you mean `take-2`? saved: take-2"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(run(&["preset", "delete", "take-2"]).status.success());
    assert_eq!(
        String::from_utf8_lossy(&run(&["preset", "list"]).stdout),
        ""
    );
}

#[test]
fn a_motion_saved_by_name_is_known_to_the_rules_and_the_chat_by_that_name() {
    use crate::support::adverb;
    let data = tempfile::tempdir().unwrap();
    let d = data.path().to_str().unwrap();
    let save = |name: &str, extra: &[&str]| {
        let args = [
            &[
                "apply",
                "motions/wave-right-arm.csv",
                "--effect",
                "mirror",
                "--save",
                name,
                "--data",
                d,
            ][..],
            extra,
        ]
        .concat();
        adverb(&args)
    };
    let o = save("wave-left", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let file = data.path().join("motions/wave-left.csv");
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains(&format!("saved {} (7 channels, 11 frames)", file.display()))
    );
    // Refused: again without --force, a bundled name, a path.
    for (name, extra, says) in [
        ("wave-left", &[][..], "pass --force to replace it"),
        ("greet", &[], "`greet` is a bundled motion"),
        ("../x", &[], "is not a motion's name: it starts with `.`"),
    ] {
        let e = String::from_utf8_lossy(&save(name, extra).stderr).into_owned();
        assert!(e.contains(says), "{name}: {e}");
    }
    assert!(save("wave-left", &["--force"]).status.success());
    let listed = String::from_utf8_lossy(&adverb(&["motions", "--data", d]).stdout).into_owned();
    assert!(
        listed.contains("greet\tbundled")
            && listed.contains(&format!(
                "wave-left\tsaved in {}",
                data.path().join("motions").display()
            )),
        "{listed}"
    );
    // A rules file names it; it loads with the data folder, and without it says what is there.
    let rules = data.path().join("rules.toml");
    std::fs::write(
        &rules,
        crate::support::default_rules().replacen("motion = \"dance\"", "motion = \"wave-left\"", 1),
    )
    .unwrap();
    let o = adverb(&[
        "explain",
        "--rules",
        rules.to_str().unwrap(),
        "--data",
        d,
        "dance",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("motion: wave-left (bound flow)"),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args(["explain", "--rules", rules.to_str().unwrap(), "dance"])
        .current_dir(crate::support::repo())
        .env("ADVERB_CACHE_DIR", crate::support::shared_cache())
        .env("ADVERB_DATA_DIR", data.path().join("elsewhere"))
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("`action.dance.motion`: no bundled `wave-left`")
    );
    // The chat plays it by name: the recorded motion is the saved file's.
    let record = data.path().join("rec");
    let mut child =
        crate::support::spawn_adverb(&["chat", "--data", d, "--record", record.to_str().unwrap()]);
    use std::io::Write as _;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"PLAY wave-left\n")
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let played = std::fs::read_to_string(record.join("turn-001-joy-wave-left.csv")).unwrap();
    assert!(
        played
            .lines()
            .nth(2)
            .unwrap()
            .starts_with("right_shoulder_rotation,"),
        "{played}"
    );
}

#[test]
fn a_pose_captured_from_the_simulator_is_a_posture_known_by_name() {
    use crate::support::adverb;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let (mut sim, path) = crate::support::start_sim(&[]);
    // Move the robot: one pose, the left arm raised and the neck turned.
    let pose = dir.path().join("pose.csv");
    std::fs::write(&pose, "# rate_hz: 4\nleft_shoulder_flexion,neck\n120,60\n").unwrap();
    let o = adverb(&["play", pose.to_str().unwrap(), "--port", &path]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = adverb(&[
        "robot",
        "--port",
        &path,
        "capture",
        "--save-posture",
        "arm-up",
        "--data",
        d,
    ]);
    crate::support::interrupt(&sim);
    sim.wait().unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let saved = dir.path().join("postures/arm-up.csv");
    let e = text(&o.stderr);
    assert!(
        e.contains(&format!("saved {} as posture `arm-up`", saved.display())),
        "{e}"
    );
    assert!(
        e.contains("cannot be switched off to be posed by hand"),
        "{e}"
    );
    // The pose the boards hold: the two joints moved, the rest at the KHR-1's home.
    let captured = std::fs::read_to_string(&saved).unwrap();
    let rows: Vec<&str> = captured.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(
        rows[0].split(',').take(4).collect::<Vec<_>>(),
        [
            "left_shoulder_rotation",
            "left_shoulder_flexion",
            "left_elbow",
            "neck"
        ]
    );
    assert_eq!(
        rows[1],
        "5,120,90,60,175,180,90,88,115,115,90,92,92,65,65,90,88"
    );
    // The posture effect knows it by name: offset 120 - 0 on the shoulder, 60 - 90 on the neck.
    let out = dir.path().join("out.csv");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args([
            "apply",
            "motions/shake-head.csv",
            "--effect",
            "posture",
            "posture=arm-up",
            "weight=0.5",
            "-o",
        ])
        .arg(&out)
        .current_dir(crate::support::repo())
        .env("ADVERB_CACHE_DIR", crate::support::shared_cache())
        .env("ADVERB_DATA_DIR", dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    // shake-head's first keyframe holds the neck at 90: 90 + 0.5 x (60 - 90) = 75.
    let written = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        written.lines().nth(2).unwrap().split(',').next(),
        Some("75"),
        "{written}"
    );
    // A bundled posture's name is refused.
    let o = adverb(&[
        "robot",
        "--port",
        "sim",
        "capture",
        "--save-posture",
        "tired",
        "--data",
        d,
    ]);
    assert!(
        text(&o.stderr).contains("`tired` is a bundled posture"),
        "{}",
        text(&o.stderr)
    );
}
