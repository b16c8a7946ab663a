//! Shared by the engine crates' build scripts (each includes it with `#[path]`): writes the
//! `bundled.rs` that a crate `include!`s, embedding its data files as `(file name, text)`.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

/// The repository's top folder, from a crate at `engine/<crate>`.
pub fn repo_root() -> PathBuf {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("run by cargo"));
    manifest
        .ancestors()
        .nth(2)
        .expect("engine/<crate>")
        .to_path_buf()
}

/// The `*.<ext>` files directly in `dir`, sorted, each watched for changes. The folder is not:
/// cargo watches a folder with all its subfolders, and `effect-specs/` holds the specs while its
/// `aiml/` and `rules/` belong to other crates, so a caller watches a folder itself where that
/// is right (see [`watch`]).
pub fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = fs::read_dir(dir)
        .map(|entries| entries.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.retain(|p| p.is_file() && p.extension().is_some_and(|e| e == ext));
    files.sort();
    for file in &files {
        println!("cargo:rerun-if-changed={}", file.display());
    }
    files
}

/// Reruns the build script when anything under `path` changes (files added or removed too).
pub fn watch(path: &Path) {
    println!("cargo:rerun-if-changed={}", path.display());
}

/// Appends `pub static NAME: &[(&str, &str)]` embedding every `*.<ext>` file in `dir`.
pub fn texts(code: &mut String, name: &str, doc: &str, dir: &Path, ext: &str) {
    writeln!(code, "/// {doc}: (file name, text).").unwrap();
    writeln!(code, "pub static {name}: &[(&str, &str)] = &[").unwrap();
    for path in files(dir, ext) {
        let file = path.file_name().unwrap().to_string_lossy().to_string();
        writeln!(
            code,
            "    ({file:?}, include_str!({:?})),",
            path.display().to_string()
        )
        .unwrap();
    }
    code.push_str("];\n");
}

/// Writes `code` to `$OUT_DIR/bundled.rs`.
pub fn write(code: &str) {
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("run by cargo"));
    fs::write(out_dir.join("bundled.rs"), code).expect("OUT_DIR is writable");
}
