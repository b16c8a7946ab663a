//! The studio's latency, measured in the real browser: a slider of the thesis chain dragged over
//! a 17 × 1000 motion, one input event every 16 ms (a 60 Hz pointer), each timed by Performance
//! API marks from the input event to the frame painted with its result. Printed next to the
//! chain's own time in the same run, and split into where the time goes. Then the same drag on
//! real and long motions, in the same run: Kondo's walk (29 keyframes) and a motion of 10^6
//! frames (sent to the page as each plot column's extremes). Last, a keyframe dragged in a plot
//! (the verb edited) on the wave and the walk, beside the slider dragged the same way: by page
//! events and by the WebDriver mouse.
//!
//! `cargo bench --bench studio` (needs Debian's `chromium` and `chromium-driver`);
//! `-- --quick` drags for fewer events; `-- --keys` runs the keyframe drag alone.

#[path = "../../../tests/browser.rs"]
mod browser;

use adverb_motion::robot::RobotProfile;
use adverb_motion::{Channel, Motion};
use serde_json::{Value as Json, json};

use browser::{Browser, Studio};

/// The thesis chain of the effects benchmark (kb-interp → resample → multires → posture).
const THESIS_CHAIN: &str = r#"
[[stage]]
effect = "kb-interp"
params = { steps = 7, tension = 0.3 }

[[stage]]
effect = "resample"
params = { rate = 2.0 }

[[stage]]
effect = "multires"
params = { gains = [1.0, 1.4, 1.4, 1.2] }

[[stage]]
effect = "posture"
params = { posture = "tired", weight = 0.8 }
"#;

/// The chain on the long motion: the per-sample and filter stages of the thesis chain (kb-interp
/// and resample would multiply its 10^6 frames).
const LONG_CHAIN: &str = r#"
[[stage]]
effect = "multires"
params = { gains = [1.0, 1.4, 1.4, 1.2] }

[[stage]]
effect = "posture"
params = { posture = "tired", weight = 0.8 }
"#;

/// The drag, in the page: `n` input events 16 ms apart on the slider `selector`, its value
/// swinging around `mid` by `swing`, then waits for every one to be painted; returns the page's
/// latency records.
const DRAG: &str = r##"
const [n, selector, mid, swing, done] = arguments;
const slider = document.querySelector(selector);
if (!slider) throw new Error(`no slider ${selector}`);
studio.latencies.length = 0;
let i = 0;
const step = () => {
  if (i < n) {
    slider.value = (mid + Math.sin(i / 9) * swing).toFixed(3);
    slider.dispatchEvent(new Event('input'));
    i += 1;
    setTimeout(step, 16);
  } else {
    const wait = () => (studio.pending.size === 0 ? done(studio.latencies) : setTimeout(wait, 20));
    wait();
  }
};
step();
"##;

/// The slider of parameter `param` of stage `stage` (the `item`-th row of a list).
fn slider(stage: usize, param: &str, item: Option<usize>) -> String {
    let row = item.map_or(String::new(), |k| format!(" .item:nth-child({})", k + 1));
    format!(
        "#stages .stage[data-stage='{stage}'] .param[data-param='{param}']{row} input[type=range]"
    )
}

/// The browser's own floor: from a moment with nothing to do to the next painted frame, `n`
/// times at random moments (the wait for the next frame and its compositing, no work of ours).
const IDLE: &str = r##"
const [n, done] = [arguments[0], arguments[arguments.length - 1]];
const out = [];
const once = () => {
  const start = performance.now();
  requestAnimationFrame(() => {
    const ch = new MessageChannel();
    ch.port1.onmessage = () => {
      out.push(performance.now() - start);
      if (out.length < n) setTimeout(once, Math.random() * 16); else done(out);
    };
    ch.port2.postMessage(0);
  });
};
once();
"##;

