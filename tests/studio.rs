//! `adverb studio` in a real browser (headless Chromium over WebDriver, `tests/browser.rs`):
//! everything a user does on the page, checked against the CLI and the simulator's log. Its
//! guard and its limits, attacked without a browser, are in `studio_guard.rs`.

use std::path::Path;

use serde_json::json;

use crate::browser::{Browser, Studio};
use crate::support::{adverb, default_rules, fixtures, repo, shared_cache, sim_log_rows};
use adverb_motion::formats::csv;
use adverb_motion::robot::RobotProfile;

/// Sets a control's value and fires `input`, as a slider being dragged does.
const DRAG: &str = "const [css, v] = arguments; const e = document.querySelector(css); \
    e.value = v; e.dispatchEvent(new Event('input')); return e.value;";
/// Picks a select's option and fires `change`.
const PICK: &str = "const [css, v] = arguments; const e = document.querySelector(css); \
    e.value = v; e.dispatchEvent(new Event('change')); return e.value;";

fn stages(b: &Browser) -> usize {
    b.js("return studio.chain.stages.length", json!([]))
        .as_u64()
        .unwrap() as usize
}

fn add_stage(b: &Browser, effect: &str) {
    let n = stages(b);
    b.js(PICK, json!(["#add-effect", effect]));
    b.click("#add-stage");
    b.wait_for(&format!("studio.chain.stages.length === {}", n + 1), 20);
}

/// Waits for a result newer than the one on the page now.
fn next_result(b: &Browser, after: u64) {
    b.wait_for(&format!("studio.result && studio.result.seq > {after}"), 30);
}

/// The page raised no uncaught exception (the page keeps them in `studio.pageErrors`).
fn no_page_errors(b: &Browser) {
    let errors = b.js("return studio.pageErrors", json!([]));
    assert_eq!(errors, json!([]), "the page threw");
}

fn result_seq(b: &Browser) -> u64 {
    b.js("return studio.result ? studio.result.seq : 0", json!([]))
        .as_u64()
        .unwrap()
}

