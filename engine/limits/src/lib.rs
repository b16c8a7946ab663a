//! The bounds adverb holds every input to, in one place (`docs/ERROR_HANDLING.md` lists them),
//! and reading files and folders within them.
//!
//! Every reader of a user's file goes through [`read`] or [`read_text`]: only a regular file is
//! opened (a FIFO would block forever, `/dev/zero` never ends, a folder is not a file), and no
//! more than its limit is read. [`walk`] lists a folder tree without following a symlink loop.

use std::collections::HashSet;
use std::io::Read as _;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

/// Frame rates a motion may have, Hz. Outside it a frame period overflows a clock or rounds
/// to nothing; real motions are 1 to 1000 Hz.
pub const RATE_HZ: RangeInclusive<f64> = 0.01..=10_000.0;

/// How long one frame of a motion may last, seconds: the periods of [`RATE_HZ`]. An RCB-1
/// keyframe takes at most about 3 s (180° at the slowest speed).
pub const FRAME_S: RangeInclusive<f64> = 1e-4..=100.0;

/// Samples (channels × frames) one motion may hold: 256 MiB of `f32`.
pub const MAX_SAMPLES: usize = 64 << 20;

/// The largest motion, spec, rules, chain, profile or AIML file read, bytes.
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// The largest file the studio page may upload (a motion, a chain, a rules file), bytes.
pub const MAX_UPLOAD_BYTES: usize = 16 << 20;

/// The largest plugin (`.wasm`) or compiled plugin (`.cwasm`) read, bytes.
pub const MAX_WASM_BYTES: u64 = 64 << 20;

/// The largest compiled plugin read from the compile cache, bytes.
pub const MAX_COMPILED_BYTES: u64 = 256 << 20;

/// How deep XML elements and BVH joints may nest.
pub const MAX_NESTING: usize = 200;

/// Matching steps one input sentence may take, its `<srai>` matches included (each step a graph
/// node tried at an input position). With failed states remembered a match takes far fewer;
/// this only bounds a pathological graph and input (about 20 ms).
pub const MAX_MATCH_STEPS: usize = 1_000_000;

/// `<srai>` calls one input sentence may make, however they branch.
pub const MAX_SRAI_CALLS: usize = 1_000;

/// The longest text a template (or any part of it, such as a `<set>` value) may produce, bytes.
pub const MAX_REPLY_BYTES: usize = 16 << 10;

/// The longest line one may say to the robot (`chat`, the studio), bytes: a sentence or ten,
/// far past any real one, and few enough that a log of them stays small.
pub const MAX_CHAT_LINE_BYTES: usize = 2 << 10;

/// How many lines of the conversation the studio keeps to show a new tab.
pub const MAX_SHOWN_LINES: usize = 200;

/// Why a file was not read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// It does not exist or cannot be opened or read.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// It is a folder, a FIFO, a device or a socket, not a regular file.
    #[error("not a regular file (a {0})")]
    NotAFile(&'static str),
    /// It is larger than its limit.
    #[error("larger than the {} MiB limit", limit >> 20)]
    TooLarge {
        /// The limit, bytes.
        limit: u64,
    },
    /// It is not UTF-8 text.
    #[error("not UTF-8 text")]
    NotText,
}

/// The bytes of the regular file at `path` (symlinks followed), at most `limit` of them.
pub fn read(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let kind = std::fs::metadata(path)?.file_type();
    if !kind.is_file() {
        return Err(ReadError::NotAFile(kind_name(&kind)));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge { limit });
    }
    Ok(bytes)
}

/// The text of the regular file at `path`, at most [`MAX_TEXT_BYTES`], without a leading
/// UTF-8 byte-order mark (which would otherwise become part of the first name in the file).
pub fn read_text(path: &Path) -> Result<String, ReadError> {
    let bytes = read(path, MAX_TEXT_BYTES)?;
    let text = String::from_utf8(bytes).map_err(|_| ReadError::NotText)?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

fn kind_name(kind: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    if kind.is_dir() {
        "folder"
    } else if kind.is_fifo() {
        "FIFO"
    } else if kind.is_char_device() || kind.is_block_device() {
        "device"
    } else if kind.is_socket() {
        "socket"
    } else {
        "special file"
    }
}

/// Writes `bytes` to `path` so that a reader sees the old file or the new one, never a part:
/// into a temporary file beside it, flushed to disk, then renamed over it (and the folder
/// flushed). With `backup`, the old file is kept as `path` + `.bak` first. On any error (a
/// full disk, say) `path` is as it was. The new file is private to the user (0600).
pub fn write_atomic(path: &Path, bytes: &[u8], backup: bool) -> std::io::Result<()> {
    use std::io::Write as _;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "no file name"))?;
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(name);
    temp_name.push(format!(".{}.tmp", std::process::id()));
    let temp = dir.join(temp_name);
    let written = (|| {
        let mut file = private_file(&temp, true)?;
        file.write_all(bytes)?;
        file.sync_all()
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&temp);
        return Err(e);
    }
    if backup && std::fs::symlink_metadata(path).is_ok_and(|m| m.is_file()) {
        let mut bak = path.as_os_str().to_owned();
        bak.push(".bak");
        let kept = std::fs::copy(path, &bak).and_then(|_| std::fs::File::open(&bak)?.sync_all());
        if let Err(e) = kept {
            let _ = std::fs::remove_file(&temp);
            return Err(e);
        }
    }
    if let Err(e) = std::fs::rename(&temp, path) {
        let _ = std::fs::remove_file(&temp);
        return Err(e);
    }
    std::fs::File::open(dir)?.sync_all()
}

/// The longest name a user may save a thing under (a motion, a posture, a chain preset).
pub const MAX_NAME_CHARS: usize = 64;