fn quantile(xs: &mut [f64], q: f64) -> f64 {
    xs.sort_by(f64::total_cmp);
    let i = ((xs.len() as f64 - 1.0) * q).round() as usize;
    xs[i]
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let keys_only = std::env::args().any(|a| a == "--keys");
    let events = if quick { 80 } else { 400 };
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .unwrap()
        .to_path_buf();
    let tmp = tempfile::tempdir().unwrap();

    // The motion of the effects benchmark's thesis chain: every joint of the KHR-1, 1000 frames.
    let robot = RobotProfile::khr1();
    let channels = robot
        .joints
        .iter()
        .enumerate()
        .map(|(c, j)| {
            let home = robot.home[j.slot];
            let samples = (0..1000)
                .map(|i| home + 20.0 * ((i as f32) * 0.37 + c as f32).sin())
                .collect();
            Channel::new(j.name.clone(), samples)
        })
        .collect();
    let input = tmp.path().join("bench-17x1000.csv");
    std::fs::write(
        &input,
        adverb_motion::formats::csv::write(&Motion::new(20.0, channels)),
    )
    .unwrap();

    // A long motion: four joints at 1000 Hz for 1000 s (10^6 frames), too long to upload.
    let motions = tmp.path().join("motions");
    std::fs::create_dir_all(&motions).unwrap();
    let long: Vec<Channel> = ["neck", "left_elbow", "right_elbow", "left_knee"]
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let home = robot.home[robot.joint(name).unwrap().slot];
            let samples = (0..1_000_000)
                .map(|i| home + 15.0 * ((i as f32) * 0.003 + c as f32).sin())
                .collect();
            Channel::new(name.to_string(), samples)
        })
        .collect();
    std::fs::write(
        motions.join("long-4x1000000.csv"),
        adverb_motion::formats::csv::write(&Motion::new(1000.0, long)),
    )
    .unwrap();
    let studio = Studio::start(
        &repo,
        tmp.path(),
        &[],
        &[
            "--data",
            tmp.path().join("data").to_str().unwrap(),
            "--motions",
            motions.to_str().unwrap(),
        ],
    );
    let extra: Vec<String> = std::env::var("STUDIO_BENCH_CHROMIUM_FLAGS")
        .map(|f| f.split_whitespace().map(String::from).collect())
        .unwrap_or_default();
    let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
    let b = Browser::start_with(&extra);
    b.goto(&studio.url);
    b.wait_for("studio.results > 0", 60);
    let walk = repo.join("tests/fixtures/kondo/walkforwards.scr");
    if keys_only {
        key_drag(&b, events, &walk);
        return;
    }
    b.type_into("#upload", input.to_str().unwrap());
    b.wait_for(
        "studio.motion && studio.motion.name === 'bench-17x1000.csv'",
        60,
    );
    b.js(
        "studio.ws.send(JSON.stringify({op: 'load-chain', text: arguments[0]}))",
        json!([THESIS_CHAIN]),
    );
    b.wait_for(
        "studio.chain.stages.length === 4 && studio.result && studio.result.frames > 3000",
        60,
    );
    let frames = b.js("return studio.result.frames", json!([]));
    let picked = b.js("return studio.picked.length", json!([]));

    // Warm up (plugin instances, the browser's JIT), then the measured drag.
    let tension = slider(0, "tension", None);
    b.js_async(DRAG, json!([30, tension, 0.0, 0.5]));
    let records = b.js_async(DRAG, json!([events, tension, 0.0, 0.5]));
    let mut idle: Vec<f64> = serde_json::from_value(b.js_async(IDLE, json!([100]))).unwrap();
    let records = records.as_array().unwrap();
    let get = |key: &str| -> Vec<f64> {
        records
            .iter()
            .map(|r| r[key].as_f64().unwrap_or_else(|| panic!("no {key} in {r}")))
            .collect()
    };
    let (mut paint, mut chain, mut server) = (get("ms"), get("chain_ms"), get("server_ms"));
    let (mut to_page, mut parse, mut draw, mut figure, mut to_paint) = (
        get("to_page_ms"),
        get("parse_ms"),
        get("draw_ms"),
        get("figure_ms"),
        get("to_paint_ms"),
    );
    let answered = paint.len();
    let results = {
        let mut seen: Vec<i64> = records
            .iter()
            .map(|r| r["result"].as_i64().unwrap())
            .collect();
        seen.dedup();
        seen.len()
    };

    println!(
        "## Studio latency: a thesis-chain slider dragged at 60 Hz over 17 x 1000 keyframes ({frames} frames out, {picked} channels plotted, the 3D figure), headless Chromium\n"
    );
    println!(
        "{events} input events, {answered} painted, in {results} results (inputs that arrive while the chain runs are answered together)\n"
    );
    println!("| measure | median ms | p95 ms | max ms |");
    println!("|---|---:|---:|---:|");
    let row = |name: &str, xs: &mut Vec<f64>| {
        let (m, p) = (quantile(xs, 0.5), quantile(xs, 0.95));
        let max = xs.iter().copied().fold(0.0, f64::max);
        println!("| {name} | {m:.2} | {p:.2} | {max:.2} |");
        (m, p)
    };
    let (pm, pp) = row(
        "input event → painted frame (Performance API, in the page)",
        &mut paint,
    );
    let (im, _) = row(
        "baseline: an idle moment → the next painted frame (the browser's floor)",
        &mut idle,
    );
    let (cm, _) = row("the chain alone (server, WebAssembly host)", &mut chain);
    row(
        "server: chain, joint limits, clamp and velocity marks",
        &mut server,
    );
    println!("| *where the time goes:* | | | |");
    row(
        "input event → result frame arrives in the page",
        &mut to_page,
    );
    row("page: the frame's header parsed", &mut parse);
    row(
        "page: signals unpacked, plots and 3D figure drawn",
        &mut draw,
    );
    row("… of which the 3D figure", &mut figure);
    row(
        "page: drawn → painted (the wait for the frame, software compositing)",
        &mut to_paint,
    );
    println!();
    println!(
        "input → paint / chain alone (median): {:.1}x; input → paint / the browser's floor (median): {:.1}x; targets: median ≤ 16 ms ({}), p95 ≤ 33 ms ({})",
        pm / cm.max(1e-9),
        pm / im.max(1e-9),
        if pm <= 16.0 { "met" } else { "NOT met" },
        if pp <= 33.0 { "met" } else { "NOT met" },
    );

    // The other sliders of the same chain: a rate changes how many frames come out (and so the
    // chain's cost), and a multires gain is dragged with that stage selected, so its bands are
    // shown as well.
    println!("\n## Every slider of the thesis chain ({events} input events each)\n");
    println!("| slider | median ms | p95 ms | max ms |");
    println!("|---|---:|---:|---:|");
    let others = [
        ("kb-interp tension", tension.clone(), None, 0.0, 0.5),
        ("resample rate", slider(1, "rate", None), None, 1.75, 0.25),
        (
            "multires band 1 gain, its bands shown",
            slider(2, "gains", Some(1)),
            Some(2),
            1.2,
            0.3,
        ),
        ("posture weight", slider(3, "weight", None), None, 0.6, 0.3),
    ];
    for (name, selector, selected, mid, swing) in others {
        let mut ms = drag(&b, &selector, selected, mid, swing, events);
        row(name, &mut ms);
    }

    // The same drag on a real motion and on a long one, each beside its own chain-alone time.
    println!("\n## Real and long motions ({events} input events each)\n");
    println!(
        "| motion, chain, slider | frames out | input → painted median ms | p95 ms | chain alone | server | → page | drawn | → painted | painted / chain alone |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let cases = [
        (
            "Kondo walk (29 keyframes), thesis chain, kb-interp tension",
            Some(walk.clone()),
            "walkforwards.scr",
            THESIS_CHAIN,
            slider(0, "tension", None),
            0.0,
            0.5,
        ),
        (
            "10^6 frames x 4 joints, multires → posture, posture weight",
            None,
            "long-4x1000000.csv",
            LONG_CHAIN,
            slider(1, "weight", None),
            0.6,
            0.3,
        ),
        (
            "10^6 frames x 4 joints, multires → posture, multires band 1 gain (the whole chain each step)",
            None,
            "long-4x1000000.csv",
            LONG_CHAIN,
            slider(0, "gains", Some(1)),
            1.2,
            0.3,
        ),
    ];
    for (name, upload, motion, chain, selector, mid, swing) in cases {
        match upload {
            Some(file) => b.type_into("#upload", file.to_str().unwrap()),
            None => {
                b.js(
                    "studio.ws.send(JSON.stringify({op: 'open', name: arguments[0]}))",
                    json!([motion]),
                );
            }
        }
        b.wait_for(
            &format!("studio.motion && studio.motion.name === {}", json!(motion)),
            300,
        );
        b.js(
            "studio.ws.send(JSON.stringify({op: 'load-chain', text: arguments[0]}))",
            json!([chain]),
        );
        b.wait_for(
            &format!(
                "studio.chain.stages.length === {} && studio.result && studio.result.layout.source_frames > 0",
                chain.matches("[[stage]]").count()
            ),
            300,
        );
        let frames = b.js("return studio.result.frames", json!([]));
        b.js_async(DRAG, json!([20, selector, mid, swing]));
        let records = b.js_async(DRAG, json!([events, selector, mid, swing]));
        let records = records.as_array().unwrap();
        let median = |key: &str| {
            let mut xs: Vec<f64> = records.iter().map(|r| r[key].as_f64().unwrap()).collect();
            quantile(&mut xs, 0.5)
        };
        let mut ms: Vec<f64> = records.iter().map(|r| r["ms"].as_f64().unwrap()).collect();
        let (m, p) = (quantile(&mut ms, 0.5), quantile(&mut ms, 0.95));
        let c = median("chain_ms");
        println!(
            "| {name} | {frames} | {m:.2} | {p:.2} | {c:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1}x |",
            median("server_ms"),
            median("to_page_ms"),
            median("draw_ms"),
            median("to_paint_ms"),
            m / c.max(1e-9)
        );
    }
    println!(
        "\ntargets: the walk median ≤ 16 ms and p95 ≤ 33 ms, as the wave; 10^6 frames median ≤ 100 ms"
    );

    key_drag(&b, events, &walk);
}

