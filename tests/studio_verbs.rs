//! Editing verbs in the studio, in a real browser (headless Chromium, `tests/browser.rs`): a key
//! dragged in a plot with the mouse and saved as a verb, the wave mirrored against a table
//! worked by hand for the KHR-1's map, the pose editor setting a key, a pose captured from a
//! simulator that `adverb play` moved, a preset saved, the studio restarted and the preset
//! loaded, the A/B overlay found in the plot's pixels, the timeline zoomed, and the cursor
//! following the frames sent to the robot.

use serde_json::{Value as Json, json};

use crate::browser::Browser;
use crate::studio_guard::start;

/// Where a plot's key `k` of `channel` is drawn, and the plot's scale: the page's own
/// mapping from the plot's `data-` attributes (x = 40 + (t − t0)/(t1 − t0)·(W − 46), y = 96 −
/// 14 − (v − lo)/(hi − lo)·72), in viewport pixels.
const KEY_AT: &str = r#"
const [channel, k] = arguments;
const plot = [...document.querySelectorAll('#plots .plot')].find((p) => p.dataset.channel === channel);
plot.scrollIntoView({ block: 'center' });
const r = plot.getBoundingClientRect(), d = plot.dataset;
return { left: r.left, top: r.top, width: r.width, lo: +d.lo, hi: +d.hi, t0: +d.t0, t1: +d.t1,
  t: studio.motion.times[k], v: studio.motion.channels.get(channel)[k] };
"#;

struct Scale {
    left: f64,
    top: f64,
    width: f64,
    lo: f64,
    hi: f64,
    t0: f64,
    t1: f64,
}

impl Scale {
    fn of(j: &Json) -> Scale {
        let f = |k: &str| j[k].as_f64().unwrap();
        Scale {
            left: f("left"),
            top: f("top"),
            width: f("width"),
            lo: f("lo"),
            hi: f("hi"),
            t0: f("t0"),
            t1: f("t1"),
        }
    }
    fn x(&self, t: f64) -> f64 {
        self.left + 40.0 + (t - self.t0) / (self.t1 - self.t0) * (self.width - 46.0)
    }
    fn y(&self, v: f64) -> f64 {
        self.top + 96.0 - 14.0 - (v - self.lo) / (self.hi - self.lo) * 72.0
    }
}

fn open(b: &Browser, name: &str) {
    b.js(
        "studio.ws.send(JSON.stringify({op: 'open', name: arguments[0]}))",
        json!([name]),
    );
    b.wait_for(
        &format!("studio.motion && studio.motion.name === {}", json!(name)),
        30,
    );
}

fn channel(b: &Browser, name: &str) -> Vec<f64> {
    let v = b.js(
        "const c = studio.motion.channels.get(arguments[0]); return c ? Array.from(c) : null;",
        json!([name]),
    );
    serde_json::from_value(v).unwrap_or_default()
}

fn no_page_errors(b: &Browser) {
    let errors = b.js("return studio.pageErrors", json!([]));
    assert_eq!(errors, json!([]), "the page threw");
}

