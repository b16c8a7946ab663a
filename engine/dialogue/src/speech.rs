//! Speech output: espeak-ng (a WAV, then played with aplay or paplay when there is one),
//! speech-dispatcher (`spd-say`), or none. Every subprocess is bounded by a timeout: on a
//! machine without a sound card `spd-say -w` can hang, and speech must never stall the robot.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Which speech program to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// `espeak-ng -w out.wav TEXT`, then `aplay`/`paplay` if found.
    Espeak,
    /// `spd-say -w TEXT` (speech-dispatcher).
    Spd,
    /// Silence.
    None,
}

impl Backend {
    /// Every backend, in the order help text lists them.
    pub const ALL: [Backend; 3] = [Backend::Espeak, Backend::Spd, Backend::None];

    /// The name a user types (`--speak espeak`).
    pub fn name(self) -> &'static str {
        match self {
            Backend::Espeak => "espeak",
            Backend::Spd => "spd",
            Backend::None => "none",
        }
    }

    /// One line saying what it runs.
    pub fn summary(self) -> &'static str {
        match self {
            Backend::Espeak => "`espeak-ng -w out.wav TEXT`, then `aplay`/`paplay` if found",
            Backend::Spd => "`spd-say -w TEXT` (speech-dispatcher)",
            Backend::None => "Silence",
        }
    }
}

/// Why speaking failed.
#[derive(Debug, thiserror::Error)]
pub enum SpeechError {
    /// The program is not installed (or could not start).
    #[error("{program} could not start ({source}); install it or use --speak none")]
    Missing {
        program: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// It ran past its time and was killed.
    #[error("{program} did not finish within {:.1} s and was stopped", timeout.as_secs_f64())]
    Timeout {
        program: &'static str,
        timeout: Duration,
    },
    /// It failed.
    #[error("{program} failed ({status})")]
    Failed {
        program: &'static str,
        status: std::process::ExitStatus,
    },
    /// The WAV it wrote is unreadable.
    #[error("{path}: not a WAV file espeak-ng would write ({why})")]
    BadWav { path: String, why: String },
}

/// A speaker: a backend, a timeout per subprocess, and where WAVs go.
#[derive(Debug, Clone)]
pub struct Speaker {
    pub backend: Backend,
    pub timeout: Duration,
    /// The folder espeak-ng's WAVs are written to.
    pub wav_dir: PathBuf,
}

fn run(program: &'static str, cmd: &mut Command, timeout: Duration) -> Result<(), SpeechError> {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|source| SpeechError::Missing { program, source })?;
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(status)) if status.success() => return Ok(()),
            Ok(Some(status)) => return Err(SpeechError::Failed { program, status }),
            Ok(None) if start.elapsed() >= timeout => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(SpeechError::Timeout { program, timeout });
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(10)),
            Err(source) => return Err(SpeechError::Missing { program, source }),
        }
    }
}

/// The duration of a PCM WAV file, from its header.
pub fn wav_duration(path: &Path) -> Result<Duration, SpeechError> {
    let bad = |why: &str| SpeechError::BadWav {
        path: path.display().to_string(),
        why: why.into(),
    };
    let bytes = std::fs::read(path).map_err(|e| bad(&e.to_string()))?;
    if bytes.len() < 12 || &bytes[0..4] != b"RIFF" || &bytes[8..12] != b"WAVE" {
        return Err(bad("no RIFF/WAVE header"));
    }
    let u32_at =
        |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    let (mut byte_rate, mut data) = (None, None);
    let mut i = 12;
    while i + 8 <= bytes.len() {
        let size = u32_at(i + 4) as usize;
        match &bytes[i..i + 4] {
            b"fmt " if i + 20 <= bytes.len() => byte_rate = Some(u32_at(i + 16)),
            // espeak-ng writing to a file leaves the data size as written, or 0x7fffffff when
            // it streamed: use what is really there.
            b"data" => data = Some(size.min(bytes.len() - (i + 8))),
            _ => {}
        }
        i += 8 + size + (size & 1);
        if data.is_some() {
            break;
        }
    }
    match (byte_rate, data) {
        (Some(r), Some(d)) if r > 0 => Ok(Duration::from_secs_f64(d as f64 / f64::from(r))),
        _ => Err(bad("no fmt or data chunk")),
    }
}

