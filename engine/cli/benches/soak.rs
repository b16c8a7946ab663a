//! `cargo bench --bench soak`: a long conversation, as a robot running for hours as a service
//! has one. 10,000 piped lines of every kind (sentences, `SET MOOD`, `PLAY`, `SHOW STATE`,
//! silences) through `adverb chat --no-wait` on the KHR-1 simulator (line timing on), then
//! `QUIT`. It prints turns per second, the resident memory every 1,000 turns, its peak and its
//! growth per 1,000 turns after the first 1,000 (warm-up), the person memory's size per turn,
//! whether every turn was stored, and the time from `QUIT` being answered to the process's
//! exit. A table, not a gate: the targets are checked by eye (and printed beside it).
//!
//! `cargo bench --bench soak -- --quick` runs 1,000 lines (a smoke test); `-- --lines N`, N.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Instant;

/// One of every kind of input, cycled.
const SCRIPT: &[&str] = &[
    "hello",
    "what is your name",
    "you are stupid",
    "PLAY dance",
    "",
    "you are great",
    "SET MOOD TIRED",
    "i am sad",
    "SHOW STATE",
    "nice weather today",
    "PLAY wave-right-arm",
    "SET MOOD NEUTRAL",
    "wow guess what",
    "thank you",
];

/// Resident and peak resident memory of process `pid`, MB, from /proc.
fn rss_mb(pid: u32) -> (f64, f64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<f64>().ok())
            .map_or(0.0, |kb| kb / 1024.0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let lines = match args.iter().position(|a| a == "--lines") {
        Some(i) => args[i + 1].parse().expect("--lines N"),
        None if args.iter().any(|a| a == "--quick") => 1_000,
        None => 10_000,
    };
    // What the memory keeps: the sentences (commands and silences are not turns of talk).
    let command =
        |l: &str| l.is_empty() || l.split(' ').next().is_some_and(|w| w == w.to_uppercase());
    let sentences = (0..lines)
        .filter(|&i| !command(SCRIPT[i % SCRIPT.len()]))
        .count();
    let data = tempfile::tempdir().expect("a temporary folder");
    let cache = tempfile::tempdir().expect("a temporary folder");
    let mut child = Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args(["chat", "--no-wait", "--data"])
        .arg(data.path())
        .env("ADVERB_CACHE_DIR", cache.path())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("adverb chat");
    let pid = child.id();
    let mut stdin = child.stdin.take().expect("its input");
    let writer = std::thread::spawn(move || {
        for i in 0..lines {
            if writeln!(stdin, "{}", SCRIPT[i % SCRIPT.len()]).is_err() {
                return;
            }
        }
        let _ = writeln!(stdin, "QUIT");
    });
    // Each line is echoed as `> line` before its answer: the echo counts the turns.
    let (echoes, seen) = mpsc::channel::<(usize, Instant, bool)>();
    let stdout = child.stdout.take().expect("its output");
    let reader = std::thread::spawn(move || {
        let mut states = 0;
        let mut n = 0;
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Some(input) = line.strip_prefix("> ") {
                n += 1;
                let _ = echoes.send((n, Instant::now(), input == "QUIT"));
            } else if line.starts_with("  [") {
                states += 1;
            }
        }
        states
    });

    println!(
        "soak: {lines} piped lines through `adverb chat --no-wait` (simulated KHR-1, line timing on)"
    );
    println!();
    println!("| turns | s | turns/s | RSS MB | peak MB |");
    println!("|---:|---:|---:|---:|---:|");
    let start = Instant::now();
    let mut samples = Vec::new();
    let mut quit_at = None;
    for (n, at, quit) in seen.iter() {
        if quit {
            quit_at = Some(at);
            break;
        }
        if n % 1_000 == 0 {
            let (rss, peak) = rss_mb(pid);
            let s = at.duration_since(start).as_secs_f64();
            println!(
                "| {n} | {s:.1} | {:.0} | {rss:.1} | {peak:.1} |",
                n as f64 / s
            );
            samples.push((n, rss, peak));
        }
    }
    let quit_at = quit_at.expect("the session echoed QUIT");
    let status = child.wait().expect("the session ends");
    let quit_to_exit = quit_at.elapsed();
    writer.join().expect("the writer");
    let states = reader.join().expect("the reader");
    let elapsed = quit_at.duration_since(start).as_secs_f64();

    let memory = data.path().join("memory.sqlite");
    let size = std::fs::metadata(&memory).map_or(0, |m| m.len());
    let db = rusqlite::Connection::open(&memory).expect("the person memory");
    let stored: i64 = db
        .query_row("SELECT COUNT(*) FROM turn", [], |r| r.get(0))
        .expect("its turns");
    let open: i64 = db
        .query_row(
            "SELECT COUNT(*) FROM interaction WHERE ended IS NULL",
            [],
            |r| r.get(0),
        )
        .expect("its interactions");
    // Warm-up: the first 2,000 turns (the plugins' compile and the first chains allocate; the
    // allocator hands memory back some thousands of turns later, so the RSS peaks early and
    // falls). Growth is measured from the lowest RSS after warm-up to the end: what stays.
    let after_warm_up = samples.iter().filter(|s| s.0 >= 2_000);
    let lowest = after_warm_up.min_by(|a, b| a.1.total_cmp(&b.1));
    let growth = match (lowest, samples.last()) {
        (Some(&(n0, r0, _)), Some(&(n1, r1, _))) if n1 > n0 => (r1 - r0) / ((n1 - n0) as f64 / 1e3),
        _ => 0.0,
    };
    let peak = samples.iter().map(|s| s.2).fold(0.0, f64::max);
    println!();
    println!("| measure | value | target |");
    println!("|---|---:|---|");
    println!(
        "| turns per second | {:.0} | |",
        lines as f64 / elapsed.max(1e-9)
    );
    println!("| peak resident memory | {peak:.1} MB | |");
    println!(
        "| RSS growth per 1,000 turns, from its lowest after 2,000 turns of warm-up | {growth:.2} MB | ≤ 1 MB |"
    );
    println!(
        "| person memory per turn | {:.0} bytes ({:.1} MB in all) | |",
        size as f64 / stored.max(1) as f64,
        size as f64 / 1e6
    );
    println!(
        "| turns stored / sentences said ({states} state lines) | {stored} / {sentences} | every turn stored |"
    );
    println!("| interactions left open | {open} | 0 |");
    println!(
        "| QUIT answered → exit | {:.2} s | ≤ 3 s |",
        quit_to_exit.as_secs_f64()
    );
    println!("| exit status | {status} | 0 |");
}
