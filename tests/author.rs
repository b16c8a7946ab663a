//! A plugin author's first hour, outside the repository: `adverb new`, a passing `adverb check`,
//! and the three ways it then breaks (a wrong expected value, a panic, a spec the build does
//! not match), each with the message that says what to fix.

use std::path::Path;

use crate::support::adverb;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn edit(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{}: {from}", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

#[test]
fn a_new_plugin_outside_the_repository_checks_and_breaks_as_it_should() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("gain");
    let d = dir.to_str().unwrap();
    let o = adverb(&["new", "gain", "--dir", d]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for file in [
        "Cargo.toml",
        "rust-toolchain.toml",
        "gain.toml",
        "src/lib.rs",
        "README.md",
        "golden/identity/SOURCE.md",
        "golden/hand-double/expected.csv",
    ] {
        assert!(dir.join(file).is_file(), "{file}");
    }
    let o = adverb(&["new", "gain", "--dir", d]);
    assert!(text(&o.stderr).contains("exists already; nothing was written"));

    // As made: it builds, and passes every check and its two golden cases.
    let o = adverb(&["check", d]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}\n{}", text(&o.stderr));
    assert!(
        out.contains("golden ") && out.contains(": 2 passed, 0 failed"),
        "{out}"
    );
    assert!(out.ends_with("PASS gain\n"), "{out}");

    // A wrong expected value: the case, the frame, expected against actual.
    let expected = dir.join("golden/hand-double/expected.csv");
    edit(&expected, "\n30\n", "\n31\n");
    let o = adverb(&["check", d]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("FAIL golden hand-double"), "{out}");
    assert!(
        out.contains("frame     2: expected    31.000000  actual    30.000000"),
        "{out}"
    );
    edit(&expected, "\n31\n", "\n30\n");

    // A panic: its message and line, and which corner of which parameter caused it.
    let lib = dir.join("src/lib.rs");
    edit(
        &lib,
        "    let amount = params.amount as f32;",
        "    let amount = params.amount as f32;\n    assert!(amount < 3.0, \"amount {amount} is too large\");",
    );
    let o = adverb(&["check", d]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("amount = 4 on ")
            && out.contains("panicked: amount 4 is too large (at src/lib.rs:"),
        "{out}"
    );
    edit(
        &lib,
        "\n    assert!(amount < 3.0, \"amount {amount} is too large\");",
        "",
    );

    // A spec changed after the build: refused, with the difference and the command that fixes it.
    let spec = dir.join("gain.toml");
    edit(&spec, "default = 1.0", "default = 1.5");
    let spec_arg = spec.to_str().unwrap();
    let o = adverb(&["--specs", spec_arg, "effects"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("it was built against a different spec than") && err.contains("adverb build"),
        "{err}"
    );
    let o = adverb(&["build", d]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = adverb(&["--specs", spec_arg, "effects"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

/// `adverb ARGS` in `dir`, its installed effects and data in `home/` (not the user's), `input`
/// on its standard input.
fn author(home: &Path, dir: &Path, args: &[&str], input: &str) -> std::process::Output {
    use std::io::Write as _;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args(args)
        .current_dir(dir)
        .env("ADVERB_CACHE_DIR", crate::support::shared_cache())
        .env("ADVERB_EFFECTS_DIR", home.join("effects"))
        .env("ADVERB_DATA_DIR", home.join("data"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

/// The bundled rules with `stage` as the first stage of the shared chain.
fn rules_with(stage: &str) -> String {
    let rules =
        std::fs::read_to_string(crate::support::repo().join("effect-specs/rules/default.toml"))
            .unwrap();
    let at = rules.find("\n[[chain.stage]]\n").unwrap() + 1;
    format!("{}{stage}\n\n{}", &rules[..at], &rules[at..])
}

#[test]
fn an_installed_effect_is_loaded_by_every_command_without_specs() {
    let tmp = tempfile::tempdir().unwrap();
    let (home, work) = (tmp.path().join("home"), tmp.path().join("work"));
    std::fs::create_dir_all(&work).unwrap();
    let run = |args: &[&str], input: &str| author(&home, &work, args, input);
    // The whole path of a new author, timed: an empty folder to their effect in a conversation.
    let started = std::time::Instant::now();
    let o = run(&["new", "follow-through"], "");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = run(&["check", "follow-through"], "");
    assert!(o.status.success(), "{}{}", text(&o.stdout), text(&o.stderr));
    let o = run(&["install", "follow-through"], "");
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}{}", text(&o.stderr));
    assert!(out.contains("installed `follow-through` 0.1.0 in"), "{out}");
    std::fs::write(
        work.join("mine.toml"),
        rules_with("[[chain.stage]]\neffect = \"follow-through\"\nparams = { amount = 1.5 }"),
    )
    .unwrap();
    let o = run(
        &["chat", "--rules", "mine.toml", "--speak", "none"],
        "hello\nQUIT\n",
    );
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}{}", text(&o.stderr));
    assert!(out.contains("follow-through amount=1.5 →"), "{out}");
    println!(
        "empty folder → new, check, install → a conversation using it: {:.1} s",
        started.elapsed().as_secs_f64()
    );

    // Every command sees it, and says where it came from; the README names the real artefact.
    let o = run(&["effects"], "");
    let out = text(&o.stdout);
    assert!(
        out.contains("follow-through 0.1.0 — Follow through\n    installed in ")
            && out.contains("— Kochanek-Bartels interpolation\n    bundled\n"),
        "{out}"
    );
    let readme = std::fs::read_to_string(work.join("follow-through/README.md")).unwrap();
    assert!(
        readme.contains("release/follow_through.wasm") && !readme.contains("follow-through.wasm")
    );
    assert!(
        readme.contains("--effect follow-through amount=2.5 -o"),
        "{readme}"
    );
    // A changed spec: the README's usage follows at the next build.
    let spec = work.join("follow-through/follow-through.toml");
    edit(&spec, "max = 4.0", "max = 8.0");
    let o = run(&["build", "follow-through"], "");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let readme = std::fs::read_to_string(work.join("follow-through/README.md")).unwrap();
    assert!(
        readme.contains("amount=4.5 -o") && readme.contains("| 0..8 |"),
        "{readme}"
    );

    // `new` refuses a loaded id, bundled or installed.
    let o = run(&["new", "follow-through", "--dir", "again"], "");
    assert!(
        text(&o.stderr).contains("`follow-through` is the id of a loaded effect (installed in"),
        "{}",
        text(&o.stderr)
    );
    let o = run(&["new", "multires", "--dir", "again"], "");
    assert!(text(&o.stderr).contains("(bundled;"), "{}", text(&o.stderr));

    // Uninstalled, the rules name an unknown effect, and the message says how to load it.
    let o = run(&["uninstall", "follow-through"], "");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = run(&["uninstall", "follow-through"], "");
    assert!(
        text(&o.stderr).contains("is not installed in"),
        "{}",
        text(&o.stderr)
    );
    let o = run(&["explain", "--rules", "mine.toml", "hello"], "");
    let err = text(&o.stderr);
    assert!(
        err.contains("mine.toml:")
            && err.contains("unknown effect `follow-through`")
            && err.contains("`adverb install PLUGIN_DIR`")
            && err.contains("`--specs PLUGIN_DIR`"),
        "{err}"
    );
    // At the `effect` key's own line.
    let line = std::fs::read_to_string(work.join("mine.toml"))
        .unwrap()
        .lines()
        .position(|l| l == "effect = \"follow-through\"")
        .unwrap()
        + 1;
    assert!(
        err.contains(&format!("mine.toml:{line}: unknown effect")),
        "{err}"
    );
}

#[test]
fn a_bundled_id_is_installed_only_on_purpose() {
    let tmp = tempfile::tempdir().unwrap();
    let (home, work) = (tmp.path().join("home"), tmp.path().join("work"));
    std::fs::create_dir_all(&work).unwrap();
    let run = |args: &[&str]| author(&home, &work, args, "");
    // A spec of the bundled passthrough's id, with the bundled build beside it.
    let repo = crate::support::repo();
    let mine = work.join("passthrough");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::copy(
        repo.join("effect-specs/passthrough.toml"),
        mine.join("passthrough.toml"),
    )
    .unwrap();
    let (_, wasm) = adverb_core::bundled::PLUGINS
        .iter()
        .find(|(f, _)| *f == "passthrough.wasm")
        .unwrap();
    std::fs::write(mine.join("passthrough.wasm"), wasm).unwrap();
    let o = run(&["install", "passthrough"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("`passthrough` is a bundled effect") && err.contains("--allow-override"),
        "{err}"
    );
    assert!(!home.join("effects/passthrough").exists());
    let o = run(&["--allow-override", "install", "passthrough"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = run(&["effects"]);
    assert!(
        text(&o.stdout).contains("passthrough 0.1.0 — Passthrough\n    installed in "),
        "{}",
        text(&o.stdout)
    );
    // An install left half-written (a hidden folder) is not loaded.
    let half = home.join("effects/.passthrough.installing");
    std::fs::create_dir_all(&half).unwrap();
    std::fs::copy(mine.join("passthrough.toml"), half.join("passthrough.toml")).unwrap();
    let o = run(&["effects"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // A folder put there by hand cannot take over a bundled effect.
    std::fs::remove_file(home.join("effects/passthrough/overrides-bundled")).unwrap();
    let o = run(&["effects"]);
    let err = text(&o.stderr);
    assert!(
        err.contains("effect `passthrough` is already loaded from effect-specs/passthrough.toml")
            && err.contains("`adverb install --allow-override` it again"),
        "{err}"
    );
}

#[test]
fn every_template_builds_passes_check_and_shows_its_helpers() {
    let tmp = tempfile::tempdir().unwrap();
    let home = tmp.path().join("home");
    for (template, helper) in [
        ("channels", "motion.pick(&params.channels)"),
        ("filter", "let mut state = first;"),
        ("time", "motion.start_times()"),
    ] {
        let id = format!("my-{template}");
        let o = author(&home, tmp.path(), &["new", &id, "--template", template], "");
        assert!(o.status.success(), "{}", text(&o.stderr));
        let dir = tmp.path().join(&id);
        let lib = std::fs::read_to_string(dir.join("src/lib.rs")).unwrap();
        assert!(
            lib.contains(helper) && lib.contains("cargo doc -p adverb-plugin --open"),
            "{lib}"
        );
        let o = author(&home, tmp.path(), &["check", &id], "");
        let out = text(&o.stdout);
        assert!(o.status.success(), "{template}: {out}{}", text(&o.stderr));
        assert!(
            out.contains("ok   neutral case identity") && out.ends_with(&format!("PASS {id}\n")),
            "{out}"
        );
        // Each build's host crates take 160 MB, and CI's disk is small.
        if template != "filter" {
            std::fs::remove_dir_all(dir.join("target")).unwrap();
        }
    }
    // The SDK's API docs, as the generated crates point to them.
    let o = std::process::Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["doc", "-p", "adverb-plugin", "--no-deps"])
        .env_remove("CARGO_TARGET_DIR")
        .current_dir(tmp.path().join("my-filter"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let docs = tmp
        .path()
        .join("my-filter/target/doc/adverb_plugin/struct.Motion.html");
    assert!(
        std::fs::read_to_string(docs)
            .unwrap()
            .contains("start_times")
    );
    // The time template's keyframe case: its frames' own durations, not the rate, time the sway.
    let case = tmp
        .path()
        .join("my-time/golden/hand-keyframe-durations/input.csv");
    assert!(
        std::fs::read_to_string(case)
            .unwrap()
            .contains("duration_s")
    );
}

#[test]
fn check_refuses_half_made_cases_and_an_effect_without_an_identity_case() {
    let tmp = tempfile::tempdir().unwrap();
    let home = tmp.path().join("home");
    let o = author(&home, tmp.path(), &["new", "gain"], "");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let golden = tmp.path().join("gain/golden");
    let check = || {
        let o = author(&home, tmp.path(), &["check", "gain"], "");
        (o.status.code(), text(&o.stdout))
    };
    // A case without its chain: counted and failed, with what is missing.
    std::fs::remove_file(golden.join("hand-double/chain.toml")).unwrap();
    let (code, out) = check();
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("FAIL golden hand-double") && out.contains("missing chain.toml: a case holds"),
        "{out}"
    );
    assert!(out.contains(": 1 passed, 1 failed"), "{out}");
    std::fs::write(
        golden.join("hand-double/chain.toml"),
        "[[stage]]\neffect = \"gain\"\nparams = { amount = 2.0 }\n",
    )
    .unwrap();
    // A new case folder with only its input.
    std::fs::create_dir_all(golden.join("hand-more")).unwrap();
    std::fs::copy(
        golden.join("identity/input.csv"),
        golden.join("hand-more/input.csv"),
    )
    .unwrap();
    let (code, out) = check();
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("missing chain.toml, expected.csv"), "{out}");
    std::fs::remove_dir_all(golden.join("hand-more")).unwrap();
    assert_eq!(check().0, Some(0));
    // No identity case: renamed away, it fails with the reason.
    std::fs::rename(golden.join("identity"), golden.join("flat")).unwrap();
    let (code, out) = check();
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("FAIL no identity case: add a case `identity`"),
        "{out}"
    );
    // An `identity` whose output is not its input is no identity case…
    std::fs::rename(golden.join("hand-double"), golden.join("identity-double")).unwrap();
    let (code, out) = check();
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("identity-double: expected.csv is not its input.csv"),
        "{out}"
    );
    // …but a documented neutral case is one.
    std::fs::rename(
        golden.join("identity-double"),
        golden.join("neutral-double"),
    )
    .unwrap();
    let (code, out) = check();
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("ok   neutral case neutral-double"), "{out}");
}

#[test]
fn watch_says_in_words_what_changed_and_what_is_half_made() {
    use std::io::{BufRead, BufReader};
    let tmp = tempfile::tempdir().unwrap();
    let home = tmp.path().join("home");
    let o = author(&home, tmp.path(), &["new", "gain"], "");
    assert!(o.status.success(), "{}", text(&o.stderr));
    let dir = tmp.path().join("gain");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args(["check", "gain", "--watch"])
        .current_dir(tmp.path())
        .env("ADVERB_CACHE_DIR", crate::support::shared_cache())
        .env("ADVERB_EFFECTS_DIR", home.join("effects"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let stdout = child.stdout.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    // The lines up to the next "watching …", within a minute (a build can take that long).
    let next = || {
        let mut lines = Vec::new();
        while let Ok(line) = rx.recv_timeout(std::time::Duration::from_secs(120)) {
            if line.starts_with("watching ") {
                return lines;
            }
            lines.push(line);
        }
        panic!("no `watching` line after {lines:?}");
    };
    let first = next();
    assert!(first.iter().any(|l| l == "PASS gain"), "{first:?}");
    std::fs::remove_dir_all(dir.join("golden/hand-double")).unwrap();
    let lines = next().join("\n");
    assert!(lines.contains("deleted golden/hand-double/"), "{lines}");
    assert!(lines.contains(": 1 passed, 0 failed"), "{lines}");
    std::fs::create_dir_all(dir.join("golden/hand-new")).unwrap();
    std::fs::copy(
        dir.join("golden/identity/input.csv"),
        dir.join("golden/hand-new/input.csv"),
    )
    .unwrap();
    let lines = next().join("\n");
    assert!(lines.contains("new golden/hand-new/input.csv"), "{lines}");
    assert!(
        lines.contains("FAIL golden hand-new")
            && lines.contains("missing chain.toml, expected.csv"),
        "{lines}"
    );
    let _ = child.kill();
    let _ = child.wait();
}

#[test]
#[ignore = "needs Python 3 with NumPy: `ADVERB_PYTHON=target/ci-venv/bin/python cargo test -- --ignored from_python` (.ci/run does)"]
fn golden_from_python_writes_the_expected_numbers_from_the_authors_reference() {
    let tmp = tempfile::tempdir().unwrap();
    let home = tmp.path().join("home");
    let o = author(
        &home,
        tmp.path(),
        &["new", "sway", "--template", "time"],
        "",
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let dir = tmp.path().join("sway");
    // A new case with no expected numbers yet: the reference works them.
    let case = dir.join("golden/numpy-quarters");
    std::fs::create_dir_all(&case).unwrap();
    std::fs::write(
        case.join("input.csv"),
        "# rate_hz: 8\nneck,left_elbow\n90,80\n90,80\n90,80\n",
    )
    .unwrap();
    std::fs::write(
        case.join("chain.toml"),
        "[[stage]]\neffect = \"sway\"\nparams = { amplitude = 4.0, period_s = 0.5 }\n",
    )
    .unwrap();
    let o = author(
        &home,
        &dir,
        &["golden", "golden", "--from-python", "reference.py"],
        "",
    );
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}{}", text(&o.stderr));
    assert!(
        out.contains("wrote golden/numpy-quarters/expected.csv (from reference.py)"),
        "{out}"
    );
    // At 8 Hz frames start 0, 1/8, 2/8 s: 4·sin(2π t / 0.5 s) = 0, 4, 0 (sin π is 1.2e-16).
    let expected = adverb_core::golden::read_csv(&case.join("expected.csv")).unwrap();
    for (channel, base) in expected.channels.iter().zip([90.0, 80.0]) {
        let want = [base, base + 4.0, base];
        for (got, want) in channel.samples.iter().zip(want) {
            assert!(
                (got - want).abs() < 1e-4,
                "{}: {:?}",
                channel.name,
                channel.samples
            );
        }
    }
    assert!(
        std::fs::read_to_string(case.join("SOURCE.md"))
            .unwrap()
            .contains("computed by reference.py")
    );
    // …and the plugin agrees with it: every case passes.
    assert!(
        out.contains("PASS numpy-quarters") && out.contains("0 failed"),
        "{out}"
    );
    // A reference that is wrong is caught by the plugin's check.
    edit(
        &dir.join("reference.py"),
        "params[\"amplitude\"]",
        "2 * params[\"amplitude\"]",
    );
    let o = author(
        &home,
        &dir,
        &["golden", "golden", "--from-python", "reference.py"],
        "",
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stdout));
}

/// `adverb check --robot poppy-humanoid` runs the effects on the Poppy's own motions and edge
/// cases on its joints, with its profile filling the postures and mirror maps.
#[test]
fn effects_are_checked_on_another_robots_motions() {
    let robot = adverb_motion::robot::RobotProfile::resolve("poppy-humanoid").unwrap();
    let motions = adverb_core::check::standard_motions_for(&robot);
    let names: Vec<&str> = motions.iter().map(|(n, _)| n.as_str()).collect();
    assert!(
        names.contains(&"greet") && names.contains(&"one frame"),
        "{names:?}"
    );
    for (name, m) in &motions {
        for c in &m.channels {
            assert!(robot.joint(&c.name).is_some(), "{name}: {}", c.name);
        }
    }
    let o = adverb(&[
        "check",
        "effect-specs/mirror.toml",
        "effect-specs/posture.toml",
        "--robot",
        "poppy-humanoid",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        out.contains("PASS mirror") && out.contains("PASS posture"),
        "{out}"
    );
}
