//! The studio never loses work, in a real browser (headless Chromium, `tests/browser.rs`): undo
//! and redo, a restart that keeps the session and its history, edits refused visibly while the
//! studio is down, two tabs editing at once, numbers that are numbers, a keyboard that reaches
//! every named control, and a page that fits from 1024 × 768 to 1920 × 1080.

use serde_json::{Value as Json, json};

use crate::browser::{Browser, free_port};
use crate::studio_guard::start;

/// Sets a control's value and fires `input`, as a slider being dragged does.
const DRAG: &str = "const [css, v] = arguments; const e = document.querySelector(css); \
    e.value = v; e.dispatchEvent(new Event('input')); return e.value;";
/// Fires `change` on a control: the end of a drag.
const LET_GO: &str = "document.querySelector(arguments[0]).dispatchEvent(new Event('change'));";
/// Picks a select's option and fires `change`.
const PICK: &str = "const [css, v] = arguments; const e = document.querySelector(css); \
    e.value = v; e.dispatchEvent(new Event('change')); return e.value;";

const CONTROL: char = '\u{E009}';
const SHIFT: char = '\u{E008}';
const TAB: char = '\u{E004}';
const ARROW_UP: char = '\u{E013}';

/// The selector of stage `i`'s parameter `param`'s control of `kind` (`range`, `number`).
fn control(i: usize, param: &str, kind: &str) -> String {
    format!("#stages .stage[data-stage='{i}'] .param[data-param='{param}'] input[type={kind}]")
}

fn add_stage(b: &Browser, effect: &str) {
    let n = b.js("return studio.chain.stages.length", json!([]));
    b.js(PICK, json!(["#add-effect", effect]));
    b.click("#add-stage");
    b.wait_for(
        &format!("studio.chain.stages.length === {}", n.as_u64().unwrap() + 1),
        20,
    );
}

/// Clicks motion `name` in the list and waits for it on the bench.
fn open_motion(b: &Browser, name: &str) {
    b.click(&format!("#motions option[value='{name}']"));
    b.wait_for(
        &format!("studio.motion && studio.motion.name === {}", json!(name)),
        20,
    );
}

/// What the page holds of the session: the motion, the chain, the picks and the history.
fn state(b: &Browser) -> Json {
    b.js(
        "return {motion: studio.motion.name, stages: studio.chain.stages, \
         selected: studio.chain.selected, picks: studio.chain.picks, \
         undo: studio.history.undo, redo: studio.history.redo}",
        json!([]),
    )
}

fn undo_count(b: &Browser) -> u64 {
    b.js("return studio.history.undo.length", json!([]))
        .as_u64()
        .unwrap()
}

fn no_page_errors(b: &Browser) {
    assert_eq!(b.js("return studio.pageErrors", json!([])), json!([]));
}