/// The rows of an adverb CSV (comments left out): the header, then each frame's fields.
fn csv_rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn verbs_are_edited_mirrored_saved_and_compared_in_a_real_browser() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let d = data.to_str().unwrap();
    let studio = start(&["--listen", "127.0.0.1:0", "--data", d]);
    let b = Browser::start();
    b.resize(1600, 1100);
    b.goto(&studio.url);
    b.wait_for("studio.results > 0", 60);
    open(&b, "wave-right-arm");
    b.js("studio.pick(['right_elbow', 'left_elbow'])", json!([]));
    b.wait_for("studio.picked.includes('right_elbow')", 20);

    // Mirror the wave: the KHR-1 maps each pair as left = 180 − right, the neck onto itself
    // as 180 − x, and the arm that did not move takes the other side's home (the left arm's
    // 5, 0, 90 become 175, 180, 90). The table is the wave's file, mapped by hand.
    b.click("#mirror-all");
    b.wait_for("studio.motion.channels.has('left_elbow')", 20);
    let table: [(&str, [f64; 11]); 7] = [
        (
            "left_shoulder_rotation",
            [5., 10., 15., 15., 15., 15., 15., 15., 15., 10., 5.],
        ),
        (
            "left_shoulder_flexion",
            [0., 60., 110., 110., 110., 110., 110., 110., 110., 60., 0.],
        ),
        (
            "left_elbow",
            [90., 90., 120., 160., 120., 160., 120., 160., 120., 90., 90.],
        ),
        (
            "neck",
            [90., 90., 100., 100., 100., 100., 100., 100., 95., 90., 90.],
        ),
        ("right_shoulder_rotation", [175.; 11]),
        ("right_shoulder_flexion", [180.; 11]),
        ("right_elbow", [90.; 11]),
    ];
    for (name, want) in &table {
        assert_eq!(channel(&b, name), want, "{name} mirrored");
    }
    // Mirroring again gives the wave back; each mirror is one step of the history.
    let undo = b.js("return studio.history.undo.length", json!([]));
    b.click("#mirror-all");
    b.wait_for("studio.motion.channels.get('right_elbow')[3] === 20", 20);
    assert_eq!(
        b.js("return studio.history.undo.length", json!([])),
        json!(undo.as_u64().unwrap() + 1)
    );
    b.js("studio.ws.send(JSON.stringify({op: 'revert'}))", json!([]));
    b.wait_for("!studio.motion.channels.has('left_elbow')", 20);

    // Drag key 3 (index 2: the elbow at 60°, 0.5 s) with the mouse to about 40° at 0.6 s.
    let s = Scale::of(&b.js(KEY_AT, json!(["right_elbow", 2])));
    assert_eq!(
        b.js(KEY_AT, json!(["right_elbow", 2]))["v"].as_f64(),
        Some(60.0)
    );
    let from = (s.x(0.5), s.y(60.0));
    let to = (s.x(0.6), s.y(40.0));
    let path: Vec<(f64, f64)> = (0..=10)
        .map(|i| {
            let w = f64::from(i) / 10.0;
            (from.0 + (to.0 - from.0) * w, from.1 + (to.1 - from.1) * w)
        })
        .collect();
    let undo = b
        .js("return studio.history.undo.length", json!([]))
        .as_u64()
        .unwrap();
    b.drag(&path, 30, None);
    b.wait_for(
        "studio.motion.edited && Math.abs(studio.motion.times[2] - 0.6) < 0.02 && \
         studio.motion.channels.get('right_elbow')[2] < 45",
        20,
    );
    // One drag, one step; the value a whole degree (the RCB-1 takes whole degrees).
    b.wait_for(&format!("studio.history.undo.length === {}", undo + 1), 20);
    let value = channel(&b, "right_elbow")[2];
    let t = b
        .js("return studio.motion.times[2]", json!([]))
        .as_f64()
        .unwrap();
    assert_eq!(value, value.round(), "{value}");
    assert!((value - 40.0).abs() <= 1.5, "{value}");
    assert!((t - 0.6).abs() <= 0.01, "{t}");
    // The key after it stayed where it was.
    let t3 = b
        .js("return studio.motion.times[3]", json!([]))
        .as_f64()
        .unwrap();
    assert!((t3 - 0.75).abs() < 1e-4, "{t3}");

    // Save the verb; the file has the new value at the new time.
    b.type_into("#verb-name", "wave-edited");
    b.click("#verb-save");
    b.wait_for("studio.done.some((m) => m.includes('wave-edited'))", 20);
    let saved = std::fs::read_to_string(data.join("motions/wave-edited.csv")).unwrap();
    let rows = csv_rows(&saved);
    let col = |name: &str| rows[0].iter().position(|h| h == name).unwrap();
    assert_eq!(
        rows[3][col("right_elbow")].parse::<f64>().unwrap(),
        value,
        "{saved}"
    );
    let dur = col("duration_s");
    let begins: f64 = (1..3).map(|r| rows[r][dur].parse::<f64>().unwrap()).sum();
    assert!(
        (begins - t).abs() < 1e-4,
        "key 3 starts at {begins}, not {t}: {saved}"
    );
    // The motion list has it, by the name the rules use.
    b.wait_for(
        "[...document.querySelectorAll('#motions option')].some((o) => o.value === 'wave-edited')",
        20,
    );

    // A key dragged past the top of its plot: the plot keeps the scale it had under the
    // pointer until let go, so the key takes the value the pointer points at on that scale (a
    // scale that grew with the key would read the same place as ever larger values), then
    // the scale fits the key again.
    let at = b.js(KEY_AT, json!(["right_elbow", 3]));
    let s = Scale::of(&at);
    let max = b
        .js(
            "return studio.joints.find((j) => j.name === 'right_elbow').max",
            json!([]),
        )
        .as_f64()
        .unwrap();
    let target = (s.hi + 12.0).min(max - 2.0);
    assert!(
        target > s.hi + 5.0,
        "{target} is not above the plot's {}",
        s.hi
    );
    let (x, y0, y1) = (
        s.x(at["t"].as_f64().unwrap()),
        s.y(at["v"].as_f64().unwrap()),
        s.y(target),
    );
    let path: Vec<(f64, f64)> = (0..=12)
        .map(|i| (x, y0 + (y1 - y0) * f64::from(i) / 12.0))
        .collect();
    b.drag(&path, 30, Some('\u{E00A}'));
    b.wait_for(
        &format!(
            "studio.pending.size === 0 && studio.motion.channels.get('right_elbow')[3] > {}",
            s.hi
        ),
        20,
    );
    let value = channel(&b, "right_elbow")[3];
    assert!(
        (value - target).abs() <= 2.0,
        "dragged to {target}, the key took {value}"
    );
    let hi = b
        .js(
            "return +[...document.querySelectorAll('#plots .plot')].find((p) => p.dataset.channel === 'right_elbow').dataset.hi",
            json!([]),
        )
        .as_f64()
        .unwrap();
    assert!(
        hi >= value,
        "the plot's scale ({hi}) fits the key ({value}) again"
    );

    // The pose editor: between two keys, a servo set and "Set key" adds a key there.
    b.js("studio.setView(0, Infinity)", json!([]));
    b.js(
        "document.getElementById('scrub').value = 1.3; \
         document.getElementById('scrub').dispatchEvent(new Event('input'))",
        json!([]),
    );
    b.wait_for(
        "document.getElementById('pose-at').textContent.includes('between keys')",
        20,
    );
    b.js(
        "const e = document.querySelector('#pose-servos .servo[data-joint=\"neck\"] input[type=number]'); \
         e.value = 70; e.dispatchEvent(new Event('change'));",
        json!([]),
    );
    b.click("#pose-set-key");
    b.wait_for("studio.motion.frames === 12", 20);
    b.wait_for("studio.motion.channels.get('neck')[studio.motion.times.findIndex((t) => Math.abs(t - 1.3) < 1e-3)] === 70", 20);

    // The timeline zooms from the keyboard, and every plot shows the same window.
    b.js("document.getElementById('ruler').focus()", json!([]));
    b.keys("++");
    b.wait_for("studio.view !== null", 20);
    let windows = b.js(
        "return [...document.querySelectorAll('#plots .plot')].map((p) => [p.dataset.t0, p.dataset.t1])",
        json!([]),
    );
    let windows = windows.as_array().unwrap();
    assert!(
        windows.len() == 2 && windows[0] == windows[1],
        "{windows:?}"
    );
    b.keys("0");
    b.wait_for("studio.view === null", 20);

    // A preset, then A/B: the chain changed, compared with the preset, B drawn in orange.
    b.js(
        "studio.ws.send(JSON.stringify({op: 'load-chain', text: arguments[0]}))",
        json!([
            "[[stage]]\neffect = \"posture\"\nparams = { posture = \"tired\", weight = 0.2 }\n"
        ]),
    );
    b.wait_for("studio.chain.stages.length === 1", 20);
    b.type_into("#preset-name", "take-a");
    b.click("#preset-save");
    b.wait_for(
        "studio.presets && studio.presets.names.includes('take-a')",
        20,
    );
    assert!(data.join("presets/take-a.toml").is_file());
    drop(b);
    drop(studio);

    // A restart: the preset is there, and loading it gives its chain.
    let studio = start(&["--listen", "127.0.0.1:0", "--data", d]);
    let b = Browser::start();
    b.resize(1600, 1100);
    b.goto(&studio.url);
    b.wait_for(
        "studio.presets && studio.presets.names.includes('take-a')",
        60,
    );
    b.js(
        "studio.ws.send(JSON.stringify({op: 'remove', stage: 0}))",
        json!([]),
    );
    b.wait_for("studio.chain.stages.length === 0", 20);
    b.click("#preset-load");
    b.wait_for(
        "studio.chain.stages.length === 1 && studio.chain.stages[0].effect === 'posture'",
        20,
    );
    b.js(
        "studio.ws.send(JSON.stringify({op: 'set', stage: 0, param: 'weight', value: 1.0}))",
        json!([]),
    );
    b.wait_for("studio.chain.stages[0].params.weight === 1", 20);
    b.js(
        "const e = document.getElementById('compare'); e.value = 'take-a'; \
         e.dispatchEvent(new Event('change'));",
        json!([]),
    );
    b.wait_for("studio.compare && studio.compare.name === 'take-a'", 20);
    let orange = |b: &Browser| {
        b.js(
            r#"const c = [...document.querySelectorAll('#plots .plot')][0].children[1];
               const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
               let n = 0;
               for (let i = 0; i < px.length; i += 4)
                 if (px[i + 3] > 0 && px[i] > 150 && px[i + 1] > 50 && px[i + 1] < 130 && px[i + 2] < 60) n++;
               return n;"#,
            json!([]),
        )
        .as_u64()
        .unwrap()
    };
    assert!(orange(&b) > 20, "B is drawn in orange on the plot");
    // docs/studio.md's picture of editing (written there with ADVERB_UPDATE_SCREENSHOTS=1).
    b.js("window.scrollTo(0, 0)", json!([]));
    b.screenshot("studio-editing.png");
    // The toggle hides it.
    b.click("#show-b");
    b.wait_for("!document.getElementById('show-b').checked", 20);
    assert_eq!(orange(&b), 0, "B hidden");
    b.click("#show-b");

    // Play on the robot: the cursor follows the frames sent.
    b.click("#play-robot");
    b.wait_for("studio.followed > 3 && studio.t > 0", 30);
    b.wait_for("studio.lastPlay && studio.lastPlay.state === 'done'", 60);
    let t = b.js("return studio.t", json!([])).as_f64().unwrap();
    let end = b.js(
        "return studio.result.times[studio.result.frames - 1]",
        json!([]),
    );
    assert!((t - end.as_f64().unwrap()).abs() < 1e-6, "{t} {end}");
    no_page_errors(&b);
}