/// A key dragged in a plot, on the wave and on the walk, two ways, each beside a slider dragged
/// the same way:
/// - by pointer events the page dispatches every 16 ms, as the slider drags above dispatch
///   their input events (a timer's task, at any moment of the browser's frame);
/// - by the WebDriver mouse (real input, which Chromium hands the page at the start of a frame,
///   so no answer can be painted before the next one: a frame more than the timer's events).
///
/// Each move edits the verb: the studio sends the edited motion and the chain's result on it,
/// and both layers of the plot are drawn again. The drag is vertical with Alt held (the value
/// alone, the key keeps its time), 12 px either way.
fn key_drag(b: &Browser, events: usize, walk: &std::path::Path) {
    println!("\n## A keyframe dragged in a plot ({events} moves), thesis chain\n");
    println!(
        "| motion, what is dragged, by what | moves answered | input → painted median ms | p95 ms | max ms | chain alone | server | → page | drawn | → painted | painted / chain alone | key / slider (median) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    b.type_into("#upload", walk.to_str().unwrap());
    b.wait_for(
        "studio.motion && studio.motion.name === 'walkforwards.scr'",
        60,
    );
    let mut met = Vec::new();
    for (motion, channel, key) in [
        ("wave-right-arm", "right_elbow", 2),
        ("walkforwards.scr", "left_knee", 9),
    ] {
        b.js(
            "studio.ws.send(JSON.stringify({op: 'open', name: arguments[0]}))",
            json!([motion]),
        );
        b.wait_for(
            &format!("studio.motion && studio.motion.name === {}", json!(motion)),
            60,
        );
        b.js(
            "studio.ws.send(JSON.stringify({op: 'load-chain', text: arguments[0]}))",
            json!([THESIS_CHAIN]),
        );
        b.wait_for(
            "studio.chain.stages.length === 4 && studio.result && studio.result.frames > studio.motion.frames",
            60,
        );
        b.js("studio.pick(arguments[0])", json!([[channel]]));
        b.wait_for(&format!("studio.picked.join() === {}", json!(channel)), 60);
        let keys = format!("key {} of {channel}", key + 1);
        let tension = slider(0, "tension", None);
        let cases: [(&str, &dyn Fn(usize) -> Json); 4] = [
            ("the tension slider, page events", &|n| {
                b.js_async(DRAG, json!([n, tension, 0.0, 0.5]))
            }),
            (&keys, &|n| {
                let (x, y) = key_point(b, channel, key);
                b.js_async(KEY_DRAG, json!([n, x, y]))
            }),
            ("the tension slider, WebDriver mouse", &|n| {
                let r = b.js(
                    "const r = document.querySelector(arguments[0]).getBoundingClientRect(); \
                     return [r.left + r.width / 2, r.top + r.height / 2, r.width];",
                    json!([tension]),
                );
                let f = |i: usize| r[i].as_f64().unwrap();
                let (x, y, w) = (f(0), f(1), f(2));
                mouse_drag(b, n, |i| (x + w * 0.3 * (i as f64 / 9.0).sin(), y), false)
            }),
            (&keys, &|n| {
                let (x, y) = key_point(b, channel, key);
                mouse_drag(b, n, |i| (x, y + 12.0 * (i as f64 / 7.0).sin()), true)
            }),
        ];
        // The four take turns, a quarter of the moves at a time, so that a slow spell of the
        // box falls on all of them alike.
        let rounds = 4;
        let mut got: [Vec<Json>; 4] = Default::default();
        for drag in &cases {
            (drag.1)(20); // warm up
        }
        for _ in 0..rounds {
            for (i, (_, drag)) in cases.iter().enumerate() {
                got[i].extend(drag(events / rounds).as_array().unwrap().iter().cloned());
            }
        }
        let mut slider_median = f64::NAN;
        for (i, ((what, _), got)) in cases.iter().zip(&got).enumerate() {
            let by = if i < 2 {
                "page events"
            } else {
                "WebDriver mouse"
            };
            let is_key = i % 2 == 1;
            let what = if is_key {
                format!("{what}, {by}")
            } else {
                what.to_string()
            };
            if got.is_empty() {
                println!("| {motion}, {what} | 0: the drag did not reach it | | | | | | | | | |");
                continue;
            }
            let column =
                |key: &str| -> Vec<f64> { got.iter().map(|r| r[key].as_f64().unwrap()).collect() };
            let median = |key: &str| quantile(&mut column(key), 0.5);
            let mut ms = column("ms");
            let (m, p) = (quantile(&mut ms, 0.5), quantile(&mut ms, 0.95));
            let max = ms.iter().copied().fold(0.0, f64::max);
            let c = median("chain_ms");
            let against = if is_key {
                format!("{:.2}x", m / slider_median)
            } else {
                slider_median = m;
                "".into()
            };
            println!(
                "| {motion}, {what} | {} | {m:.2} | {p:.2} | {max:.2} | {c:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1}x | {against} |",
                got.len(),
                median("server_ms"),
                median("to_page_ms"),
                median("draw_ms"),
                median("to_paint_ms"),
                m / c.max(1e-9)
            );
            if is_key && i < 2 {
                met.push(format!(
                    "{motion}, {by}: median {} and p95 {}",
                    if m <= 16.0 { "met" } else { "NOT met" },
                    if p <= 33.0 { "met" } else { "NOT met" },
                ));
            }
        }
    }
    println!(
        "\ntargets for the key (median ≤ 16 ms, p95 ≤ 33 ms: the slider's bar, measured as the slider drags are, by page events): {}",
        met.join("; ")
    );
    println!(
        "the WebDriver mouse's rows are real input, which Chromium dispatches at a frame's start: its answer is painted a frame later, for a slider as for a key (read them as key / slider)"
    );
}

/// Where key `k` of the plotted `channel` is drawn, in viewport pixels: the page's own mapping
/// from the plot's `data-` attributes (x = 40 + (t − t0)/(t1 − t0)·(W − 46), y = 96 − 14 − (v −
/// lo)/(hi − lo)·72).
fn key_point(b: &Browser, channel: &str, k: usize) -> (f64, f64) {
    let at = b.js(
        r#"
const [channel, k] = arguments;
const plot = [...document.querySelectorAll('#plots .plot')].find((p) => p.dataset.channel === channel);
plot.scrollIntoView({ block: 'center' });
const r = plot.getBoundingClientRect(), d = plot.dataset;
const t = studio.motion.times[k], v = studio.motion.channels.get(channel)[k];
return [r.left + 40 + (t - d.t0) / (d.t1 - d.t0) * (r.width - 46),
  r.top + 96 - 14 - (v - d.lo) / (d.hi - d.lo) * 72];
"#,
        json!([channel, k]),
    );
    (at[0].as_f64().unwrap(), at[1].as_f64().unwrap())
}

/// The drag of a key, in the page: a pointer pressed at (x, y) with Alt, `n` moves 16 ms apart
/// swinging 12 px up and down, let go; then waits for every move to be painted and returns the
/// page's latency records.
const KEY_DRAG: &str = r##"
const [n, x, y, done] = arguments;
const target = document.elementFromPoint(x, y);
const at = (type, dy) => target.dispatchEvent(new PointerEvent(type, { bubbles: true,
  clientX: x, clientY: y + dy, altKey: true, button: 0, buttons: type === 'pointerup' ? 0 : 1,
  pointerId: 1, pointerType: 'mouse', isPrimary: true }));
studio.latencies.length = 0;
at('pointerdown', 0);
let i = 1;
const step = () => {
  if (i <= n) {
    at('pointermove', 12 * Math.sin(i / 7));
    i += 1;
    setTimeout(step, 16);
  } else {
    at('pointerup', 12 * Math.sin(n / 7));
    const wait = () => (studio.pending.size === 0 ? done(studio.latencies) : setTimeout(wait, 20));
    wait();
  }
};
step();
"##;

/// A drag with the WebDriver mouse through `n` + 1 points of `path` (Alt held if `alt`), one
/// move every 16 ms; the page's latency records once every move is painted.
fn mouse_drag(b: &Browser, n: usize, path: impl Fn(usize) -> (f64, f64), alt: bool) -> Json {
    b.js("studio.latencies.length = 0", json!([]));
    let points: Vec<(f64, f64)> = (0..=n).map(path).collect();
    b.drag(&points, 16, alt.then_some('\u{E00A}'));
    b.wait_for("studio.pending.size === 0", 60);
    b.js("return studio.latencies", json!([]))
}

/// Drags `selector` with stage `selected` selected; the latencies.
fn drag(
    b: &Browser,
    selector: &str,
    selected: Option<usize>,
    mid: f64,
    swing: f64,
    events: usize,
) -> Vec<f64> {
    b.js(
        "studio.ws.send(JSON.stringify({op: 'select', stage: arguments[0]}))",
        json!([selected]),
    );
    b.wait_for(
        &format!("studio.chain.selected === {}", json!(selected)),
        60,
    );
    let records = b.js_async(DRAG, json!([events, selector, mid, swing]));
    records
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["ms"].as_f64().unwrap())
        .collect()
}