#[test]
fn undo_redo_and_a_restart_lose_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let listen = format!("127.0.0.1:{}", free_port());
    let token = "a-token-for-this-test-0001";
    let args = [
        "--listen",
        &listen,
        "--token",
        token,
        "--data",
        data.to_str().unwrap(),
    ];
    let studio = start(&args);
    let b = Browser::start();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0 && studio.history", 60);

    // Five edits: a motion, two stages, a drag of tension (one step however many moves), a
    // bypass.
    open_motion(&b, "wave-right-arm");
    add_stage(&b, "kb-interp");
    add_stage(&b, "resample");
    b.wait_for("studio.history.undo.at(-1) === 'add resample'", 20);
    let tension = control(0, "tension", "range");
    let before = undo_count(&b);
    for v in ["0.1", "0.2", "0.3", "0.45"] {
        b.js(DRAG, json!([tension, v]));
    }
    b.js(LET_GO, json!([tension]));
    b.wait_for("studio.chain.stages[0].params.tension === 0.45", 20);
    b.wait_for(
        &format!("studio.history.undo.length === {}", before + 1),
        20,
    );
    b.click("#stages .stage[data-stage='1'] .bypass");
    b.wait_for("studio.chain.stages[1].bypass === true", 20);
    let edited = state(&b);

    // Undo three times (the buttons, then the keyboard), redo twice.
    b.click("#undo");
    b.wait_for("studio.chain.stages[1].bypass === false", 20);
    b.click("#undo");
    b.wait_for("studio.chain.stages[0].params.tension === 0", 20);
    b.js("document.getElementById('motions').focus()", json!([]));
    b.chord(&[CONTROL], 'z');
    b.wait_for("studio.chain.stages.length === 1", 20);
    b.chord(&[CONTROL, SHIFT], 'z');
    b.wait_for("studio.chain.stages.length === 2", 20);
    b.click("#redo");
    b.wait_for(
        "studio.chain.stages[0].params.tension === 0.45 && studio.history.redo.length === 1",
        20,
    );
    let wanted = state(&b);
    assert_eq!(wanted["redo"].as_array().unwrap().len(), 1, "{wanted}");
    assert_eq!(wanted["stages"][0], edited["stages"][0]);
    let shown = b.js(
        "return document.getElementById('history-list').children.length",
        json!([]),
    );
    assert_eq!(
        shown.as_u64().unwrap() as usize,
        wanted["undo"].as_array().unwrap().len() + 1,
        "the history shows every step, the undone one too"
    );

    // The studio goes down: the page says so, and an edit is refused visibly, not dropped.
    drop(studio);
    b.wait_for("!document.getElementById('offline').hidden", 20);
    b.js("document.getElementById('add-stage').click()", json!([]));
    let refused = b.wait_for("document.getElementById('notice').textContent", 10);
    assert!(
        refused.as_str().unwrap().starts_with("not sent (add)"),
        "{refused}"
    );

    // It comes back: the page reconnects by itself and shows the same session and history,
    // and says what was restored. The robot's status is the new studio's, not the old one's.
    let studio = start(&args);
    b.wait_for(
        "document.getElementById('offline').hidden && studio.restored",
        30,
    );
    b.wait_for(
        "studio.motion.name === 'wave-right-arm' && studio.result",
        30,
    );
    assert_eq!(state(&b), wanted);
    let restored = b.js("return studio.restored", json!([]));
    assert!(
        restored
            .as_str()
            .unwrap()
            .contains("wave-right-arm, 2 stages"),
        "{restored}"
    );
    let play = b.js(
        "return document.getElementById('play-status').textContent",
        json!([]),
    );
    assert!(play.as_str().unwrap().starts_with("idle"), "{play}");
    // The history goes on: undo and redo still walk it.
    b.click("#undo");
    b.wait_for("studio.chain.stages[0].params.tension === 0", 20);
    b.click("#redo");
    b.wait_for("studio.chain.stages[0].params.tension === 0.45", 20);
    no_page_errors(&b);
    drop(studio);
}

#[test]
fn two_tabs_editing_at_once_lose_no_keystroke() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let (studio, b) = open(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    open_motion(&b, "wave-right-arm");
    add_stage(&b, "kb-interp");
    add_stage(&b, "resample");
    let first = b.new_tab();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0 && studio.chain.stages.length === 2", 60);
    let other = b.handle();
    b.switch_to(&first);

    // Tab one types a tension digit by digit; between its keys, tab two drags resample's rate.
    let number = control(0, "tension", "number");
    b.click(&number);
    b.js(
        "document.querySelector(arguments[0]).select()",
        json!([number]),
    );
    b.keys("0.");
    let rate = control(1, "rate", "range");
    for (k, v) in ["4", "5"].iter().zip(["2", "2.5"]) {
        b.switch_to(&other);
        b.js(DRAG, json!([rate, v]));
        b.switch_to(&first);
        b.wait_for(&format!("studio.chain.stages[1].params.rate === {v}"), 20);
        // The box still has the focus, and the next key lands in it.
        let focused = b.js(
            "return document.activeElement === document.querySelector(arguments[0])",
            json!([number]),
        );
        assert_eq!(focused, json!(true), "the other tab's drag took the focus");
        b.keys(k);
    }
    let typed = b.js(
        "return document.querySelector(arguments[0]).value",
        json!([number]),
    );
    assert_eq!(typed, json!("0.45"));
    b.wait_for("studio.chain.stages[0].params.tension === 0.45", 20);
    // A drag in progress here (its slider focused) survives the other tab toggling a checkbox
    // of the same stage: the slider is the same element, and its next move still counts.
    let slider = control(0, "tension", "range");
    b.js(
        "window.held = document.querySelector(arguments[0]); window.held.focus();",
        json!([slider]),
    );
    b.switch_to(&other);
    b.click(
        "#stages .stage[data-stage='0'] .param[data-param='keep_duration'] input[type=checkbox]",
    );
    b.switch_to(&first);
    b.wait_for("studio.chain.stages[0].params.keep_duration === true", 20);
    let same = b.js(
        "return window.held === document.querySelector(arguments[0]) && document.activeElement === window.held",
        json!([slider]),
    );
    assert_eq!(
        same,
        json!(true),
        "the other tab's change replaced the slider being dragged"
    );
    b.js(DRAG, json!([slider, "0.6"]));
    b.wait_for("studio.chain.stages[0].params.tension === 0.6", 20);
    // And the other tab has it too.
    b.switch_to(&other);
    b.wait_for("studio.chain.stages[0].params.tension === 0.6", 20);
    no_page_errors(&b);
}

