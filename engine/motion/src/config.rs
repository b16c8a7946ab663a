//! Errors and parsing shared by adverb's TOML files: effect specs, chains, robot profiles and
//! golden cases. Every error names the file and, where it can, the line and the key.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

/// An error in one of adverb's TOML files.
#[derive(Debug, thiserror::Error)]
#[error(
    "{}{}{}: {kind}",
    path.display(),
    line.map(|l| format!(":{l}")).unwrap_or_default(),
    column.filter(|_| line.is_some()).map(|c| format!(":{c}")).unwrap_or_default()
)]
pub struct ConfigError {
    /// The file (or a name like `<command line>` for values that came from elsewhere).
    pub path: PathBuf,
    /// The 1-based line, when known.
    pub line: Option<usize>,
    /// The 1-based column (in characters) of the key or value on that line, when known: an
    /// editor jumps to `file:line:column`.
    pub column: Option<u32>,
    /// What is wrong.
    pub kind: ConfigErrorKind,
}

/// What is wrong with a TOML file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigErrorKind {
    /// The folder or file could not be read.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The file is not one adverb reads: not a regular file, too large, or not UTF-8.
    #[error("{0}")]
    Read(#[from] adverb_limits::ReadError),
    /// Not valid TOML, an unknown key, or a value of the wrong type.
    #[error("{0}")]
    Syntax(String),
    /// A key whose value breaks a rule of the file.
    #[error("`{key}`: {message}")]
    Invalid {
        /// The key (dotted path) in the file.
        key: String,
        /// What is wrong with its value.
        message: String,
    },
    /// A chain names an effect that is not loaded.
    #[error(
        "unknown effect `{id}` ({suggestion}loaded effects: {known}); an effect of your own loads \
         in every command once installed (`adverb install PLUGIN_DIR`), or in one with \
         `--specs PLUGIN_DIR`"
    )]
    UnknownEffect {
        /// The effect id named.
        id: String,
        /// A loaded id close to it.
        suggestion: DidYouMean,
        /// The ids that are loaded, comma-separated.
        known: String,
    },
    /// A parameter value that its effect's spec does not allow.
    #[error(transparent)]
    Param(Box<ParamError>),
    /// An error of a value the file computes, with where it was computed (an intensity
    /// table's chain and corner).
    #[error("{error} ({at})")]
    At {
        /// The error.
        error: Box<ConfigErrorKind>,
        /// Where: `in the chain of emotion sadness, at intensity 0.5`.
        at: String,
    },
}

impl From<ParamError> for ConfigErrorKind {
    fn from(e: ParamError) -> Self {
        ConfigErrorKind::Param(Box::new(e))
    }
}

impl ConfigError {
    /// An error of `kind` in `path`, at `line` when known.
    pub fn new(path: &Path, line: Option<usize>, kind: impl Into<ConfigErrorKind>) -> Self {
        ConfigError {
            path: path.to_path_buf(),
            line,
            column: None,
            kind: kind.into(),
        }
    }

    /// A key whose value breaks a rule of the file, at the key's own line and column in the
    /// table at `span` of `text` ([`key_position`]).
    pub fn invalid_at_key(
        path: &Path,
        text: &str,
        span: std::ops::Range<usize>,
        key: &str,
        message: impl Into<String>,
    ) -> Self {
        let (line, column) = key_position(text, span, key);
        let mut error = Self::invalid(path, Some(line), key, message);
        error.column = Some(column);
        error
    }

    /// A key whose value breaks a rule of the file.
    pub fn invalid(
        path: &Path,
        line: Option<usize>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::new(
            path,
            line,
            ConfigErrorKind::Invalid {
                key: key.into(),
                message: message.into(),
            },
        )
    }
}

/// A parameter value that its effect's spec does not allow.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("effect `{effect}`, parameter `{param}`: {kind}")]
pub struct ParamError {
    /// The effect's id.
    pub effect: String,
    /// The parameter's id as given.
    pub param: String,
    /// What is wrong.
    pub kind: ParamErrorKind,
}

