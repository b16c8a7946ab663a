//! `adverb studio` attacked over plain HTTP and raw WebSockets, as another program or another
//! user of the machine would: the token on loopback and beyond, the Host and Origin checks,
//! half-sent headers, a tab that never reads, files the page could name, a full disk under the
//! rules file, lines too long to say.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value as Json, json};

use crate::browser::Studio;
use crate::support::{
    default_rules, khr1_home, repo, shared_cache, signal, sim_log_rows, wait_for_turns,
};

/// Starts `adverb studio ARGS` (from the repository, this run's cache) and reads its address.
pub fn start(args: &[&str]) -> Studio {
    start_with(Command::new(env!("CARGO_BIN_EXE_adverb")), args)
}

/// [`start`] through `command` (a wrapper such as `prlimit`, whose arguments come first).
fn start_with(mut command: Command, args: &[&str]) -> Studio {
    command
        .arg("studio")
        .args(args)
        .current_dir(repo())
        .env("ADVERB_CACHE_DIR", shared_cache())
        .env("ADVERB_EFFECTS_DIR", shared_cache().join("installed"))
        .stderr(Stdio::piped());
    Studio::run(command)
}

/// The token in a studio's address.
pub fn token(studio: &Studio) -> String {
    studio
        .url
        .split("token=")
        .nth(1)
        .expect("a token in the address")
        .to_string()
}

/// One HTTP request, raw; returns the whole response head (status line and headers).
fn head(host: &str, lines: &[String]) -> String {
    let mut s = TcpStream::connect(host).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let text = lines.join("\r\n") + "\r\n\r\n";
    s.write_all(text.as_bytes()).unwrap();
    let mut out = Vec::new();
    let mut byte = [0u8; 1];
    while !out.ends_with(b"\r\n\r\n") && s.read(&mut byte).is_ok_and(|n| n == 1) {
        out.push(byte[0]);
    }
    String::from_utf8_lossy(&out).to_string()
}

/// `GET path` with `Host: host_header` and any extra header lines; the status line.
fn get(host: &str, host_header: &str, path: &str, extra: &[&str]) -> String {
    let mut lines = vec![
        format!("GET {path} HTTP/1.1"),
        format!("Host: {host_header}"),
        "Connection: close".into(),
    ];
    lines.extend(extra.iter().map(|x| x.to_string()));
    head(host, &lines).lines().next().unwrap_or("").to_string()
}

/// A WebSocket to the studio, as its page opens one (RFC 6455: masked frames out, plain in).
#[derive(Debug)]
struct Socket {
    stream: TcpStream,
}