#[test]
fn numbers_are_numbers_and_the_keyboard_reaches_every_named_control() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let (studio, b) = open(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    open_motion(&b, "wave-right-arm");
    add_stage(&b, "kb-interp");
    b.js(DRAG, json!([control(0, "tension", "range"), "0.3"]));
    b.wait_for("studio.chain.stages[0].params.tension === 0.3", 20);

    // Clicking a parameter's name does nothing to its value.
    b.click("#stages .stage[data-stage='0'] .param[data-param='tension'] label");
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(
        b.js("return studio.chain.stages[0].params.tension", json!([])),
        json!(0.3)
    );
    // Not a number: refused beside the box, the value stays and the box shows it again.
    let number = control(0, "tension", "number");
    b.click(&number);
    b.js(
        "document.querySelector(arguments[0]).select()",
        json!([number]),
    );
    b.keys("abc\t");
    let refusal = "document.querySelector(\"#stages .stage[data-stage='0'] .param[data-param='tension'] .param-error\")";
    let said = b.wait_for(&format!("!{refusal}.hidden && {refusal}.textContent"), 10);
    assert!(said.as_str().unwrap().starts_with("not a number"), "{said}");
    assert_eq!(
        b.js(
            "return document.querySelector(arguments[0]).value",
            json!([number])
        ),
        json!("0.3")
    );
    // Out of range (tension is -1..1): clamped, and it says so.
    b.click(&number);
    b.js(
        "document.querySelector(arguments[0]).select()",
        json!([number]),
    );
    b.keys("5\t");
    b.wait_for("studio.chain.stages[0].params.tension === 1", 20);
    let said = b.wait_for(&format!("{refusal}.textContent"), 10);
    assert!(said.as_str().unwrap().contains("1 is used"), "{said}");
    // An arrow key moves a hundredth of the range (0.02 for -1..1), Shift a thousandth.
    let range = control(0, "tension", "range");
    b.js(DRAG, json!([range, "0.3"]));
    b.wait_for("studio.chain.stages[0].params.tension === 0.3", 20);
    b.js(
        "document.querySelector(arguments[0]).focus()",
        json!([range]),
    );
    b.keys(&ARROW_UP.to_string());
    b.wait_for("studio.chain.stages[0].params.tension === 0.32", 20);
    b.chord(&[SHIFT], ARROW_UP);
    b.wait_for("studio.chain.stages[0].params.tension === 0.322", 20);

    // Tab from the top reaches every control, in the page's order, and each has a name.
    b.js(
        "document.activeElement.blur(); window.scrollTo(0, 0)",
        json!([]),
    );
    let mut seen = Vec::new();
    for _ in 0..400 {
        b.keys(&TAB.to_string());
        let name = b.js(
            "const e = document.activeElement; if (!e || e === document.body) return null; \
             const label = e.labels && e.labels[0] ? e.labels[0].textContent : ''; \
             return e.id || e.getAttribute('aria-label') || label || e.textContent.trim();",
            json!([]),
        );
        if let Some(n) = name.as_str() {
            seen.push(n.to_string());
        }
    }
    // One whole round, from the first control of the page.
    let top = seen
        .iter()
        .position(|s| s == "undo")
        .expect("Tab reached Undo");
    let seen = &seen[top..];
    let at = |name: &str| {
        seen.iter()
            .position(|s| s == name)
            .unwrap_or_else(|| panic!("Tab never reached {name}: {seen:?}"))
    };
    let order = [
        "undo",
        "motions",
        "upload-button",
        "add-effect",
        "1. kb-interp",
        "param-0-tension",
        "load-chain-button",
        "play-robot",
    ];
    let places: Vec<usize> = order.iter().map(|n| at(n)).collect();
    assert!(
        places.windows(2).all(|w| w[0] < w[1]),
        "tab order {order:?} at {places:?}: {seen:?}"
    );
    let unnamed = b.js(
        "return [...document.querySelectorAll('button, input, select, textarea, canvas[tabindex]')] \
         .filter((e) => e.offsetParent !== null && e.type !== 'file') \
         .filter((e) => !(e.getAttribute('aria-label') || (e.labels && e.labels.length) \
                          || e.textContent.trim() || e.title)) \
         .map((e) => e.outerHTML.slice(0, 80))",
        json!([]),
    );
    assert_eq!(unnamed, json!([]), "controls without a name");

    // ↓ keeps the focus on the moved stage's ↓.
    add_stage(&b, "resample");
    b.js(
        "document.querySelector(\"#stages .stage[data-stage='0'] [data-role='down']\").focus()",
        json!([]),
    );
    b.keys(" ");
    b.wait_for("studio.chain.stages[1].effect === 'kb-interp'", 20);
    let focus = b.wait_for(
        "document.activeElement.closest('.stage') && document.activeElement.closest('.stage').dataset.stage",
        10,
    );
    assert_eq!(focus, json!("1"));
    no_page_errors(&b);
    drop(studio);
}