/// What is wrong with a parameter value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamErrorKind {
    /// The effect has no parameter of that name.
    #[error("no such parameter ({suggestion}{known})")]
    Unknown {
        /// A parameter close to the name given.
        suggestion: DidYouMean,
        /// The parameters it has.
        known: String,
    },
    /// A value that is not of the parameter's type.
    #[error("expected {}, found {found}", with_article(expected))]
    WrongType {
        /// The parameter's type.
        expected: String,
        /// What was given.
        found: String,
    },
    /// A number outside the allowed range.
    #[error("{value} is outside {range}")]
    OutOfRange {
        /// The number given.
        value: String,
        /// The allowed range.
        range: String,
    },
    /// An enum value that is not one of its choices.
    #[error("`{value}` is not one of {choices}{}", suggestion.0.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
    NotAChoice {
        /// The value given.
        value: String,
        /// A choice close to it.
        suggestion: DidYouMean,
        /// The allowed values.
        choices: String,
    },
    /// Points whose x values do not ascend strictly.
    #[error("the points' x values must ascend strictly (at x = {at})")]
    NotAscending {
        /// The first x that does not.
        at: String,
    },
    /// A list with too few or too many items.
    #[error("{len} items given, allowed: {range}")]
    ListLength {
        /// The number of items given.
        len: usize,
        /// The allowed lengths and item range.
        range: String,
    },
}

/// The known name closest to a mistyped one, if one is close enough to be what was meant;
/// shown as `did you mean \`x\`? ` (empty when there is none).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DidYouMean(pub Option<String>);

impl DidYouMean {
    /// The candidate nearest `word` by edit distance, when that is at most a third of its
    /// length, rounded up: `kb-intrp` → `kb-interp`, `angry` → `anger`, `sadly` → nothing.
    pub fn among<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> DidYouMean {
        let limit = word.chars().count().div_ceil(3).max(1);
        let best = candidates
            .into_iter()
            .map(|c| (edit_distance(word, c), c))
            .filter(|(d, _)| *d <= limit)
            .min_by_key(|(d, _)| *d);
        DidYouMean(best.map(|(_, c)| c.to_string()))
    }
}

impl std::fmt::Display for DidYouMean {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.0 {
            Some(s) => write!(f, "did you mean `{s}`? "),
            None => Ok(()),
        }
    }
}

/// Edit distance by characters, a swap of two neighbours counting as one edit (optimal string
/// alignment): `dnace` is one edit from `dance`, as a typist would count it.
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    // Three rows: two back (for swaps), one back, and this one.
    let mut before: Vec<usize> = vec![0; b.len() + 1];
    let mut last: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut row = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            row[j] = (last[j - 1] + cost).min(last[j] + 1).min(row[j - 1] + 1);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                row[j] = row[j].min(before[j - 2] + 1);
            }
        }
        before = std::mem::replace(&mut last, row);
    }
    last[b.len()]
}

/// Reads a file, naming it in the error.
pub fn read(path: &Path) -> Result<String, ConfigError> {
    adverb_limits::read_text(path).map_err(|e| ConfigError::new(path, None, e))
}