impl Socket {
    /// Opens `/ws` with `query` (`?token=…`) and `origin`; the handshake's status line if it
    /// was refused.
    fn open(host: &str, origin: &str, query: &str) -> Result<Socket, String> {
        let mut stream = TcpStream::connect(host).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(30)))
            .unwrap();
        let handshake = [
            format!("GET /ws{query} HTTP/1.1"),
            format!("Host: {host}"),
            "Connection: Upgrade".into(),
            "Upgrade: websocket".into(),
            "Sec-WebSocket-Version: 13".into(),
            "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==".into(),
            format!("Origin: {origin}"),
        ]
        .join("\r\n")
            + "\r\n\r\n";
        stream.write_all(handshake.as_bytes()).unwrap();
        let mut head = Vec::new();
        let mut byte = [0u8; 1];
        while !head.ends_with(b"\r\n\r\n") && stream.read(&mut byte).is_ok_and(|n| n == 1) {
            head.push(byte[0]);
        }
        let head = String::from_utf8_lossy(&head).to_string();
        if head.starts_with("HTTP/1.1 101") {
            Ok(Socket { stream })
        } else {
            Err(head.lines().next().unwrap_or("").to_string())
        }
    }

    /// The studio at `studio`, as its own page with its token.
    fn to(studio: &Studio) -> Socket {
        let host = studio.host().to_string();
        Socket::open(
            &host,
            &format!("http://{host}"),
            &format!("?token={}", token(studio)),
        )
        .unwrap()
    }

    /// Sends `message` as one masked text frame.
    fn send(&mut self, message: &Json) {
        let payload = message.to_string().into_bytes();
        let mut frame = vec![0x81];
        match payload.len() {
            n if n < 126 => frame.push(0x80 | n as u8),
            n if n < 1 << 16 => {
                frame.push(0x80 | 126);
                frame.extend((n as u16).to_be_bytes());
            }
            n => {
                frame.push(0x80 | 127);
                frame.extend((n as u64).to_be_bytes());
            }
        }
        let mask = [0x12u8, 0x34, 0x56, 0x78];
        frame.extend(mask);
        frame.extend(payload.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
        self.stream.write_all(&frame).unwrap();
    }

    /// The next frame's opcode and payload; `None` when the studio closed the connection.
    fn next(&mut self) -> Option<(u8, Vec<u8>)> {
        let mut two = [0u8; 2];
        self.stream.read_exact(&mut two).ok()?;
        let len = match two[1] & 0x7f {
            126 => {
                let mut b = [0u8; 2];
                self.stream.read_exact(&mut b).ok()?;
                u64::from(u16::from_be_bytes(b))
            }
            127 => {
                let mut b = [0u8; 8];
                self.stream.read_exact(&mut b).ok()?;
                u64::from_be_bytes(b)
            }
            n => u64::from(n),
        };
        let mut payload = vec![0u8; len as usize];
        self.stream.read_exact(&mut payload).ok()?;
        let opcode = two[0] & 0x0f;
        (opcode != 8).then_some((opcode, payload))
    }

    /// Reads messages until one's JSON (a binary frame's header) satisfies `want`.
    fn wait_for(&mut self, what: &str, want: impl Fn(&Json) -> bool) -> Json {
        while let Some((opcode, payload)) = self.next() {
            let json: Json = match opcode {
                1 => serde_json::from_slice(&payload).unwrap(),
                2 => {
                    let len = u32::from_le_bytes(payload[..4].try_into().unwrap()) as usize;
                    serde_json::from_slice(&payload[4..4 + len]).unwrap()
                }
                _ => continue,
            };
            if want(&json) {
                return json;
            }
        }
        panic!("the studio closed the socket before {what}");
    }
}