#[test]
fn the_page_fits_from_1024_by_768_to_1920_by_1080() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let (studio, b) = open(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    for (w, h) in [(1024, 768), (1280, 800), (1920, 1080)] {
        b.resize(w, h);
        b.wait_for(&format!("window.innerWidth <= {w}"), 10);
        // The page lays itself out again after a resize (its plots on `resize`, the figure by a
        // ResizeObserver): measure until it fits, for up to 10 s, and judge the last measure.
        let measure = || {
            b.js(
                "const d = document.documentElement; const fig = document.getElementById('figure').getBoundingClientRect(); \
                 return {sideways: d.scrollWidth - d.clientWidth, figure_right: fig.right, width: d.clientWidth, \
                         tabs: document.getElementById('tabs').getBoundingClientRect().top, height: window.innerHeight, \
                         chain: document.getElementById('left').getBoundingClientRect().width}",
                json!([]),
            )
        };
        let settled = std::time::Instant::now() + std::time::Duration::from_secs(10);
        let mut fit = measure();
        while (fit["sideways"] != json!(0) || fit["figure_right"].as_f64() > fit["width"].as_f64())
            && std::time::Instant::now() < settled
        {
            std::thread::sleep(std::time::Duration::from_millis(100));
            fit = measure();
        }
        assert_eq!(
            fit["sideways"],
            json!(0),
            "{w}×{h}: scrolls sideways: {fit}"
        );
        assert!(
            fit["figure_right"].as_f64().unwrap() <= fit["width"].as_f64().unwrap(),
            "{w}×{h}: the robot is cut off: {fit}"
        );
        assert!(
            fit["tabs"].as_f64().unwrap() < fit["height"].as_f64().unwrap(),
            "{w}×{h}: the tabs are below the fold: {fit}"
        );
        if w == 1920 {
            assert!(fit["chain"].as_f64().unwrap() > 340.0, "{fit}");
        }
    }
    no_page_errors(&b);
    drop(studio);
}