#[test]
fn the_studio_in_a_real_browser() {
    let tmp = tempfile::tempdir().unwrap();
    let rules = tmp.path().join("rules.toml");
    std::fs::write(&rules, default_rules()).unwrap();
    // Golden cases: one that passes, and a copy of it whose expected numbers are wrong.
    let golden = tmp.path().join("golden");
    for (name, break_it) in [("good", false), ("broken", true)] {
        let dir = golden.join(name);
        std::fs::create_dir_all(&dir).unwrap();
        let from = repo().join("tests/golden/resample/hand-slow-down");
        for f in std::fs::read_dir(&from).unwrap().flatten() {
            std::fs::copy(f.path(), dir.join(f.file_name())).unwrap();
        }
        if break_it {
            let expected = std::fs::read_to_string(dir.join("expected.csv")).unwrap();
            let mut lines: Vec<String> = expected.lines().map(String::from).collect();
            let last = lines.len() - 1;
            let mut cells: Vec<String> = lines[last].split(',').map(String::from).collect();
            cells[0] = format!("{}", cells[0].parse::<f64>().unwrap() + 5.0);
            lines[last] = cells.join(",");
            std::fs::write(dir.join("expected.csv"), lines.join("\n") + "\n").unwrap();
        }
    }
    let sim_log = tmp.path().join("sim-log.csv");
    let data = tmp.path().join("data");
    let studio = Studio::start(
        &repo(),
        shared_cache(),
        &["--specs", "tests/fixtures/specs"],
        &[
            "--data",
            data.to_str().unwrap(),
            "--rules",
            rules.to_str().unwrap(),
            "--golden",
            golden.to_str().unwrap(),
            "--sim-log",
            sim_log.to_str().unwrap(),
        ],
    );
    let b = Browser::start();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0 && studio.me != null", 60);

    // Pick a motion.
    b.click("#motions option[value='wave-right-arm']");
    b.wait_for(
        "studio.motion && studio.motion.name === 'wave-right-arm'",
        20,
    );

    // Build a chain; move a slider; the plot redraws with what `adverb apply` gives.
    add_stage(&b, "kb-interp");
    add_stage(&b, "resample");
    let before = b.wait_for(
        "studio.chain.stages.length === 2 && studio.plotData('right_elbow')",
        20,
    );
    let seq = result_seq(&b);
    let set = b.js(
        DRAG,
        json!([
            "#stages .stage[data-stage='1'] .param[data-param='rate'] input[type=range]",
            "1.7"
        ]),
    );
    assert_eq!(set, json!("1.7"));
    next_result(&b, seq);
    b.wait_for(
        "studio.latencies.length > 0 && studio.chain.stages[1].params.rate === 1.7",
        20,
    );
    let after = b.js("return studio.plotData('right_elbow')", json!([]));
    assert_ne!(before["y"], after["y"], "the plot did not change");

    b.click("#save-chain");
    let chain = b.wait_for(
        "studio.downloads.length > 0 && studio.downloads.at(-1).text",
        20,
    );
    let chain_file = tmp.path().join("chain.toml");
    std::fs::write(&chain_file, chain.as_str().unwrap()).unwrap();
    let out = tmp.path().join("applied.csv");
    let applied = adverb(&[
        "apply",
        "motions/wave-right-arm.csv",
        "--chain",
        chain_file.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        applied.status.success(),
        "{}",
        String::from_utf8_lossy(&applied.stderr)
    );
    let cli = csv::parse(&std::fs::read_to_string(&out).unwrap(), &out).unwrap();
    // Every channel on the plots (a tab is sent only the channels it plots).
    let seq = result_seq(&b);
    b.js("studio.pick(studio.motion.names.slice())", json!([]));
    next_result(&b, seq);
    for channel in &cli.channels {
        let page = b.js(
            "return studio.plotData(arguments[0])",
            json!([channel.name]),
        );
        let y: Vec<f64> = serde_json::from_value(page["y"].clone()).unwrap();
        assert_eq!(y.len(), channel.samples.len(), "{}", channel.name);
        for (p, c) in y.iter().zip(&channel.samples) {
            assert!(
                (p - f64::from(*c)).abs() < 1e-4,
                "{}: page {p}, apply {c}",
                channel.name
            );
        }
    }
    let t: Vec<f64> = serde_json::from_value(after["t"].clone()).unwrap();
    let starts = cli.start_times();
    assert!((t[t.len() - 1] - starts[starts.len() - 1]).abs() < 1e-4);

    // The multires stage shows its input's bands.
    add_stage(&b, "multires");
    let bands = b.wait_for(
        "studio.bands && studio.bands.stage === 2 && studio.bands.bands",
        20,
    );
    let frames = b
        .js("return studio.result.frames", json!([]))
        .as_u64()
        .unwrap();
    assert_eq!(
        bands.as_u64().unwrap(),
        (frames as f64).log2().floor() as u64
    );
    // Scrub to where the arm is up: the figure is posed there (the server's kinematics).
    let poses = b
        .js("return studio.poses || 0", json!([]))
        .as_u64()
        .unwrap();
    b.js(DRAG, json!(["#scrub", "2.2"]));
    b.wait_for(
        &format!("(studio.poses || 0) > {poses} && studio.t === 2.2"),
        20,
    );
    std::fs::create_dir_all(repo().join("docs")).unwrap();
    no_page_errors(&b);
    b.screenshot("studio.png");

    // A stage that traps shows its error; the rest of the chain still runs.
    let clean = b.js("return studio.result.frames", json!([]));
    add_stage(&b, "hostile");
    let seq = result_seq(&b);
    b.js(
        PICK,
        json!([
            "#stages .stage[data-stage='3'] .param[data-param='mode'] select",
            "trap"
        ]),
    );
    next_result(&b, seq);
    let error = b.wait_for(
        "document.querySelector(\"#stages .stage[data-stage='3'] .stage-error\").textContent",
        20,
    );
    assert!(
        error.as_str().unwrap().contains("traps on purpose"),
        "{error}"
    );
    assert_eq!(b.js("return studio.result.frames", json!([])), clean);
    b.click("#stages .stage[data-stage='3'] button.remove");
    b.wait_for(
        "studio.chain.stages.length === 3 && studio.result.errors.length === 0",
        20,
    );

    // Export in adverb CSV: the same numbers as the page shows.
    b.click("#export button[data-format='csv']");
    let export = b.wait_for("studio.downloads.length > 1 && studio.downloads.at(-1)", 20);
    assert!(export["name"].as_str().unwrap().ends_with(".csv"));
    let exported = csv::parse(export["text"].as_str().unwrap(), Path::new("export.csv")).unwrap();
    let plotted = b.js("return studio.plotData('neck').y.length", json!([]));
    assert_eq!(json!(exported.frames()), plotted);

    // Play on the simulator: every frame arrives in its log.
    b.click("#play-robot");
    let played = b.wait_for(
        "studio.lastPlay && studio.lastPlay.studio && studio.lastPlay.state === 'done' && studio.lastPlay",
        120,
    );
    assert_eq!(played["sent"], played["frames"], "{played}");
    assert_eq!(json!(exported.frames()), played["frames"]);
    let rows = sim_log_rows(&sim_log);
    assert!(rows.len() >= exported.frames(), "{} rows", rows.len());
    let robot = RobotProfile::khr1();
    let elbow = robot.joint("right_elbow").unwrap();
    let last = exported
        .channel("right_elbow")
        .unwrap()
        .samples
        .last()
        .copied()
        .unwrap();
    let logged = rows.last().unwrap()[3 + elbow.slot];
    let want = last.clamp(elbow.min, elbow.max).round();
    assert_eq!(logged, f64::from(want), "the last frame the simulator took");

    // Several tabs see one session.
    let first_tab = b.new_tab();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0 && studio.chain.stages.length === 3", 30);
    assert_eq!(
        b.js("return studio.motion.name", json!([])),
        json!("wave-right-arm")
    );
    add_stage(&b, "displace");
    no_page_errors(&b);
    b.close_tab();
    b.switch_to(&first_tab);
    b.wait_for(
        "studio.chain.stages.length === 4 && studio.chain.stages[3].effect === 'displace'",
        20,
    );

    // Talk: the state updates, the wheel shows the emotion. The conversation's motion and chain
    // wait beside the user's work, never over it; opened, one undo brings the work back.
    b.type_into("#chat-input", "you are stupid");
    b.click("#chat-form button");
    b.wait_for("studio.mood && studio.mood.emotion === 'anger'", 30);
    b.wait_for(
        "document.querySelector(\"#wheel path[data-current='anger']\")",
        10,
    );
    b.wait_for("document.querySelector('#chat-log .open-chat')", 20);
    assert_eq!(
        b.js(
            "return [studio.motion.name, studio.chain.stages.length]",
            json!([])
        ),
        json!(["wave-right-arm", 4]),
        "talking left the editor's work alone"
    );
    b.click("#chat-log .open-chat");
    b.wait_for("studio.motion.name.startsWith('chat ')", 20);
    assert!(stages(&b) >= 2, "the conversation's chain is in the editor");
    b.click("#undo");
    b.wait_for(
        "studio.motion.name === 'wave-right-arm' && studio.chain.stages.length === 4",
        20,
    );
    let reply = b.wait_for("document.querySelector('#chat-log .bot') && document.querySelector('#chat-log .bot').textContent", 10);
    assert!(reply.as_str().unwrap().starts_with("robot: "), "{reply}");
    // Twice more: the mood chart has the turns, one point each.
    for turn in 2..=3 {
        b.type_into("#chat-input", "you are stupid");
        b.click("#chat-form button");
        b.wait_for(&format!("studio.mood.turns.length === {turn}"), 30);
    }
    b.js(
        "document.getElementById('tab-chat').scrollIntoView({block: 'end'})",
        json!([]),
    );
    no_page_errors(&b);
    b.screenshot("studio-chat.png");

    // Uploads: a real Kondo script; a malformed CSV shows its line and changes nothing.
    let kondo = fixtures().join("kondo/walkforwards.scr");
    b.type_into("#upload", kondo.to_str().unwrap());
    b.wait_for(
        "studio.motion.name === 'walkforwards.scr' && studio.motion.keyframes",
        30,
    );
    let bad = tmp.path().join("bad.csv");
    std::fs::write(&bad, "# rate_hz: 20\nneck,right_elbow\n90,90\n91,oops\n").unwrap();
    b.type_into("#upload", bad.to_str().unwrap());
    let shown = b.wait_for("!document.getElementById('upload-error').hidden && document.getElementById('upload-error').textContent", 20);
    // The reader's own words, once: the file and line, then what is wrong.
    assert_eq!(
        shown,
        json!("bad.csv:4: expected a finite number for channel `right_elbow`, found `oops`")
    );
    assert_eq!(
        b.js("return studio.motion.name", json!([])),
        json!("walkforwards.scr")
    );
    let bvh = fixtures().join("bvh/bvhtools_test3_first120.bvh");
    b.type_into("#upload", bvh.to_str().unwrap());
    b.wait_for(
        "studio.motion.name === 'bvhtools_test3_first120.bvh' && studio.motion.bvh",
        30,
    );
    b.click("#export button[data-format='bvh']");
    let export = b.wait_for(
        "studio.downloads.at(-1).name.endsWith('.bvh') && studio.downloads.at(-1).text",
        20,
    );
    assert!(export.as_str().unwrap().starts_with("HIERARCHY"));

    // The rules: an error at its line, the rules in use kept; a good edit is saved.
    b.click("nav#tabs button[data-tab='rules']");
    let text = b.wait_for("studio.rules && studio.rules.text", 10);
    let broken = text
        .as_str()
        .unwrap()
        .replacen("step = 0.25", "step = \"big\"", 1);
    assert_ne!(
        broken,
        text.as_str().unwrap(),
        "the default rules have `step = 0.25`"
    );
    let line = broken
        .lines()
        .position(|l| l.contains("step = \"big\""))
        .unwrap()
        + 1;
    b.js(
        "document.getElementById('rules-text').value = arguments[0]",
        json!([broken]),
    );
    b.click("#rules-apply");
    b.wait_for("studio.rules.error", 20);
    let marked = b.js(
        "return document.querySelector('#rules-gutter .bad').textContent",
        json!([]),
    );
    assert_eq!(marked, json!(line.to_string()));
    assert_eq!(
        std::fs::read_to_string(&rules).unwrap(),
        default_rules(),
        "a bad edit is not saved"
    );
    let fixed = text
        .as_str()
        .unwrap()
        .replacen("step = 0.25", "step = 0.2", 1);
    b.js(
        "document.getElementById('rules-text').value = arguments[0]",
        json!([fixed]),
    );
    b.click("#rules-apply");
    b.wait_for(
        "studio.rules.saved && studio.rules.saved.includes('saved to')",
        20,
    );
    assert_eq!(std::fs::read_to_string(&rules).unwrap(), fixed);

    // Golden cases: both run, the broken one shows expected against actual.
    b.click("nav#tabs button[data-tab='golden']");
    b.click("#golden-run-all");
    b.wait_for("studio.golden.size === 2", 30);
    let broken = b.js("return studio.golden.get('broken')", json!([]));
    assert_eq!(broken["passed"], json!(false));
    assert!(
        broken["channels"].as_array().is_some_and(|c| !c.is_empty()),
        "{broken}"
    );
    assert_eq!(
        b.js("return studio.golden.get('good').passed", json!([])),
        json!(true)
    );
    b.wait_for(
        "document.querySelectorAll('#golden-detail canvas').length > 0",
        10,
    );

    // A long motion, then the last tab goes: the robot stops where it is and holds its pose.
    b.click("nav#tabs button[data-tab='chat']");
    b.click("#motions option[value='dance']");
    b.wait_for("studio.motion.name === 'dance'", 20);
    let seq = result_seq(&b);
    b.js(
        DRAG,
        json!([
            "#stages .stage[data-stage='0'] .param[data-param='steps'] input[type=range]",
            "12"
        ]),
    );
    next_result(&b, seq);
    no_page_errors(&b);
    let rows_before = sim_log_rows(&sim_log).len();
    b.click("#play-robot");
    b.wait_for("studio.lastPlay && studio.lastPlay.studio && studio.lastPlay.state === 'playing' && studio.lastPlay.sent > 5", 30);
    let frames = b
        .js("return studio.lastPlay.frames", json!([]))
        .as_u64()
        .unwrap() as usize;
    b.goto("about:blank");
    // The robot stops: the log stops growing (polled; half a second without a row is many
    // frames of this motion), then stays as it is.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let mut stopped = sim_log_rows(&sim_log).len();
    loop {
        std::thread::sleep(std::time::Duration::from_millis(500));
        let now = sim_log_rows(&sim_log).len();
        if now == stopped {
            break;
        }
        stopped = now;
        assert!(
            std::time::Instant::now() < deadline,
            "the robot never stopped"
        );
    }
    std::thread::sleep(std::time::Duration::from_millis(800));
    assert_eq!(
        sim_log_rows(&sim_log).len(),
        stopped,
        "the robot kept moving with no page open"
    );
    assert!(
        stopped - rows_before < frames,
        "it stopped before the end ({frames} frames)"
    );
    drop(b);
    drop(studio);
}

/// The studio on the Poppy Humanoid: its own motions listed and plotted in its joints, its
/// figure drawn from its URDF whole inside the 3D view, and Play streaming to its simulated
/// Dynamixel buses.
#[test]
fn the_studio_on_the_poppy() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let studio = Studio::start(
        &repo(),
        shared_cache(),
        &[],
        &[
            "--robot",
            "poppy-humanoid",
            "--data",
            data.to_str().unwrap(),
        ],
    );
    let b = Browser::start();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0 && studio.me != null", 60);
    b.click("#motions option[value='greet']");
    b.wait_for(
        "studio.motion && studio.motion.name === 'greet' && studio.motion.names.includes('l_shoulder_x')",
        20,
    );
    let plotted = b.wait_for("studio.plotData('l_shoulder_x')", 20);
    let y: Vec<f64> = serde_json::from_value(plotted["y"].clone()).unwrap();
    // The Poppy's greet raises the left arm from its home (85°) by 150° to the side.
    assert!(y.first().is_some_and(|v| (v - 85.0).abs() < 1e-3), "{y:?}");
    assert!(y.iter().any(|v| (v + 65.0).abs() < 1.0), "{y:?}");
    // The figure: the result's blue, all of it inside the view and most of its height.
    let blue = "const c = document.getElementById('figure'); const g = c.getContext('2d'); \
        const d = g.getImageData(0, 0, c.width, c.height).data; let top = c.height, bottom = -1, n = 0; \
        for (let y = 0; y < c.height; y++) for (let x = 0; x < c.width; x++) { const i = (y * c.width + x) * 4; \
        if (d[i + 2] > 100 && d[i] < 60 && d[i + 2] > d[i + 1] + 40) { n++; top = Math.min(top, y); bottom = Math.max(bottom, y); } } \
        return [n, top, bottom, c.height];";
    let drawn = b.wait_for(
        &format!("(() => {{ const r = (() => {{ {blue} }})(); return r[0] > 200 && r; }})()"),
        20,
    );
    let [n, top, bottom, height]: [f64; 4] = serde_json::from_value(drawn.clone()).unwrap();
    assert!(n > 200.0, "{drawn}");
    assert!(
        top > 2.0 && bottom < height - 3.0,
        "the figure is clipped: {drawn}"
    );
    assert!(
        bottom - top > 0.3 * height,
        "the figure is too small: {drawn}"
    );
    // Balance under the figure: the support polygon's light green on the floor and the
    // centre of mass's green dot (the greet keeps it 4 cm inside), and the worst margins in
    // words.
    let floor = "const c = document.getElementById('figure'); const g = c.getContext('2d'); \
        const d = g.getImageData(0, 0, c.width, c.height).data; let fill = 0, dot = 0; \
        for (let i = 0; i < d.length; i += 4) { const [r, gr, bl] = [d[i], d[i + 1], d[i + 2]]; \
        if (gr > r + 12 && gr > bl + 8 && r > 180) fill++; if (gr > 140 && r < 80 && bl < 80) dot++; } \
        return [fill, dot];";
    let drawn = b.wait_for(
        &format!("(() => {{ const r = (() => {{ {floor} }})(); return r[0] > 150 && r[1] > 20 && r; }})()"),
        20,
    );
    let summary = b.wait_for("studio.result && studio.result.balance.summary", 10);
    assert!(
        summary
            .as_str()
            .unwrap()
            .starts_with("worst margins: static COM"),
        "{summary} {drawn}"
    );
    assert_eq!(
        b.js("return studio.result.balance.below.length", json!([])),
        0
    );
    // The dance sways its zero-moment point past the soles' outer edges: those frames are
    // marked in purple along the bottom of the plots, and the words say it tips over.
    b.click("#motions option[value='dance']");
    let below = b.wait_for(
        "studio.result && studio.motion.name === 'dance' && studio.result.balance.below.length > 0 && studio.result.balance",
        20,
    );
    assert!(
        below["summary"]
            .as_str()
            .unwrap()
            .starts_with("balance: tips over"),
        "{below}"
    );
    let purple = "let n = 0; for (const c of document.querySelectorAll('#plots canvas')) { \
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; \
        for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - 142) < 8 && Math.abs(d[i + 1] - 68) < 8 && Math.abs(d[i + 2] - 173) < 8) n++; } \
        return n;";
    let marks = b.wait_for(
        &format!("(() => {{ const n = (() => {{ {purple} }})(); return n > 10 && n; }})()"),
        20,
    );
    assert!(marks.as_f64().unwrap() > 10.0, "{marks}");
    let shot = b.screenshot("studio-poppy-balance.png");
    eprintln!("screenshot: {}", shot.display());
    // Play on the robot: every frame sent to the buses.
    b.click("#play-robot");
    let played = b.wait_for(
        "studio.lastPlay && studio.lastPlay.studio && studio.lastPlay.state === 'done' && studio.lastPlay",
        120,
    );
    assert_eq!(played["sent"], played["frames"], "{played}");
    no_page_errors(&b);
    drop(studio);
}