#[test]
fn loopback_needs_the_token_too_and_the_page_keeps_it_as_a_cookie() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let studio = start(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    let host = studio.host().to_string();
    let token = token(&studio);
    assert_eq!(token.len(), 32, "{}", studio.url);
    assert!(token.chars().all(|c| c.is_ascii_hexdigit()), "{token}");
    // Another user of the machine reaches loopback too: without the token, nothing.
    assert!(get(&host, &host, "/", &[]).contains("403"));
    assert!(get(&host, &host, "/assets/app.js", &[]).contains("403"));
    assert!(get(&host, &host, "/?token=0123456789abcdef0123", &[]).contains("403"));
    // The printed address works, and its answer sets the cookie the page's requests carry.
    let first = head(
        &host,
        &[
            format!("GET /?token={token} HTTP/1.1"),
            format!("Host: {host}"),
            "Connection: close".into(),
        ],
    );
    assert!(first.starts_with("HTTP/1.1 200"), "{first}");
    let port = host.rsplit(':').next().unwrap();
    let cookie = format!("adverb_studio_{port}={token}");
    assert!(first.contains(&cookie), "{first}");
    let with_cookie = format!("Cookie: {cookie}");
    assert!(get(&host, &host, "/assets/app.js", &[&with_cookie]).contains("200"));
    // DNS rebinding: a page on another name that resolves here is refused, token or not.
    let evil = get(&host, "evil.example:8737", &format!("/?token={token}"), &[]);
    assert!(evil.contains("403"), "{evil}");
    let own = format!("http://{host}");
    let query = format!("?token={token}");
    assert!(Socket::open(&host, &own, &query).is_ok());
    assert!(Socket::open(&host, &own, "").unwrap_err().contains("403"));
    let other = Socket::open(&host, "http://evil.example", &query);
    assert!(other.unwrap_err().contains("403"));
    // As another user: `nobody` (when the test runs as root) gets nothing either.
    if is_root() {
        let (ip, port) = host.rsplit_once(':').unwrap();
        let script = format!(
            "exec 3<>/dev/tcp/{ip}/{port}; \
             printf 'GET / HTTP/1.1\\r\\nHost: {host}\\r\\nConnection: close\\r\\n\\r\\n' >&3; \
             head -n 1 <&3"
        );
        let o = Command::new("setpriv")
            .args(["--reuid=65534", "--regid=65534", "--clear-groups", "--"])
            .args(["bash", "-c", &script])
            .output()
            .unwrap();
        let status = String::from_utf8_lossy(&o.stdout);
        assert!(status.contains("403"), "as nobody: {o:?}");
    }
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

#[test]
fn tokens_are_checked_and_the_opt_out_is_loud_and_loopback_only() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let data = data.to_str().unwrap();
    for bad in ["", "short", "has space in it ok", "semi;colon;0123456789"] {
        let o = Command::new(env!("CARGO_BIN_EXE_adverb"))
            .args([
                "studio",
                "--data",
                data,
                "--listen",
                "127.0.0.1:0",
                "--token",
                bad,
            ])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "--token {bad:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("token"), "--token {bad:?}: {e}");
    }
    let o = Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args([
            "studio",
            "--data",
            data,
            "--listen",
            "0.0.0.0:0",
            "--no-token",
        ])
        .current_dir(repo())
        .env("ADVERB_CACHE_DIR", shared_cache())
        .env("ADVERB_EFFECTS_DIR", shared_cache().join("installed"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("loopback only"), "{e}");

    // A chosen token on loopback is honoured; another loopback address is its own Host.
    let chosen = "my-own-token-0123456789";
    let studio = start(&["--listen", "127.0.0.2:0", "--data", data, "--token", chosen]);
    assert!(
        studio.url.starts_with("http://127.0.0.2:"),
        "{}",
        studio.url
    );
    assert!(
        studio.url.ends_with(&format!("?token={chosen}")),
        "{}",
        studio.url
    );
    let host = studio.host().to_string();
    assert!(get(&host, &host, &format!("/?token={chosen}"), &[]).contains("200"));
    assert!(get(&host, &host, "/", &[]).contains("403"));
    drop(studio);

    let mut studio = start(&["--listen", "127.0.0.1:0", "--data", data, "--no-token"]);
    assert!(!studio.url.contains("token"), "{}", studio.url);
    let host = studio.host().to_string();
    assert!(get(&host, &host, "/", &[]).contains("200"));
    signal(&studio.child, "INT");
    let mut stderr = String::new();
    studio
        .child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert!(stderr.contains("warning: --no-token"), "{stderr}");
}

#[test]
fn half_sent_headers_are_cut_off_so_real_requests_get_through() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    // Few file descriptors, so the attack below would use them all if it could hold them.
    let mut prlimit = Command::new("prlimit");
    prlimit.args(["--nofile=96:96", env!("CARGO_BIN_EXE_adverb")]);
    let studio = start_with(
        prlimit,
        &["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()],
    );
    let host = studio.host().to_string();
    let token = token(&studio);
    // Slowloris: 150 connections that start a request and never finish its headers, and some
    // that send nothing at all.
    let mut held = Vec::new();
    for i in 0..150 {
        let Ok(mut s) = TcpStream::connect(&host) else {
            continue;
        };
        if i % 3 != 0 {
            let _ = s.write_all(format!("GET / HTTP/1.1\r\nHost: {host}\r\nX-a: b").as_bytes());
        }
        held.push(s);
    }
    // A real request gets through once the studio has cut them off (HEADER_TIMEOUT, 5 s),
    // while the attacker still holds every one of them open on its side.
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let answer =
            std::panic::catch_unwind(|| get(&host, &host, &format!("/?token={token}"), &[]));
        if answer.as_deref().is_ok_and(|a| a.contains("200")) {
            break;
        }
        assert!(Instant::now() < deadline, "no real request got through");
        std::thread::sleep(Duration::from_millis(200));
    }
    // And the studio closed the half-sent ones: each reads end-of-file (or a 408).
    let mut closed = 0;
    for s in &mut held {
        s.set_read_timeout(Some(Duration::from_secs(15))).unwrap();
        let mut buf = [0u8; 256];
        if matches!(s.read(&mut buf), Ok(0)) || buf.starts_with(b"HTTP/1.1 408") {
            closed += 1;
        }
    }
    assert_eq!(closed, held.len(), "every half-sent connection is closed");
}

