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