#[test]
fn a_pose_captured_from_the_simulator_lands_in_a_key() {
    let dir = tempfile::tempdir().unwrap();
    let (mut sim, port) = crate::support::start_sim(&[]);
    // `adverb play` moves the robot: the left arm raised, the neck turned.
    let pose = dir.path().join("pose.csv");
    std::fs::write(&pose, "# rate_hz: 4\nleft_shoulder_flexion,neck\n120,60\n").unwrap();
    let o = crate::support::adverb(&["play", pose.to_str().unwrap(), "--port", &port]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let data = dir.path().join("data");
    let studio = start(&[
        "--listen",
        "127.0.0.1:0",
        "--data",
        data.to_str().unwrap(),
        "--port",
        &port,
    ]);
    let b = Browser::start();
    b.goto(&studio.url);
    b.wait_for("studio.results > 0", 60);
    open(&b, "wave-right-arm");
    b.click("#capture");
    b.wait_for(
        "studio.done.some((m) => m.includes('captured the pose'))",
        30,
    );
    let said = b.js("return studio.done.join(' ')", json!([]));
    assert!(
        said.as_str().unwrap().contains("cannot be switched off"),
        "{said}"
    );
    // Key 1 holds the boards' pose: the moved joints, and the wave's others at home.
    assert_eq!(channel(&b, "neck")[0], 60.0);
    assert_eq!(channel(&b, "left_shoulder_flexion")[0], 120.0);
    assert_eq!(channel(&b, "right_elbow")[0], 90.0);
    assert_eq!(channel(&b, "right_shoulder_flexion")[0], 180.0);
    // One step: undo brings the wave's first key back.
    b.js("studio.ws.send(JSON.stringify({op: 'undo'}))", json!([]));
    b.wait_for("studio.motion.channels.get('neck')[0] === 90", 20);
    no_page_errors(&b);
    drop(b);
    drop(studio);
    crate::support::interrupt(&sim);
    sim.wait().unwrap();
}