#[test]
fn a_tab_that_never_reads_is_dropped_and_memory_stays_bounded() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    // A long motion: a million frames of one joint (8 MB a frame of signals and times).
    let motions = tmp.path().join("motions");
    std::fs::create_dir_all(&motions).unwrap();
    let mut text = String::from("time,neck\n");
    for i in 0..1_000_000 {
        text.push_str(&format!("{:.3},{}\n", f64::from(i) * 0.001, 60 + i % 60));
    }
    std::fs::write(motions.join("long.csv"), text).unwrap();
    let studio = start(&[
        "--listen",
        "127.0.0.1:0",
        "--data",
        data.to_str().unwrap(),
        "--motions",
        motions.to_str().unwrap(),
    ]);
    // A tab that reads nothing; every motion another tab opens is sent to it too.
    let mut slow = Socket::to(&studio);
    let mut fast = Socket::to(&studio);
    for _ in 0..25 {
        for name in ["long.csv", "greet"] {
            fast.send(&json!({"op": "open", "name": name}));
            fast.wait_for("the motion", |m| m["type"] == "motion" && m["name"] == name);
        }
    }
    // The studio's memory stays bounded (unbounded, the slow tab's queue holds over 400 MB).
    let rss_mb = rss_kb(&studio.child) / 1024;
    eprintln!("studio RSS with a tab that never reads: {rss_mb} MB");
    assert!(rss_mb < 320, "the studio holds {rss_mb} MB");
    // The slow tab was dropped: once it reads, its socket ends.
    let started = Instant::now();
    while slow.next().is_some() {
        assert!(started.elapsed() < Duration::from_secs(60), "still open");
    }
}

/// The resident memory of `child`, kB.
fn rss_kb(child: &Child) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap()
}

#[test]
fn the_rules_are_saved_whole_or_not_at_all_and_the_data_is_private() {
    use std::os::unix::fs::PermissionsExt as _;
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let rules = tmp.path().join("rules.toml");
    let bundled = default_rules();
    std::fs::write(&rules, bundled).unwrap();
    // A disk that takes only 1 MiB more per file: writes past it fail with EFBIG, as a full
    // disk fails with ENOSPC (SIGXFSZ ignored, so the write returns the error).
    let mut shell = Command::new("sh");
    shell.arg("-c").arg(format!(
        "trap '' XFSZ; exec prlimit --fsize={} \"$0\" \"$@\"",
        1 << 20
    ));
    shell.arg(env!("CARGO_BIN_EXE_adverb"));
    let studio = start_with(
        shell,
        &[
            "--listen",
            "127.0.0.1:0",
            "--data",
            data.to_str().unwrap(),
            "--rules",
            rules.to_str().unwrap(),
        ],
    );
    let mut tab = Socket::to(&studio);
    // Valid rules of 2 MiB (a long comment): loaded, but they cannot be written.
    let big = format!("{bundled}\n# {}\n", "x".repeat(2 << 20));
    tab.send(&json!({"op": "rules-apply", "text": big}));
    let said = tab.wait_for("the save's outcome", |m| {
        m["type"] == "rules" && !m["saved"].is_null()
    });
    let saved = said["saved"].as_str().unwrap();
    assert!(saved.contains("NOT saved"), "{saved}");
    assert_eq!(
        std::fs::read_to_string(&rules).unwrap(),
        bundled,
        "the old rules are whole"
    );
    // A small edit is saved, the old file kept beside it.
    let edited = format!("{bundled}\n# edited\n");
    tab.send(&json!({"op": "rules-apply", "text": edited}));
    let said = tab.wait_for("the second save", |m| {
        m["type"] == "rules" && m["saved"].as_str().is_some_and(|s| s.contains("saved to"))
    });
    assert!(said["saved"].as_str().unwrap().contains(".bak"), "{said}");
    assert_eq!(std::fs::read_to_string(&rules).unwrap(), edited);
    let backup = tmp.path().join("rules.toml.bak");
    assert_eq!(std::fs::read_to_string(backup).unwrap(), bundled);
    // What is saved of people is the user's alone.
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&data), 0o700, "the data folder");
    assert_eq!(mode(&data.join("memory.sqlite")), 0o600, "the memory");
}

