//! The session on disk, so a restart loses no work: the editor (motion, its edited keys, chain,
//! selection, channel picks, the rules editor's text), its history, the uploads and the conversation's
//! motions, and the conversation's log. One folder, private to the user (0700, files 0600):
//! `session.json` and `uploads/`, every file written atomically.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::history::History;
use crate::keys::Keys;
use crate::protocol::{ChatLine, EditStage, TurnPoint};

/// What the user edits, as one value: what undo restores and the autosave keeps.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Editor {
    /// The list name of the motion on the bench.
    pub motion: Option<String>,
    pub chain: Vec<EditStage>,
    pub selected: Option<usize>,
    /// The channels plotted, per motion.
    pub picks: BTreeMap<String, Vec<String>>,
    /// The rules editor's text (applied or not).
    pub rules: String,
    /// The edited motions (their keys), by list name: the bench shows a motion as edited.
    #[serde(default)]
    pub edits: BTreeMap<String, Keys>,
    /// The preset the chain is compared with, if any (kept, but not a step of the history).
    #[serde(default)]
    pub compare: Option<String>,
}

/// A motion of the list that lives only in the session (an upload, a conversation's motion):
/// its file under `uploads/`, read again by `format` on restore.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedEntry {
    pub name: String,
    pub origin: String,
    pub format: String,
    pub file: String,
    pub chain: Option<Vec<EditStage>>,
}

/// `session.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Saved {
    pub version: u32,
    /// Seconds since the epoch.
    pub saved_at: u64,
    pub editor: Editor,
    pub history: History<Editor>,
    pub entries: Vec<SavedEntry>,
    pub log: Vec<ChatLine>,
    pub turns: Vec<TurnPoint>,
    /// The robot's mood and physical state when saved.
    #[serde(default)]
    pub mood: Option<SavedMood>,
}

/// The robot's state, as the conversation left it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedMood {
    pub emotion: String,
    pub intensity: f64,
    pub physical: String,
}

/// The format version this studio writes and reads.
pub const VERSION: u32 = 1;

/// The studio's folder in the data folder.
pub fn folder(data: &Path) -> PathBuf {
    data.join("studio")
}

fn session_file(dir: &Path) -> PathBuf {
    dir.join("session.json")
}

/// Writes `saved` (atomically: a crash mid-write leaves the last one).
pub fn write(dir: &Path, saved: &Saved) -> std::io::Result<()> {
    let text = serde_json::to_vec(saved).map_err(std::io::Error::other)?;
    write_bytes(dir, &text)
}

fn write_bytes(dir: &Path, text: &[u8]) -> std::io::Result<()> {
    adverb_limits::private_dir(dir)?;
    adverb_limits::write_atomic(&session_file(dir), text, false)
}

/// Writes saves on a thread of its own: a save flushes to disk (fsync), which can take tens of
/// milliseconds, and the session's thread answers a drag every 16. Only the newest save waiting
/// is written; [`Saver::finish`] writes the last one and waits for it.
pub struct Saver {
    tx: Option<std::sync::mpsc::Sender<Saved>>,
    errors: std::sync::mpsc::Receiver<String>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Saver {
    /// A writer of `dir`'s `session.json`.
    pub fn start(dir: PathBuf) -> Saver {
        let (tx, rx) = std::sync::mpsc::channel::<Saved>();
        let (etx, errors) = std::sync::mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("studio-autosave".into())
            .spawn(move || {
                while let Ok(mut saved) = rx.recv() {
                    // Newer saves make the older ones moot.
                    while let Ok(newer) = rx.try_recv() {
                        saved = newer;
                    }
                    let written = serde_json::to_vec(&saved)
                        .map_err(std::io::Error::other)
                        .and_then(|bytes| write_bytes(&dir, &bytes));
                    if written.is_ok() {
                        forget_unkept(&dir, &saved);
                    }
                    if let Err(e) = written {
                        let _ = etx.send(format!(
                            "the session could not be saved in {}: {e}",
                            dir.display()
                        ));
                    }
                }
            })
            .ok();
        Saver {
            tx: Some(tx),
            errors,
            thread,
        }
    }

    /// Queues `saved` to be written (serialised on the writer's thread: a long history is
    /// megabytes of JSON).
    pub fn save(&self, saved: Saved) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(saved);
        }
    }

    /// The errors of saves written since the last call.
    pub fn errors(&self) -> Vec<String> {
        self.errors.try_iter().collect()
    }

    /// Writes what is queued and waits for it; its errors.
    pub fn finish(mut self) -> Vec<String> {
        self.tx = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        self.errors()
    }
}

