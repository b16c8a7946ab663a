//! Shared helpers for the integration tests.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use adverb_core::effects::{Effects, LoadOptions};
use adverb_core::host::HostOptions;
use adverb_motion::{Channel, Motion};

/// The repository's top folder.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .unwrap()
        .to_path_buf()
}

/// `tests/fixtures`: the real data the tests read (sources and licenses in its `SOURCES.md`).
pub fn fixtures() -> PathBuf {
    repo().join("tests").join("fixtures")
}

/// The bundled interaction rules' text (`default.toml`).
pub fn default_rules() -> &'static str {
    adverb_cognition::bundled::RULES
        .iter()
        .find(|(f, _)| *f == "default.toml")
        .expect("the bundled rules")
        .1
}

/// A compile cache shared by every test in this run (tests that check the cache itself make
/// their own), so each plugin is compiled once per run, not once per test.
pub fn shared_cache() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| tempfile::tempdir().unwrap()).path()
}

/// The bundled effects plus the hostile fixture, loaded once for the whole run.
pub fn effects_with_fixtures() -> &'static Effects {
    static EFFECTS: OnceLock<Effects> = OnceLock::new();
    EFFECTS.get_or_init(|| {
        let options = LoadOptions {
            spec_dirs: vec![repo().join("tests/fixtures/specs")],
            host: HostOptions {
                cache_dir: Some(shared_cache().to_path_buf()),
                ..HostOptions::default()
            },
            ..LoadOptions::default()
        };
        let (effects, errors) = Effects::load(&options);
        assert!(errors.is_empty(), "load errors: {errors:?}");
        effects
    })
}

/// A small two-channel motion.
pub fn small_motion() -> Motion {
    Motion {
        rate_hz: 20.0,
        channels: vec![
            Channel::new("right_elbow", vec![90.0, 60.0, 20.0, 60.0, 90.0]),
            Channel::new("neck", vec![90.0, 85.0, 80.0, 85.0, 90.0]),
        ],
        speed: Some(vec![4, 3, 2, 3, 4]),
        durations: None,
    }
}

/// Runs the `adverb` binary from the repository's top folder, with this run's compile cache.
pub fn adverb(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args(args)
        .current_dir(repo())
        .env("ADVERB_CACHE_DIR", shared_cache())
        // Installed effects of the user running the tests stay out of them.
        .env("ADVERB_EFFECTS_DIR", shared_cache().join("installed"))
        .output()
        .unwrap()
}

/// Starts `adverb sim ARGS`; returns it with the pseudo-terminal path it prints first.
pub fn start_sim(args: &[&str]) -> (std::process::Child, String) {
    use std::io::{BufRead, BufReader};
    let mut sim = std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
        .arg("sim")
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut path = String::new();
    BufReader::new(sim.stdout.take().unwrap())
        .read_line(&mut path)
        .unwrap();
    let path = path.trim().to_string();
    assert!(path.starts_with("/dev/"), "{path}");
    (sim, path)
}

/// Sends `child` SIGINT, as Ctrl-C does.
pub fn interrupt(child: &std::process::Child) {
    signal(child, "INT");
}

/// Sends `child` the signal `name` (`INT`, `TERM`, `HUP`, …).
pub fn signal(child: &std::process::Child, name: &str) {
    let status = std::process::Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// Starts `adverb ARGS` from the repository's top folder, with this run's compile cache and its
/// input, output and errors piped (for sessions fed line by line).
pub fn spawn_adverb(args: &[&str]) -> std::process::Child {
    use std::process::Stdio;
    std::process::Command::new(env!("CARGO_BIN_EXE_adverb"))
        .args(args)
        .current_dir(repo())
        .env("ADVERB_CACHE_DIR", shared_cache())
        // Installed effects of the user running the tests stay out of them.
        .env("ADVERB_EFFECTS_DIR", shared_cache().join("installed"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The rows of a simulator log (`time_s,speed,reached_s,p0..pN`), as numbers.
pub fn sim_log_rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

/// The KHR-1's home pose, every slot, as a simulator log row has it after its first three
/// columns.
pub fn khr1_home() -> Vec<f64> {
    adverb_motion::robot::RobotProfile::khr1()
        .home
        .iter()
        .map(|&h| f64::from(h))
        .collect()
}

/// Waits (a generous minute at most) until `person`'s last interaction in `memory_file` has
/// `turns` turns.
pub fn wait_for_turns(memory_file: &Path, person: &str, turns: i64) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while adverb_cognition::Memory::open(memory_file)
        .ok()
        .and_then(|m| m.last_interaction(person).ok().flatten())
        .is_none_or(|i| i.turns < turns)
    {
        assert!(
            std::time::Instant::now() < deadline,
            "{turns} turns of {person} not recorded"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

/// A child's output read as it comes, on a thread of its own, so a test can wait for a line
/// instead of sleeping a guessed time.
pub struct Output {
    text: std::sync::Arc<std::sync::Mutex<String>>,
    reader: std::thread::JoinHandle<()>,
}

impl Output {
    /// Starts reading `from` (a child's stdout or stderr).
    pub fn read(mut from: impl std::io::Read + Send + 'static) -> Output {
        let text = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
        let into = std::sync::Arc::clone(&text);
        let reader = std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = from.read(&mut buf) {
                if n == 0 {
                    break;
                }
                into.lock()
                    .unwrap()
                    .push_str(&String::from_utf8_lossy(&buf[..n]));
            }
        });
        Output { text, reader }
    }

    /// Waits until `needle` has been printed `times` times in all, for up to `seconds`.
    pub fn wait_for(&self, needle: &str, times: usize, seconds: u64) {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(seconds);
        loop {
            let text = self.text.lock().unwrap().clone();
            if text.matches(needle).count() >= times {
                return;
            }
            assert!(
                std::time::Instant::now() < deadline,
                "no {needle:?} ({times} times) within {seconds} s:\n{text}"
            );
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }

    /// Everything, once the child has closed it.
    pub fn finish(self) -> String {
        self.reader.join().unwrap();
        std::sync::Arc::try_unwrap(self.text)
            .unwrap()
            .into_inner()
            .unwrap()
    }
}

/// A bundled effect's spec and plugin bytes, by id.
pub fn bundled_plugin(id: &str) -> (adverb_core::spec::EffectSpec, &'static [u8]) {
    let (file, text) = adverb_core::bundled::SPECS
        .iter()
        .find(|(f, _)| *f == format!("{id}.toml"))
        .unwrap();
    let spec = adverb_core::spec::EffectSpec::parse(text, Path::new(file)).unwrap();
    let wasm = adverb_core::bundled::PLUGINS
        .iter()
        .find(|(f, _)| *f == format!("{id}.wasm"))
        .unwrap()
        .1;
    (spec, wasm)
}