/// The studio with `args`, a browser on it, the page loaded.
fn open(args: &[&str]) -> (crate::browser::Studio, Browser) {
    let studio = start(args);
    let b = Browser::start();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0", 60);
    (studio, b)
}

#[test]
fn h2h_exports_say_what_they_lose_and_read_back_as_the_cli_reads_them() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let (studio, b) = open(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    let walk = crate::support::fixtures().join("kondo/walkforwards.scr");
    b.type_into("#upload", walk.to_str().unwrap());
    b.wait_for(
        "studio.motion.name === 'walkforwards.scr' && studio.result",
        30,
    );
    let walk_s = b.js("return studio.motion.layout.duration_s", json!([]));
    b.click("#export button[data-format='h2h']");
    let export = b.wait_for("studio.downloads.at(-1) && studio.downloads.at(-1).name.endsWith('.h2h.csv') && studio.downloads.at(-1)", 20);
    // H2H keeps no times: the export says so, beside the export buttons.
    let lost = export["lost"]
        .as_str()
        .expect("the export says what it lost");
    assert!(lost.starts_with("H2H keeps no times"), "{lost}");
    let shown = b.js(
        "return document.getElementById('export-note').textContent",
        json!([]),
    );
    assert!(
        shown.as_str().unwrap().contains("H2H keeps no times"),
        "{shown}"
    );
    // Read back under "format: auto", by its header, even named plain `.csv`.
    let text = export["text"].as_str().unwrap();
    let file = tmp.path().join("walk-export.csv");
    std::fs::write(&file, text).unwrap();
    b.type_into("#upload", file.to_str().unwrap());
    b.wait_for("studio.motion.name === 'walk-export.csv'", 30);
    let page = b.js(
        "return [studio.motion.keyframes, studio.motion.layout.channels.length, studio.motion.layout.source_frames, studio.motion.layout.duration_s]",
        json!([]),
    );
    assert_eq!(page[0], json!(true), "read as H2H keyframes: {page}");
    assert_eq!(page[2], json!(29), "{page}");
    // The CLI reads the same file the same way, to the same duration.
    let out = tmp.path().join("back.csv");
    let o = crate::support::adverb(&["apply", file.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let page_s = page[3].as_f64().unwrap();
    assert!(
        stderr.contains(&format!("keyframes, {page_s:.2} s")),
        "the CLI read {stderr}, the page {page_s:.2} s (the walk was {walk_s} s)"
    );
    no_page_errors(&b);
    drop(studio);
}

#[test]
fn the_play_status_says_one_true_thing() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let (studio, b) = open(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    let status = || {
        b.js(
            "return document.getElementById('play-status').textContent",
            json!([]),
        )
        .as_str()
        .unwrap()
        .to_string()
    };
    assert!(status().starts_with("idle"), "{}", status());
    // A BVH's channels are not the robot's joints: not played, and never "playing".
    let bvh = crate::support::fixtures().join("bvh/bvhtools_test3_first120.bvh");
    b.type_into("#upload", bvh.to_str().unwrap());
    b.wait_for("studio.motion.bvh && studio.result", 30);
    b.click("#play-robot");
    b.wait_for("studio.lastPlay && studio.lastPlay.state === 'refused'", 30);
    let said = status();
    assert!(
        said.contains("not played") && !said.contains("playing"),
        "{said}"
    );
    // A long motion: playing k of n; a reload mid-play still says so; Stop says where.
    b.click("#motions option[value='dance']");
    b.wait_for(
        "studio.motion.name === 'dance' && studio.result && studio.result.play_error === null",
        30,
    );
    // A second tab keeps the robot going while the first reloads (with no tab open, a play
    // stops where it is).
    let first = b.new_tab();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0", 30);
    b.switch_to(&first);
    b.click("#play-robot");
    b.wait_for(
        "studio.lastPlay.state === 'playing' && studio.lastPlay.sent > 3",
        30,
    );
    b.goto(&studio.url);
    b.wait_for("studio.lastPlay && studio.lastPlay.state === 'playing'", 30);
    assert!(status().contains("playing, frame"), "{}", status());
    b.click("#stop-robot");
    b.wait_for("studio.lastPlay.state === 'stopped'", 30);
    let said = status();
    assert!(
        said.contains("stopped at frame") && !said.contains("playing"),
        "{said}"
    );
    // Home: going, then there.
    b.click("#home-robot");
    b.wait_for("studio.lastPlay.state === 'home'", 30);
    assert!(status().starts_with("home reached"), "{}", status());
    no_page_errors(&b);
    drop(studio);
}

#[test]
fn rules_edits_are_asked_about_kept_and_their_errors_shown_at_their_line() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let rules = tmp.path().join("rules.toml");
    let bundled = crate::support::default_rules();
    std::fs::write(&rules, bundled).unwrap();
    let (studio, b) = open(&[
        "--listen",
        "127.0.0.1:0",
        "--data",
        data.to_str().unwrap(),
        "--rules",
        rules.to_str().unwrap(),
    ]);
    b.click("nav#tabs button[data-tab='rules']");
    b.wait_for("studio.rules && studio.rules.text", 10);
    // An edit not applied: Reload asks first, and keeping it keeps it.
    b.click("#rules-text");
    b.keys("# my edit\n");
    b.wait_for("studio.rules.text.includes('# my edit')", 10);
    b.click("#rules-reload");
    b.wait_for("!document.getElementById('rules-confirm').hidden", 10);
    b.click("#rules-keep");
    let kept = b.js(
        "return document.getElementById('rules-text').value",
        json!([]),
    );
    assert!(kept.as_str().unwrap().contains("# my edit"));
    // Reloaded anyway, Undo brings the edit back.
    b.click("#rules-reload");
    b.click("#rules-reload-anyway");
    b.wait_for(
        "!document.getElementById('rules-text').value.includes('# my edit')",
        10,
    );
    b.click("#undo");
    b.wait_for(
        "document.getElementById('rules-text').value.includes('# my edit')",
        10,
    );
    // An error far down is scrolled into view, its line marked.
    let lines = bundled.lines().count();
    let mut broken = bundled.to_string();
    for _ in lines..269 {
        broken.push_str("# padding\n");
    }
    broken.push_str("this line = is [not toml\n");
    let line = broken.lines().count();
    b.js(
        "studio.ws.send(JSON.stringify({op: 'rules-apply', text: arguments[0]}))",
        json!([broken]),
    );
    let error = b.wait_for("studio.rules.error && studio.rules.error.line", 20);
    assert_eq!(error, json!(line));
    let seen = b.js(
        "const t = document.getElementById('rules-text'); return [t.scrollTop, t.clientHeight, document.querySelector('#rules-gutter .bad').textContent]",
        json!([]),
    );
    let (top, height) = (seen[0].as_f64().unwrap(), seen[1].as_f64().unwrap());
    let at = (line - 1) as f64 * 16.0;
    assert!(
        top <= at && at < top + height,
        "line {line} at {at} px, shown {top}..{}",
        top + height
    );
    assert_eq!(seen[2], json!(line.to_string()));
    no_page_errors(&b);
    drop(studio);
}

#[test]
fn a_large_upload_loads_and_one_past_the_limit_says_so_beside_the_button() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let (studio, b) = open(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    // 15.5 MiB of valid adverb CSV: inside the limit once, not inside a JSON-escaped message.
    let write = |name: &str, bytes: usize| {
        let mut text = String::from("# rate_hz: 1000\nneck\n");
        let mut i = 0u64;
        while text.len() < bytes {
            text.push_str(&format!("{}\n", 60 + i % 60));
            i += 1;
        }
        let path = tmp.path().join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let big = write("big.csv", 31 << 19);
    b.type_into("#upload", big.to_str().unwrap());
    b.wait_for("studio.motion.name === 'big.csv' && studio.result", 120);
    let frames = b.js("return studio.motion.layout.source_frames", json!([]));
    assert!(frames.as_u64().unwrap() > 4_000_000, "{frames}");
    // A bad file then a good one: the error shows beside the button, then goes.
    let bad = tmp.path().join("bad.csv");
    std::fs::write(&bad, "neck\n90\noops\n").unwrap();
    b.type_into("#upload", bad.to_str().unwrap());
    b.wait_for("!document.getElementById('upload-error').hidden", 20);
    let over = write("over.csv", (16 << 20) + 1000);
    b.type_into("#upload", over.to_str().unwrap());
    let said = b.wait_for(
        "document.getElementById('upload-error').textContent.includes('upload limit') && document.getElementById('upload-error').textContent",
        20,
    );
    assert!(
        said.as_str()
            .unwrap()
            .starts_with("over.csv: 16.0 MiB is larger than the 16 MiB upload limit"),
        "{said}"
    );
    let small = write("small.csv", 100);
    b.type_into("#upload", small.to_str().unwrap());
    b.wait_for(
        "studio.motion.name === 'small.csv' && document.getElementById('upload-error').hidden",
        20,
    );
    // The limit is the server's too: a client that skips the page's check is refused from
    // its headers, before a byte of the body is read.
    let host = studio.host().to_string();
    let token = crate::studio_guard::token(&studio);
    let mut tcp = std::net::TcpStream::connect(&host).unwrap();
    tcp.set_read_timeout(Some(std::time::Duration::from_secs(20)))
        .unwrap();
    let head = format!(
        "POST /upload?name=x.csv&token={token} HTTP/1.1\r\nHost: {host}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        (16 << 20) + 1
    );
    std::io::Write::write_all(&mut tcp, head.as_bytes()).unwrap();
    let mut answer = String::new();
    let _ = std::io::Read::read_to_string(&mut tcp, &mut answer);
    assert!(answer.starts_with("HTTP/1.1 413"), "{answer}");
    assert!(answer.contains("upload limit"), "{answer}");
    no_page_errors(&b);
    drop(studio);
}

#[test]
fn each_motion_keeps_its_own_channel_picks_and_a_move_keeps_the_selection() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let (studio, b) = open(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    open_motion(&b, "wave-right-arm");
    b.js("studio.pick(['neck'])", json!([]));
    b.wait_for("studio.chain.picks.join() === 'neck'", 20);
    b.click("#motions option[value='greet']");
    b.wait_for(
        "studio.motion.name === 'greet' && studio.chain.picks.join() !== 'neck'",
        20,
    );
    let drawn = b.js(
        "return document.querySelectorAll('#plots .plot').length",
        json!([]),
    );
    assert_eq!(
        drawn.as_u64().unwrap() as usize,
        b.js("return studio.chain.picks.length", json!([]))
            .as_u64()
            .unwrap() as usize
    );
    b.click("#motions option[value='wave-right-arm']");
    b.wait_for(
        "studio.motion.name === 'wave-right-arm' && studio.chain.picks.join() === 'neck'",
        20,
    );
    // Select the first of two stages, move it down: it stays selected.
    add_stage(&b, "kb-interp");
    add_stage(&b, "resample");
    b.click("#stages .stage[data-stage='0'] .name");
    b.wait_for("studio.chain.selected === 0", 20);
    b.click("#stages .stage[data-stage='0'] [data-role='down']");
    b.wait_for("studio.chain.stages[1].effect === 'kb-interp'", 20);
    assert_eq!(b.js("return studio.chain.selected", json!([])), json!(1));
    no_page_errors(&b);
    drop(studio);
}

#[test]
fn what_is_drawn_is_what_apply_computes_and_the_figure_moves_with_the_pose() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let (studio, b) = open(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    open_motion(&b, "wave-right-arm");
    add_stage(&b, "posture");
    b.js(
        "studio.ws.send(JSON.stringify({op: 'set', stage: 0, param: 'posture', value: 'tired'}))",
        json!([]),
    );
    b.wait_for(
        "studio.chain.stages[0].params.posture === 'tired' && studio.result",
        20,
    );
    b.js("studio.pick(['right_elbow'])", json!([]));
    b.wait_for("studio.chain.picks.join() === 'right_elbow' && studio.result.layout.channels.join() === 'right_elbow'", 20);
    // The same chain through `adverb apply`: the numbers the plot must show.
    b.click("#save-chain");
    let saved = b.wait_for("studio.downloads.at(-1) && studio.downloads.at(-1).name === 'chain.toml' && studio.downloads.at(-1).text", 20);
    let chain = tmp.path().join("chain.toml");
    std::fs::write(&chain, saved.as_str().unwrap()).unwrap();
    let out = tmp.path().join("out.csv");
    let wave = crate::support::repo().join("motions/wave-right-arm.csv");
    let o = crate::support::adverb(&[
        "apply",
        wave.to_str().unwrap(),
        "--chain",
        chain.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cli =
        adverb_motion::formats::csv::parse(&std::fs::read_to_string(&out).unwrap(), &out).unwrap();
    let elbow = &cli.channel("right_elbow").unwrap().samples;
    let times = cli.start_times();
    // The result's line as drawn: each column's blue pixels on the plot's front canvas.
    let drawn = b.js(
        "const p = document.querySelector('#plots .plot'); const c = p.querySelector('canvas.front'); \
         const g = c.getContext('2d'); const d = g.getImageData(0, 0, c.width, c.height).data; \
         const blue = []; for (let x = 0; x < c.width; x++) { const ys = []; \
           for (let y = 0; y < c.height; y++) { const i = (y * c.width + x) * 4; \
             if (d[i + 3] > 60 && d[i + 2] > 120 && d[i] < 120) ys.push(y); } blue.push(ys); } \
         return {blue, dpr: window.devicePixelRatio || 1, width: c.width, height: c.height, \
                 lo: Number(p.dataset.lo), hi: Number(p.dataset.hi), duration: Number(p.dataset.duration), channel: p.dataset.channel};",
        json!([]),
    );
    assert_eq!(drawn["channel"], json!("right_elbow"));
    let dpr = drawn["dpr"].as_f64().unwrap();
    let w = drawn["width"].as_f64().unwrap() / dpr;
    let h = drawn["height"].as_f64().unwrap() / dpr;
    let (lo, hi, duration) = (
        drawn["lo"].as_f64().unwrap(),
        drawn["hi"].as_f64().unwrap(),
        drawn["duration"].as_f64().unwrap(),
    );
    let blue: Vec<Vec<f64>> = serde_json::from_value(drawn["blue"].clone()).unwrap();
    // The plot's axes (docs/studio.md): x from 40 px to the width less 6, y from 10 px above
    // the bottom margin of 14 to the top; a value v is at H − 14 − (v − lo)/(hi − lo)·(H − 24).
    let mut checked = 0;
    for (k, (&t, &v)) in times.iter().zip(elbow).enumerate() {
        let x = ((40.0 + t / duration * (w - 46.0)) * dpr).round() as usize;
        let y = (h - 14.0 - (f64::from(v) - lo) / (hi - lo) * (h - 24.0)) * dpr;
        // A hairline on a whole pixel's edge is shared by the columns either side of it.
        let columns = &blue[x.saturating_sub(1)..(x + 2).min(blue.len())];
        let near = columns
            .iter()
            .flatten()
            .any(|&py| (py - y).abs() <= 2.0 * dpr);
        assert!(
            near,
            "frame {k}: apply's {v} at y {y:.1} px, the plot's blue at {columns:?}"
        );
        checked += 1;
    }
    assert!(checked >= 5, "{checked} frames checked");

    // The figure's pixels change with the pose.
    let figure = "const c = document.getElementById('figure'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; \
                  let h = 0; for (let i = 0; i < d.length; i += 97) h = (h * 31 + d[i]) >>> 0; return h;";
    let before = b.js(figure, json!([]));
    let poses = b
        .js("return studio.poses || 0", json!([]))
        .as_u64()
        .unwrap();
    b.js(DRAG, json!(["#scrub", "1.5"]));
    b.wait_for(&format!("(studio.poses || 0) > {poses}"), 20);
    b.wait_for(&format!("(() => {{ {figure} }})() !== {before}"), 20);
    no_page_errors(&b);
    drop(studio);
}