/// Whether `name` is a plain name to save a thing under in the data folder: a file name with
/// no path, not hidden, nothing a shell or a URL would have to quote (letters, digits, `-`, `_`
/// and `.`, at most [`MAX_NAME_CHARS`], not starting with `.`); else why not.
pub fn plain_name(name: &str) -> Result<(), &'static str> {
    if name.is_empty() {
        Err("it is empty")
    } else if name.chars().count() > MAX_NAME_CHARS {
        Err("it is too long")
    } else if name.starts_with('.') {
        Err("it starts with `.`")
    } else if !name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
    {
        Err("it holds a character other than these")
    } else {
        Ok(())
    }
}

/// The data folder a command's `--data DIR` chose, for this process ([`set_data_dir`]).
static DATA_DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// Makes `dir` the data folder for the rest of the process (a command's `--data DIR`), so
/// what reads it without being told (saved motions by name) reads the folder the command
/// names. The first call wins.
pub fn set_data_dir(dir: PathBuf) {
    let _ = DATA_DIR.set(dir);
}

/// Where adverb keeps what it learns and what the user saves (person memory, enrolled faces,
/// installed effects, saved motions and chain presets): the folder [`set_data_dir`] chose, else
/// `$ADVERB_DATA_DIR`, else `$XDG_DATA_HOME/adverb`, else `~/.local/share/adverb` — never inside
/// a checkout.
pub fn data_dir() -> PathBuf {
    if let Some(dir) = DATA_DIR.get() {
        return dir.clone();
    }
    if let Some(dir) = std::env::var_os("ADVERB_DATA_DIR") {
        return dir.into();
    }
    if let Some(dir) = std::env::var_os("XDG_DATA_HOME") {
        return PathBuf::from(dir).join("adverb");
    }
    match std::env::var_os("HOME") {
        Some(h) => PathBuf::from(h).join(".local/share/adverb"),
        None => PathBuf::from("adverb-data"),
    }
}

/// Opens `path` for writing, created private to the user (0600) if it is new; with `truncate`,
/// emptied. An existing file keeps its content (unless truncated) and is made 0600 too.
pub fn private_file(path: &Path, truncate: bool) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::{OpenOptionsExt as _, PermissionsExt as _};
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(truncate)
        .mode(0o600)
        .open(path)?;
    file.set_permissions(std::fs::Permissions::from_mode(0o600))?;
    Ok(file)
}

/// Creates the folder `dir` (and its parents) private to the user (0700). A folder that is
/// already there is left as it is: it may be one the user chose to share.
pub fn private_dir(dir: &Path) -> std::io::Result<()> {
    use std::os::unix::fs::DirBuilderExt as _;
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
}

/// Every folder under `root` (itself included) and every regular file in them, sorted. A
/// folder reached twice (through a symlink to one of its ancestors, say) is listed once, so a
/// loop ends.
pub fn walk(root: &Path) -> std::io::Result<(Vec<PathBuf>, Vec<PathBuf>)> {
    let mut seen = HashSet::new();
    let (mut dirs, mut files) = (Vec::new(), Vec::new());
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let real = std::fs::canonicalize(&dir)?;
        if !seen.insert(real) {
            continue;
        }
        for entry in std::fs::read_dir(&dir)? {
            let path = entry?.path();
            match std::fs::metadata(&path) {
                Ok(m) if m.is_dir() => stack.push(path),
                Ok(m) if m.is_file() => files.push(path),
                // Broken links, FIFOs, devices: not ours to read.
                _ => {}
            }
        }
        dirs.push(dir);
    }
    dirs.sort();
    files.sort();
    Ok((dirs, files))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_within_the_limit_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.toml");
        std::fs::write(&file, "\u{feff}x = 1\n").unwrap();
        assert_eq!(read_text(&file).unwrap(), "x = 1\n");
        assert!(matches!(
            read(&file, 3),
            Err(ReadError::TooLarge { limit: 3 })
        ));
        assert!(matches!(
            read(dir.path(), 10),
            Err(ReadError::NotAFile("folder"))
        ));
        let zero = read(Path::new("/dev/zero"), 10);
        assert!(
            matches!(zero, Err(ReadError::NotAFile("device"))),
            "{zero:?}"
        );
        let fifo = dir.path().join("f.toml");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        assert!(matches!(read(&fifo, 10), Err(ReadError::NotAFile("FIFO"))));
        assert!(matches!(
            read(&dir.path().join("none"), 10),
            Err(ReadError::Io(_))
        ));
    }

    #[test]
    fn an_atomic_write_keeps_the_old_file_as_a_backup_and_is_private() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("rules.toml");
        std::fs::write(&file, "old").unwrap();
        write_atomic(&file, b"new", true).unwrap();
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "new");
        assert_eq!(
            std::fs::read_to_string(dir.path().join("rules.toml.bak")).unwrap(),
            "old"
        );
        let mode = std::fs::metadata(&file).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600);
        // Nothing else is left in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        // A write that cannot happen (the folder is gone) leaves no file behind.
        let gone = dir.path().join("none/x.toml");
        assert!(write_atomic(&gone, b"x", true).is_err());
    }

    #[test]
    fn a_symlink_loop_is_walked_once() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        std::fs::write(dir.path().join("sub/x.aiml"), "").unwrap();
        std::os::unix::fs::symlink(".", dir.path().join("sub/again")).unwrap();
        std::os::unix::fs::symlink("..", dir.path().join("sub/up")).unwrap();
        let (dirs, files) = walk(dir.path()).unwrap();
        assert_eq!(dirs.len(), 2, "{dirs:?}");
        assert_eq!(files, vec![dir.path().join("sub/x.aiml")]);
    }
}
