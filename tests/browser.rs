//! A real browser for the studio's tests and its latency benchmark: Debian's headless
//! `chromium`, driven over WebDriver by `chromedriver` (both from apt: `chromium
//! chromium-driver`), and `adverb studio` started on a free loopback port.
//!
//! Shared by `tests/studio.rs` and `engine/cli/benches/studio.rs` (included by path), so it
//! uses nothing of the test support module.

#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::net::TcpListener;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value as Json, json};

/// The key WebDriver names elements by in its JSON.
const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

/// A headless Chromium under chromedriver, one WebDriver session.
pub struct Browser {
    driver: Child,
    base: String,
    session: String,
    _profile: tempfile::TempDir,
}

/// A loopback port nothing listens on now.
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn http(method: &str, url: &str, body: Option<Json>) -> Json {
    let request = ureq::request(method, url).timeout(Duration::from_secs(120));
    let response = match body {
        Some(b) => request.send_json(b),
        None => request.call(),
    };
    match response {
        Ok(r) => r.into_json().unwrap(),
        Err(ureq::Error::Status(_, r)) => {
            let j: Json = r.into_json().unwrap();
            panic!("WebDriver {method} {url}: {}", j["value"]);
        }
        Err(e) => panic!("WebDriver {method} {url}: {e}"),
    }
}

impl Browser {
    /// Starts chromedriver and a headless Chromium (1500 × 1250), as root without a sandbox,
    /// with WebGL on SwiftShader and none of Chromium's own network traffic.
    pub fn start() -> Browser {
        Browser::start_with(&[])
    }