/// Keeps a motion's text under `uploads/`; returns the file's name there.
pub fn keep(dir: &Path, name: &str, text: &str) -> std::io::Result<String> {
    let uploads = dir.join("uploads");
    adverb_limits::private_dir(&uploads)?;
    // The list name made safe as a file name, and unique by a hash of the text.
    let safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let hash = text.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    let file = format!("{hash:016x}-{safe}");
    adverb_limits::write_atomic(&uploads.join(&file), text.as_bytes(), false)?;
    Ok(file)
}

/// Deletes the kept motions `saved` no longer lists (an upload replaced by one of its name).
/// A file written since `saved` was taken is left for the next save to list.
fn forget_unkept(dir: &Path, saved: &Saved) {
    let Ok(files) = std::fs::read_dir(dir.join("uploads")) else {
        return;
    };
    let taken = std::time::UNIX_EPOCH + std::time::Duration::from_secs(saved.saved_at);
    for file in files.flatten() {
        let name = file.file_name().to_string_lossy().into_owned();
        let listed = saved.entries.iter().any(|e| e.file == name);
        let older = file
            .metadata()
            .and_then(|m| m.modified())
            .is_ok_and(|t| t < taken);
        if !listed && older && !name.starts_with('.') {
            let _ = std::fs::remove_file(file.path());
        }
    }
}

/// The text of a kept motion.
pub fn kept(dir: &Path, file: &str) -> Result<String, String> {
    if file.contains('/') || file.starts_with('.') {
        return Err(format!("{file}: not a file of the session"));
    }
    let path = dir.join("uploads").join(file);
    adverb_limits::read_text(&path).map_err(|e| format!("{}: {e}", path.display()))
}

/// The saved session, if there is one. One that cannot be read is moved aside (kept, never
/// deleted) and the error says where.
pub fn read(dir: &Path) -> Result<Option<Saved>, String> {
    let path = session_file(dir);
    if !path.exists() {
        return Ok(None);
    }
    let parsed = adverb_limits::read_text(&path)
        .map_err(|e| e.to_string())
        .and_then(|t| serde_json::from_str::<Saved>(&t).map_err(|e| e.to_string()))
        .and_then(|s| {
            if s.version == VERSION {
                Ok(s)
            } else {
                Err(format!(
                    "format version {} (this studio reads {VERSION})",
                    s.version
                ))
            }
        });
    match parsed {
        Ok(s) => Ok(Some(s)),
        Err(e) => {
            let aside = dir.join(format!("session.json.unreadable-{}", now()));
            let _ = std::fs::rename(&path, &aside);
            Err(format!(
                "{}: {e}; it is kept as {} and the studio starts afresh",
                path.display(),
                aside.display()
            ))
        }
    }
}

/// Seconds since the epoch.
pub fn now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_session_is_written_private_and_read_back() {
        use std::os::unix::fs::PermissionsExt as _;
        let tmp = tempfile::tempdir().unwrap();
        let dir = folder(tmp.path());
        let saved = Saved {
            version: VERSION,
            saved_at: 1,
            editor: Editor {
                motion: Some("greet".into()),
                ..Editor::default()
            },
            history: History::default(),
            entries: Vec::new(),
            log: Vec::new(),
            turns: Vec::new(),
            mood: None,
        };
        write(&dir, &saved).unwrap();
        assert_eq!(read(&dir).unwrap(), Some(saved));
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&dir), 0o700);
        assert_eq!(mode(&dir.join("session.json")), 0o600);
        let file = keep(&dir, "my walk.scr", "pos set 90\n").unwrap();
        assert_eq!(kept(&dir, &file).unwrap(), "pos set 90\n");
        assert!(kept(&dir, "../session.json").is_err());
    }

    #[test]
    fn an_unreadable_session_is_kept_aside() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = folder(tmp.path());
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("session.json"), "{ not json").unwrap();
        let e = read(&dir).unwrap_err();
        assert!(e.contains("starts afresh"), "{e}");
        assert!(read(&dir).unwrap().is_none());
        let aside = std::fs::read_dir(&dir).unwrap().flatten().any(|f| {
            f.file_name()
                .to_string_lossy()
                .starts_with("session.json.unreadable")
        });
        assert!(aside);
    }
}