impl Speaker {
    /// A speaker with a 10 s timeout, writing WAVs to the system's temporary folder.
    pub fn new(backend: Backend) -> Speaker {
        Speaker {
            backend,
            timeout: Duration::from_secs(10),
            wav_dir: std::env::temp_dir(),
        }
    }

    /// Writes `text` as speech to `wav` with espeak-ng; returns its duration.
    pub fn synthesize(&self, text: &str, wav: &Path) -> Result<Duration, SpeechError> {
        run(
            "espeak-ng",
            Command::new("espeak-ng")
                .arg("-w")
                .arg(wav)
                .arg("--")
                .arg(text),
            self.timeout,
        )?;
        wav_duration(wav)
    }

    /// Says `text`. With espeak-ng, returns the WAV written (played too, when a player exists;
    /// a machine without sound still gets the file).
    pub fn say(&self, text: &str) -> Result<Option<PathBuf>, SpeechError> {
        if text.trim().is_empty() {
            return Ok(None);
        }
        match self.backend {
            Backend::None => Ok(None),
            Backend::Spd => {
                run(
                    "spd-say",
                    Command::new("spd-say").arg("-w").arg("--").arg(text),
                    self.timeout,
                )?;
                Ok(None)
            }
            Backend::Espeak => {
                let wav = self
                    .wav_dir
                    .join(format!("adverb-speech-{}.wav", std::process::id()));
                self.synthesize(text, &wav)?;
                // No player, or no sound card: the WAV is still there.
                for (player, args) in [("aplay", &["-q"][..]), ("paplay", &[][..])] {
                    if run(
                        player,
                        Command::new(player).args(args).arg(&wav),
                        self.timeout,
                    )
                    .is_ok()
                    {
                        break;
                    }
                }
                Ok(Some(wav))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn none_is_silent_and_a_missing_program_says_so() {
        assert_eq!(Speaker::new(Backend::None).say("hello").unwrap(), None);
        let e = run(
            "adverb-no-such-program",
            &mut Command::new("adverb-no-such-program"),
            Duration::from_secs(1),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("adverb-no-such-program could not start"), "{e}");
    }

    #[test]
    fn a_hanging_program_is_stopped_at_the_timeout() {
        let t = Instant::now();
        let e = run(
            "sleep",
            Command::new("sleep").arg("10"),
            Duration::from_millis(200),
        )
        .unwrap_err();
        assert!(matches!(e, SpeechError::Timeout { .. }), "{e}");
        assert!(t.elapsed() < Duration::from_secs(5));
    }

    #[test]
    fn wav_headers_give_the_duration() {
        // 8 kHz, 16-bit mono: 16000 bytes a second; 8000 data bytes = 0.5 s.
        let mut wav = b"RIFF\0\0\0\0WAVEfmt ".to_vec();
        wav.extend(16u32.to_le_bytes());
        wav.extend(1u16.to_le_bytes());
        wav.extend(1u16.to_le_bytes());
        wav.extend(8000u32.to_le_bytes());
        wav.extend(16000u32.to_le_bytes());
        wav.extend(2u16.to_le_bytes());
        wav.extend(16u16.to_le_bytes());
        wav.extend(b"data");
        wav.extend(8000u32.to_le_bytes());
        wav.extend(vec![0u8; 8000]);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.wav");
        std::fs::write(&p, &wav).unwrap();
        assert_eq!(wav_duration(&p).unwrap(), Duration::from_millis(500));
        std::fs::write(&p, b"not a wav").unwrap();
        assert!(wav_duration(&p).is_err());
    }
}
