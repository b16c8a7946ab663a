//! The compile cache folder, opened so that nobody else can swap what adverb reads.
//!
//! A cached artifact is native code that adverb runs, so the folder is part of the trust
//! boundary. Checking a path and then opening files by that path leaves a window: another user
//! who may rename entries in any folder above the cache can swap the cache folder (or a parent)
//! for one of their own between the check and the open. So the folder is opened once, one path
//! component at a time from `/`, without following links, and each folder on the way is checked
//! on the handle just opened (`fstat`): the folders above must be root's or this user's and
//! writable by nobody else unless sticky (`/tmp`), the cache folder itself this user's and
//! private. Files are then opened relative to the held handle, again without following links,
//! and checked on their own handle; a swap after the open changes nothing adverb reads.

use std::fs::File;
use std::io::{self, Read as _, Write as _};
use std::os::fd::OwnedFd;
use std::path::{Component, Path, PathBuf};

use rustix::fs::{self as fs, FileType, Mode, OFlags};

/// A cache folder checked and held open.
#[derive(Debug)]
pub(crate) struct CacheDir {
    dir: OwnedFd,
    me: u32,
}

impl CacheDir {
    /// Makes `path` (private to this user where it is new) and opens it; the error says which
    /// folder on the way is not safe, and why.
    pub(crate) fn open(path: &Path) -> Result<CacheDir, String> {
        use std::os::unix::fs::DirBuilderExt as _;
        std::fs::DirBuilder::new()
            .recursive(true)
            .mode(0o700)
            .create(path)
            .map_err(|e| e.to_string())?;
        // Links in the path the user gave (a home folder elsewhere) are theirs; they are
        // resolved once here, and the walk below refuses any link that appears after.
        let path = std::fs::canonicalize(path).map_err(|e| e.to_string())?;
        let me = rustix::process::getuid().as_raw();
        let flags = OFlags::RDONLY | OFlags::DIRECTORY | OFlags::NOFOLLOW | OFlags::CLOEXEC;
        let mut dir = fs::open("/", flags, Mode::empty()).map_err(|e| format!("/: {e}"))?;
        let mut walked = PathBuf::from("/");
        let names: Vec<_> = path
            .components()
            .filter_map(|c| match c {
                Component::Normal(name) => Some(name.to_owned()),
                _ => None,
            })
            .collect();
        check_above(&dir, &walked, me)?;
        for (i, name) in names.iter().enumerate() {
            walked.push(name);
            dir = fs::openat(&dir, name.as_os_str(), flags, Mode::empty()).map_err(|e| {
                format!(
                    "{} changed while it was opened ({e}): not a folder, or a link",
                    walked.display()
                )
            })?;
            if i + 1 < names.len() {
                check_above(&dir, &walked, me)?;
            }
        }
        let stat = fs::fstat(&dir).map_err(|e| e.to_string())?;
        if stat.st_uid != me {
            return Err(format!(
                "owned by user {}, not by this user ({me})",
                stat.st_uid
            ));
        }
        let mode = stat.st_mode & 0o777;
        if mode & 0o022 != 0 {
            return Err(format!(
                "others may write it (mode {mode:o}); make it private with `chmod go-w`"
            ));
        }
        Ok(CacheDir { dir, me })
    }

    /// The bytes of `name` in the folder, if it is a regular file of this user's of at most
    /// `max` bytes. What cannot be read is `None`: the plugin is compiled instead.
    pub(crate) fn read(&self, name: &str, max: u64) -> Option<Vec<u8>> {
        let flags = OFlags::RDONLY | OFlags::NOFOLLOW | OFlags::CLOEXEC | OFlags::NONBLOCK;
        let fd = fs::openat(&self.dir, name, flags, Mode::empty()).ok()?;
        let stat = fs::fstat(&fd).ok()?;
        let regular = FileType::from_raw_mode(stat.st_mode) == FileType::RegularFile;
        if !regular || stat.st_uid != self.me || stat.st_size as u64 > max {
            return None;
        }
        let mut bytes = Vec::with_capacity(stat.st_size as usize);
        File::from(fd).take(max + 1).read_to_end(&mut bytes).ok()?;
        (bytes.len() as u64 <= max).then_some(bytes)
    }

    /// Writes `bytes` as `name`: into a new private file beside it, then renamed over it, so a
    /// reader sees the old file or the new one, never half of one.
    pub(crate) fn write(&self, name: &str, bytes: &[u8]) -> io::Result<()> {
        let tmp = format!(".{name}.{}", std::process::id());
        let flags =
            OFlags::WRONLY | OFlags::CREATE | OFlags::TRUNC | OFlags::NOFOLLOW | OFlags::CLOEXEC;
        let fd = fs::openat(&self.dir, tmp.as_str(), flags, Mode::from_raw_mode(0o600))?;
        let written = File::from(fd)
            .write_all(bytes)
            .and_then(|()| Ok(fs::renameat(&self.dir, tmp.as_str(), &self.dir, name)?));
        if written.is_err() {
            let _ = fs::unlinkat(&self.dir, tmp.as_str(), fs::AtFlags::empty());
        }
        written
    }
}

/// A folder above the cache: whoever may rename its entries could swap the cache.
fn check_above(dir: &OwnedFd, path: &Path, me: u32) -> Result<(), String> {
    let stat = fs::fstat(dir).map_err(|e| format!("{}: {e}", path.display()))?;
    let mode = stat.st_mode & 0o7777;
    let owner_ok = stat.st_uid == 0 || stat.st_uid == me;
    let sticky = mode & 0o1000 != 0;
    if !owner_ok {
        return Err(format!(
            "the folder above it, {}, belongs to user {}, who could swap the cache for one of \
             their own; use a cache folder under your own (ADVERB_CACHE_DIR)",
            path.display(),
            stat.st_uid
        ));
    }
    if mode & 0o022 != 0 && !sticky {
        return Err(format!(
            "others may write the folder above it, {} (mode {:o}, not sticky), and could swap \
             the cache for one of their own; use a cache folder under a private one \
             (ADVERB_CACHE_DIR) or `chmod go-w` it",
            path.display(),
            mode & 0o777
        ));
    }
    Ok(())
}