/// Deserializes TOML text, turning the parser's error into one with a line number.
pub fn parse<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| line_of(text, s.start));
        let mut message = human(e.message().trim());
        if message.starts_with("expected ")
            && let Some(key) = e.span().and_then(|s| key_at(text, s.start))
        {
            message = format!("`{key}`: {message}");
        }
        // TOML 1.0 keeps an inline table on one line: the parser only says what it expected.
        let inline = e.span().is_some_and(|s| {
            // The error's line opens more braces than it closes: a table left open at its end.
            let at = s.start.min(text.len());
            let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
            let line = text[start..].lines().next().unwrap_or("");
            line.matches('{').count() > line.matches('}').count()
        });
        if inline {
            message.push_str(
                " (an inline table `{ … }` must be on one line in TOML: join its lines, or write \
                 it as a [table] of its own)",
            );
        }
        // The line and a caret under where the problem is.
        if let Some(span) = e.span() {
            let start = text[..span.start.min(text.len())]
                .rfind('\n')
                .map_or(0, |i| i + 1);
            let source = text[start..].lines().next().unwrap_or("");
            let column = text[start..span.start.min(text.len())].chars().count();
            message.push_str(&format!("\n  | {source}\n  | {}^", " ".repeat(column)));
        }
        let mut error = ConfigError::new(path, line, ConfigErrorKind::Syntax(message));
        error.column = e.span().map(|s| position(text, s.start).1);
        error
    })
}

/// serde's wording of a wrong type (`invalid type: string "60", expected f64`) in a TOML
/// writer's terms (`expected a number, found the text "60"`); other messages as they are.
fn human(message: &str) -> String {
    let Some(rest) = message.strip_prefix("invalid type: ") else {
        return message.to_string();
    };
    let Some((found, expected)) = rest.split_once(", expected ") else {
        return message.to_string();
    };
    let expected = match expected {
        "f64" | "f32" => "a number",
        "i64" | "i32" | "u64" | "u32" | "usize" | "u8" | "u16" | "i8" | "i16" => "a whole number",
        "a boolean" => "true or false",
        "a string" => "text in quotes",
        other => other,
    };
    let found = match found.split_once(' ') {
        Some(("string", value)) => format!("the text {value}"),
        Some(("integer", value)) | Some(("floating", value)) => {
            format!("the number {}", value.trim_start_matches("point "))
        }
        Some(("boolean", value)) => format!("`{value}`"),
        _ => found.to_string(),
    };
    format!("expected {expected}, found {found}")
}

/// The dotted key whose value starts at `offset`: the key before `=` on its line, under the
/// nearest `[table]` header above it.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    let key = key.trim().trim_start_matches('{').trim();
    let key = key.rsplit([',', '{']).next()?.trim();
    let table = text[..start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && !l.starts_with("[["))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').to_string());
    Some(match table {
        Some(t) if !key.is_empty() => format!("{t}.{key}"),
        _ => key.to_string(),
    })
}

/// The line of `key = …` inside the table at `span` of `text` (the last part of a dotted key:
/// `trigger.kind.pattern` → `pattern`), else the table's own line: an error about one key is
/// at that key. [`key_position`] gives its column too.
pub fn key_line(text: &str, span: std::ops::Range<usize>, key: &str) -> usize {
    key_position(text, span, key).0
}

/// The 1-based line and column of `key` in the table at `span` of `text`: of the last part of
/// a dotted key written `name =` at a line's start or inside an inline table (`when = {
/// emotion = … }`); failing that, of the part before it (`when`), and so on up; failing all,
/// the table's own first line.
pub fn key_position(text: &str, span: std::ops::Range<usize>, key: &str) -> (usize, u32) {
    let (start, end) = (span.start.min(text.len()), span.end.min(text.len()));
    let table = &text[start..end];
    let parts = key.split('.').rev().filter(|p| p.parse::<usize>().is_err());
    for name in parts {
        let mut at = 0;
        for line in table.split_inclusive('\n') {
            if let Some(column) = key_in_line(line, name) {
                return position(text, start + at + column);
            }
            at += line.len();
        }
    }
    position(text, start)
}

/// Where `name =` is written as a key in `line` (at its start, or after `{` or `,`): the byte
/// offset of the name.
fn key_in_line(line: &str, name: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(i) = line[from..].find(name).map(|i| i + from) {
        let before = line[..i].trim_end();
        let after = line[i + name.len()..].trim_start();
        if (before.is_empty() || before.ends_with('{') || before.ends_with(','))
            && after.starts_with('=')
        {
            return Some(i);
        }
        from = i + name.len();
    }
    None
}