    /// [`Browser::start`] with more Chromium flags.
    pub fn start_with(extra: &[&str]) -> Browser {
        let port = free_port();
        let driver = Command::new("chromedriver")
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver (apt install chromium chromium-driver; .ci/run installs them)");
        let base = format!("http://127.0.0.1:{port}");
        let started = Instant::now();
        while ureq::get(&format!("{base}/status")).call().is_err() {
            assert!(
                started.elapsed() < Duration::from_secs(20),
                "chromedriver did not start"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        let profile = tempfile::tempdir().unwrap();
        let profile_arg = format!("--user-data-dir={}", profile.path().display());
        let mut args = vec![
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--use-angle=swiftshader",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-quic",
            "--no-first-run",
            "--window-size=1500,1250",
            &profile_arg,
        ];
        args.extend_from_slice(extra);
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": "/usr/bin/chromium", "args": args},
        }}});
        let session = http("POST", &format!("{base}/session"), Some(caps))["value"]["sessionId"]
            .as_str()
            .unwrap()
            .to_string();
        Browser {
            driver,
            base,
            session,
            _profile: profile,
        }
    }

    fn call(&self, method: &str, path: &str, body: Option<Json>) -> Json {
        http(
            method,
            &format!("{}/session/{}{path}", self.base, self.session),
            body,
        )["value"]
            .clone()
    }

    /// Opens `url` in the current tab.
    pub fn goto(&self, url: &str) {
        self.call("POST", "/url", Some(json!({ "url": url })));
    }

    /// Runs `script` (a function body; `arguments` are `args`) and returns what it returns.
    pub fn js(&self, script: &str, args: Json) -> Json {
        self.call(
            "POST",
            "/execute/sync",
            Some(json!({"script": script, "args": args})),
        )
    }

    /// Runs `script`, which calls `arguments[arguments.length - 1]` with its result.
    pub fn js_async(&self, script: &str, args: Json) -> Json {
        self.call("POST", "/timeouts", Some(json!({"script": 300_000})));
        self.call(
            "POST",
            "/execute/async",
            Some(json!({"script": script, "args": args})),
        )
    }

    /// Polls `expression` until it is truthy (returning it), at most `seconds`.
    pub fn wait_for(&self, expression: &str, seconds: u64) -> Json {
        let started = Instant::now();
        loop {
            let v = self.js(
                &format!("try {{ return ({expression}); }} catch (e) {{ return null; }}"),
                json!([]),
            );
            let truthy = match &v {
                Json::Null | Json::Bool(false) => false,
                Json::Number(n) => n.as_f64() != Some(0.0),
                Json::String(s) => !s.is_empty(),
                _ => true,
            };
            if truthy {
                return v;
            }
            assert!(
                started.elapsed() < Duration::from_secs(seconds),
                "waited {seconds} s for `{expression}`; page errors: {}",
                self.js(
                    "return window.studio ? studio.errors : 'no studio'",
                    json!([])
                )
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// The element `css` selects.
    pub fn find(&self, css: &str) -> String {
        let v = self.call(
            "POST",
            "/element",
            Some(json!({"using": "css selector", "value": css})),
        );
        v[ELEMENT].as_str().unwrap().to_string()
    }

    /// Clicks the element `css` selects, as a user would.
    pub fn click(&self, css: &str) {
        let id = self.find(css);
        self.call("POST", &format!("/element/{id}/click"), Some(json!({})));
    }

    /// Types `text` into the element `css` selects (for a file input: the file's path).
    pub fn type_into(&self, css: &str, text: &str) {
        let id = self.find(css);
        self.call(
            "POST",
            &format!("/element/{id}/value"),
            Some(json!({ "text": text })),
        );
    }

    /// Presses `keys` on whatever has the focus, as a keyboard does (WebDriver actions): each
    /// `char` a key down and up; WebDriver's codes for others (`\u{E004}` Tab, `\u{E008}`
    /// Shift, `\u{E009}` Control, `\u{E013}` ArrowUp, `\u{E015}` ArrowDown).
    pub fn keys(&self, keys: &str) {
        let mut actions = Vec::new();
        for k in keys.chars() {
            actions.push(json!({"type": "keyDown", "value": k.to_string()}));
            actions.push(json!({"type": "keyUp", "value": k.to_string()}));
        }
        self.press(actions);
    }

    /// Presses `key` with `modifier` held (`\u{E009}` Control, `\u{E008}` Shift).
    pub fn chord(&self, modifiers: &[char], key: char) {
        let mut actions = Vec::new();
        for m in modifiers {
            actions.push(json!({"type": "keyDown", "value": m.to_string()}));
        }
        actions.push(json!({"type": "keyDown", "value": key.to_string()}));
        actions.push(json!({"type": "keyUp", "value": key.to_string()}));
        for m in modifiers.iter().rev() {
            actions.push(json!({"type": "keyUp", "value": m.to_string()}));
        }
        self.press(actions);
    }

    /// A mouse drag, as a hand does it (WebDriver pointer actions, real pointer events): down
    /// at the first point (CSS pixels of the viewport), through the others `step_ms` apart,
    /// up at the last. `modifier` is held throughout (`\u{E008}` Shift), if given.
    pub fn drag(&self, points: &[(f64, f64)], step_ms: u64, modifier: Option<char>) {
        let at = |(x, y): (f64, f64), duration: u64| {
            json!({"type": "pointerMove", "origin": "viewport", "x": x.round() as i64,
                   "y": y.round() as i64, "duration": duration})
        };
        let mut moves = vec![
            at(points[0], 0),
            json!({"type": "pointerDown", "button": 0}),
        ];
        moves.extend(points[1..].iter().map(|&p| at(p, step_ms)));
        moves.push(json!({"type": "pointerUp", "button": 0}));
        let mut sources = vec![json!({"type": "pointer", "id": "mouse",
            "parameters": {"pointerType": "mouse"}, "actions": moves})];
        if let Some(m) = modifier {
            let n = points.len() + 1;
            let mut keys = vec![json!({"type": "keyDown", "value": m.to_string()})];
            keys.extend((0..n).map(|_| json!({"type": "pause", "duration": 0})));
            keys.push(json!({"type": "keyUp", "value": m.to_string()}));
            sources.push(json!({"type": "key", "id": "keyboard", "actions": keys}));
        }
        self.call("POST", "/actions", Some(json!({ "actions": sources })));
        self.call("DELETE", "/actions", None);
    }

    /// A double click at a point of the viewport (CSS pixels).
    pub fn double_click_at(&self, x: f64, y: f64) {
        let click = [
            json!({"type": "pointerDown", "button": 0}),
            json!({"type": "pointerUp", "button": 0}),
        ];
        let mut moves = vec![
            json!({"type": "pointerMove", "origin": "viewport", "x": x.round() as i64, "y": y.round() as i64}),
        ];
        moves.extend(click.iter().cloned());
        moves.extend(click.iter().cloned());
        let body = json!({"actions": [{"type": "pointer", "id": "mouse",
            "parameters": {"pointerType": "mouse"}, "actions": moves}]});
        self.call("POST", "/actions", Some(body));
        self.call("DELETE", "/actions", None);
    }

    fn press(&self, actions: Vec<Json>) {
        let body = json!({"actions": [{"type": "key", "id": "keyboard", "actions": actions}]});
        self.call("POST", "/actions", Some(body));
        self.call("DELETE", "/actions", None);
    }

    /// Sets the browser window's outer size.
    pub fn resize(&self, width: u32, height: u32) {
        self.call(
            "POST",
            "/window/rect",
            Some(json!({"width": width, "height": height})),
        );
    }

    /// The current tab's handle.
    pub fn handle(&self) -> String {
        self.call("GET", "/window", None)
            .as_str()
            .unwrap()
            .to_string()
    }

    /// Opens a new tab and switches to it; returns the old tab's handle.
    pub fn new_tab(&self) -> String {
        let old = self
            .call("GET", "/window", None)
            .as_str()
            .unwrap()
            .to_string();
        let tab = self.call("POST", "/window/new", Some(json!({"type": "tab"})));
        self.switch_to(tab["handle"].as_str().unwrap());
        old
    }

    /// Switches to the tab `handle`.
    pub fn switch_to(&self, handle: &str) {
        self.call("POST", "/window", Some(json!({ "handle": handle })));
    }

    /// Closes the current tab.
    pub fn close_tab(&self) {
        self.call("DELETE", "/window", None);
    }

    /// Writes a PNG of the page as `name` into `target/screenshots/`, or, with
    /// `ADVERB_UPDATE_SCREENSHOTS=1`, over the README's copy in `docs/` (updated on purpose,
    /// never by an ordinary test run). Returns where it went.
    pub fn screenshot(&self, name: &str) -> std::path::PathBuf {
        use base64::Engine as _;
        let png = self.call("GET", "/screenshot", None);
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(png.as_str().unwrap())
            .unwrap();
        let top = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let dir = if std::env::var("ADVERB_UPDATE_SCREENSHOTS").as_deref() == Ok("1") {
            top.join("docs")
        } else {
            top.join("target/screenshots")
        };
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = ureq::delete(&format!("{}/session/{}", self.base, self.session)).call();
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

/// `adverb studio` on a free loopback port, ended with SIGINT when dropped.
pub struct Studio {
    pub child: Child,
    /// The address it printed.
    pub url: String,
}

impl Studio {
    /// Starts `adverb [GLOBAL…] studio --listen 127.0.0.1:0 ARGS…` in `dir`, with the compile
    /// cache `cache`, and reads its address.
    pub fn start(dir: &Path, cache: &Path, global: &[&str], args: &[&str]) -> Studio {
        let mut command = Command::new(env!("CARGO_BIN_EXE_adverb"));
        command
            .args(global)
            .args(["studio", "--listen", "127.0.0.1:0"])
            .args(args)
            .current_dir(dir)
            .env("ADVERB_CACHE_DIR", cache)
            .env("ADVERB_EFFECTS_DIR", cache.join("installed"))
            .stderr(Stdio::inherit());
        Studio::run(command)
    }

    /// Runs `command` (an `adverb … studio …` however wrapped, its stderr as the caller set it)
    /// and reads the address it prints first.
    pub fn run(mut command: Command) -> Studio {
        let mut child = command.stdout(Stdio::piped()).spawn().unwrap();
        let mut url = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut url)
            .unwrap();
        let url = url.trim().to_string();
        assert!(url.starts_with("http://"), "studio printed {url:?}");
        Studio { child, url }
    }

    /// `host:port` of the address.
    pub fn host(&self) -> &str {
        self.url
            .trim_start_matches("http://")
            .split('/')
            .next()
            .unwrap()
    }
}

impl Drop for Studio {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status();
        let started = Instant::now();
        while started.elapsed() < Duration::from_secs(10) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
