//! The studio never loses work, in a real browser (headless Chromium, `tests/browser.rs`): undo
//! and redo, a restart that keeps the session and its history, edits refused visibly while the
//! studio is down, two tabs editing at once, numbers that are numbers, a keyboard that reaches
//! every named control, and a page that fits from 1024 × 768 to 1920 × 1080.

use std::net::TcpListener;

use serde_json::{Value as Json, json};

use crate::browser::Browser;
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

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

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
    b.click("#motions option[value='wave-right-arm']");
    b.wait_for(
        "studio.motion && studio.motion.name === 'wave-right-arm'",
        20,
    );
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
    let studio = start(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    let b = Browser::start();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0", 60);
    b.click("#motions option[value='wave-right-arm']");
    b.wait_for("studio.motion.name === 'wave-right-arm'", 20);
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
    // And the other tab has it too.
    b.switch_to(&other);
    b.wait_for("studio.chain.stages[0].params.tension === 0.45", 20);
    no_page_errors(&b);
}

#[test]
fn numbers_are_numbers_and_the_keyboard_reaches_every_named_control() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let studio = start(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    let b = Browser::start();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0", 60);
    b.click("#motions option[value='wave-right-arm']");
    b.wait_for("studio.motion.name === 'wave-right-arm'", 20);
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
    for _ in 0..120 {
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
    let studio = start(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    let b = Browser::start();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0", 60);
    for (w, h) in [(1024, 768), (1280, 800), (1920, 1080)] {
        b.resize(w, h);
        b.wait_for(&format!("window.innerWidth <= {w}"), 10);
        let fit = b.js(
            "const d = document.documentElement; const fig = document.getElementById('figure').getBoundingClientRect(); \
             return {sideways: d.scrollWidth - d.clientWidth, figure_right: fig.right, width: d.clientWidth, \
                     tabs: document.getElementById('tabs').getBoundingClientRect().top, height: window.innerHeight, \
                     chain: document.getElementById('left').getBoundingClientRect().width}",
            json!([]),
        );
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