/// The 1-based line and column (in characters) of a byte offset.
pub fn position(text: &str, offset: usize) -> (usize, u32) {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let column = text[start..offset].chars().count() + 1;
    (
        line_of(text, offset),
        u32::try_from(column).unwrap_or(u32::MAX),
    )
}

/// The 1-based line of a byte offset.
pub fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The text of a bundled file by name (`khr1` → `<folder>/khr1.<ext>`, compiled in), or of the
/// file at `name_or_path` when it ends with `.<ext>`; with the path to name in errors.
pub fn bundled_or_file(
    name_or_path: &str,
    ext: &str,
    bundled: &[(&str, &str)],
    folder: &str,
    what: &str,
) -> Result<(String, PathBuf), ConfigError> {
    if name_or_path.ends_with(&format!(".{ext}")) {
        let path = PathBuf::from(name_or_path);
        return Ok((read(&path)?, path));
    }
    let file = format!("{name_or_path}.{ext}");
    match bundled.iter().find(|(f, _)| *f == file) {
        Some((f, text)) => Ok((text.to_string(), Path::new(folder).join(f))),
        None => {
            let known: Vec<&str> = bundled
                .iter()
                .map(|(f, _)| f.trim_end_matches(&format!(".{ext}")))
                .collect();
            let message = format!(
                "no bundled {what} `{name_or_path}` (bundled: {}; or give a path to a .{ext} file)",
                known.join(", ")
            );
            Err(ConfigError::invalid(
                &pseudo_path(what),
                None,
                what,
                message,
            ))
        }
    }
}

/// As [`bundled_or_file`], and between the two a file saved by name in the folder `saved` (a
/// plain name, no bundled one of it, `saved/<name>.<ext>` there): what the user saved in the data
/// folder is known by name as the bundled files are, and cannot hide one of them.
pub fn bundled_saved_or_file(
    name_or_path: &str,
    ext: &str,
    bundled: &[(&str, &str)],
    folder: &str,
    what: &str,
    saved: &Path,
) -> Result<(String, PathBuf), ConfigError> {
    let suffix = format!(".{ext}");
    let is_bundled = bundled
        .iter()
        .any(|(f, _)| f.strip_suffix(suffix.as_str()) == Some(name_or_path));
    let file = saved.join(format!("{name_or_path}{suffix}"));
    let plain = !name_or_path.ends_with(&suffix) && !name_or_path.contains('/');
    if plain && !is_bundled && file.is_file() {
        return Ok((read(&file)?, file));
    }
    bundled_or_file(name_or_path, ext, bundled, folder, what)
}

/// Why a name cannot be saved under in the data folder.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SaveNameError {
    #[error(
        "{name:?} is not a {what}'s name: {why} (letters, digits, `-`, `_` and `.`, at most \
         {}, not starting with `.`)",
        adverb_limits::MAX_NAME_CHARS
    )]
    BadName {
        name: String,
        what: String,
        why: &'static str,
    },
    #[error("{name}: give the name without `.{ext}` (it is saved as {name}.{ext})")]
    WithExtension { name: String, ext: String },
    #[error("`{name}` is a bundled {what}, which the name would hide: choose another")]
    Bundled { name: String, what: String },
    #[error("a {what} `{name}` is saved already ({}); pass --force to replace it", path.display())]
    Exists {
        name: String,
        what: String,
        path: PathBuf,
    },
}