#[test]
fn a_line_too_long_is_refused_by_the_studio_and_by_chat() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let studio = start(&["--listen", "127.0.0.1:0", "--data", data.to_str().unwrap()]);
    let mut tab = Socket::to(&studio);
    let long = "hello ".repeat(2000);
    tab.send(&json!({"op": "say", "text": long}));
    let e = tab.wait_for("the refusal", |m| m["type"] == "error");
    let message = e["message"].as_str().unwrap();
    assert!(
        message.contains("not said") && message.contains("2 KiB"),
        "{message}"
    );
    // Nothing of it reached the conversation: a new tab's log is empty.
    let mut other = Socket::to(&studio);
    let mood = other.wait_for("the welcome's mood", |m| m["type"] == "mood");
    assert_eq!(mood["log"], json!([]), "{mood}");
    drop(studio);

    let mut chat = Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args(["chat", "--data", data.to_str().unwrap()])
        .current_dir(repo())
        .env("ADVERB_CACHE_DIR", shared_cache())
        .env("ADVERB_EFFECTS_DIR", shared_cache().join("installed"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let input = format!("{long}\nQUIT\n");
    chat.stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let o = chat.wait_with_output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("not said: the line has 12000 bytes"), "{out}");
}

/// SIGTERM (a service manager's stop) and SIGHUP (a closed terminal) end the studio as Ctrl-C
/// does: the conversation's interaction closed with the chatbot's predicates, the robot sent
/// home, exit 128 + the signal.
#[test]
fn sigterm_and_sighup_end_the_studio_as_ctrl_c_does() {
    for (name, number) in [("TERM", 15), ("HUP", 1)] {
        let tmp = tempfile::tempdir().unwrap();
        let data = tmp.path().join("data");
        let sim_log = tmp.path().join("sim-log.csv");
        let studio = start(&[
            "--listen",
            "127.0.0.1:0",
            "--user",
            "bob",
            "--data",
            data.to_str().unwrap(),
            "--sim-log",
            sim_log.to_str().unwrap(),
        ]);
        let mut tab = Socket::to(&studio);
        tab.send(&json!({"op": "say", "text": "my name is bob"}));
        let memory_file = data.join("memory.sqlite");
        wait_for_turns(&memory_file, "bob", 1);
        signal(&studio.child, name);
        let mut studio = studio;
        let child = std::mem::replace(&mut studio.child, Command::new("true").spawn().unwrap());
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(128 + number), "SIG{name}: {stderr}");
        assert!(stderr.contains("session saved in"), "SIG{name}: {stderr}");
        let memory = adverb_cognition::Memory::open(&memory_file).unwrap();
        let i = memory.last_interaction("bob").unwrap().unwrap();
        assert!(i.ended.is_some(), "SIG{name}: the interaction was closed");
        let kept = memory.predicates("bob").unwrap();
        let name_kept = ("name".to_string(), "Bob".to_string());
        assert!(kept.contains(&name_kept), "SIG{name}: {kept:?}");
        let last = sim_log_rows(&sim_log).last().map(|r| r[3..].to_vec());
        assert_eq!(last, Some(khr1_home()), "SIG{name}: the robot went home");
    }
}