/// Where `name` is saved in the data folder's `dir` (motions, postures) as `name.<ext>`: a
/// plain name that is no bundled one's (which it would hide), not there already unless
/// `replace`. What [`bundled_saved_or_file`] then finds by that name.
pub fn saved_path(
    name: &str,
    ext: &str,
    replace: bool,
    dir: &Path,
    bundled: &[(&str, &str)],
    what: &str,
) -> Result<PathBuf, SaveNameError> {
    adverb_limits::plain_name(name).map_err(|why| SaveNameError::BadName {
        name: name.into(),
        what: what.into(),
        why,
    })?;
    let suffix = format!(".{ext}");
    if name.ends_with(&suffix) || name.ends_with(".csv") {
        return Err(SaveNameError::WithExtension {
            name: name.trim_end_matches(&suffix).into(),
            ext: ext.into(),
        });
    }
    if bundled
        .iter()
        .any(|(f, _)| f.strip_suffix(".csv") == Some(name))
    {
        return Err(SaveNameError::Bundled {
            name: name.into(),
            what: what.into(),
        });
    }
    let path = dir.join(format!("{name}{suffix}"));
    if path.exists() && !replace {
        return Err(SaveNameError::Exists {
            name: name.into(),
            what: what.into(),
            path,
        });
    }
    Ok(path)
}

/// The names saved by name in `dir` (its `NAME.csv` files whose names are plain names; not a
/// Heart-to-Heart `NAME.h2h.csv`), sorted: what [`bundled_saved_or_file`] finds there.
pub fn saved_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .filter(|e| e.path().is_file())
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    let stem = name.strip_suffix(".csv")?;
                    adverb_limits::plain_name(stem).ok()?;
                    (!stem.ends_with(".h2h")).then(|| stem.to_string())
                })
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// Writes `text` to `path` in a private folder ([`adverb_limits::write_atomic`]: a crash
/// leaves the old file or the new one).
pub fn write_saved(path: &Path, text: &str) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    adverb_limits::private_dir(dir)?;
    adverb_limits::write_atomic(path, text.as_bytes(), false)
}

/// `word` with its indefinite article: `an int`, `a float`.
pub fn with_article(word: &str) -> String {
    let vowel = word.starts_with(['a', 'e', 'i', 'o', 'u']);
    format!("{} {word}", if vowel { "an" } else { "a" })
}

/// A path that stands for something that is not a file, for use in errors.
pub fn pseudo_path(name: &str) -> PathBuf {
    PathBuf::from(format!("<{name}>"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct T {
        a: i32,
    }

    #[test]
    fn near_names_are_suggested() {
        let ids = ["kb-interp", "resample", "multires", "posture"];
        assert_eq!(
            DidYouMean::among("kb-intrp", ids).0.as_deref(),
            Some("kb-interp")
        );
        assert_eq!(
            DidYouMean::among("Posture", ids).0.as_deref(),
            Some("posture")
        );
        assert_eq!(DidYouMean::among("sadly", ids).0, None);
        assert_eq!(DidYouMean::among("x", ids).0, None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("dnace", "dance"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn syntax_errors_have_lines() {
        let e = parse::<T>("a = 1\nb = 2\n", Path::new("x.toml")).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert_eq!(e.column, Some(1));
        assert!(
            e.to_string().starts_with("x.toml:2:1: unknown field `b`"),
            "{e}"
        );
        let e = parse::<T>("\n\na = \"no\"\n", Path::new("x.toml")).unwrap_err();
        assert_eq!(e.line, Some(3));
        // A wrong type in a TOML writer's words, with the key, the line and a caret.
        assert_eq!(
            e.to_string(),
            "x.toml:3:5: `a`: expected a whole number, found the text \"no\"\n  | a = \"no\"\n  |     ^"
        );
        // A syntax error shows where.
        let e = parse::<T>("a = 1 2\n", Path::new("x.toml")).unwrap_err();
        assert!(e.to_string().ends_with("\n  | a = 1 2\n  |       ^"), "{e}");
        assert!(!e.to_string().contains("inline table"), "{e}");
        // An inline table over two lines: the parser's "expected" gets the reason.
        let e = parse::<toml::Value>("p = { a = 1,\n  b = 2 }\n", Path::new("x.toml")).unwrap_err();
        assert!(
            e.to_string()
                .contains("an inline table `{ … }` must be on one line in TOML"),
            "{e}"
        );
    }
}
