//! Transcripts: an inputs file replayed through a bot in the conformance-test format, and the
//! comparison of two transcripts of the same inputs (adverb's and python-aiml's), skipping the
//! answers marked `#@nocompare` (random picks) and `#@quirk TEXT` (a documented deviation).

use super::{Bot, Session};

/// Replays `inputs` through `bot` as a transcript: each input line sent as is and printed as
/// `> input`, then `< response` (a bare `<` for an empty response; newlines as `\n`). Lines
/// starting with `#` are copied and not sent (`#@session NAME` also starts a fresh
/// conversation); blank lines are kept.
pub fn transcript(bot: &mut Bot, inputs: &str) -> String {
    let mut out = String::new();
    let mut session = Session::new("default");
    for line in inputs.lines() {
        if line.starts_with('#') {
            if let Some(name) = line.strip_prefix("#@session") {
                session = Session::new(name.trim());
            }
            out.push_str(line);
            out.push('\n');
            continue;
        }
        if line.trim().is_empty() {
            out.push('\n');
            continue;
        }
        let reply = bot.respond(&mut session, line).replace('\n', "\\n");
        out.push_str(&format!("> {line}\n"));
        if reply.is_empty() {
            out.push_str("<\n");
        } else {
            out.push_str(&format!("< {reply}\n"));
        }
    }
    out
}

/// One answer on which two transcripts disagree.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Disagreement {
    /// The 1-based line of the answer in the transcripts.
    pub line: usize,
    pub input: String,
    pub expected: String,
    pub actual: String,
}

/// How two transcripts of the same inputs compare.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Comparison {
    /// Answers compared.
    pub compared: usize,
    /// Answers skipped by `#@nocompare`.
    pub not_compared: usize,
    /// Answers skipped by `#@quirk`, with the quirk and whether the two differed there.
    pub quirks: Vec<(String, bool)>,
    pub disagreements: Vec<Disagreement>,
}

impl std::fmt::Display for Comparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for d in &self.disagreements {
            writeln!(
                f,
                "line {}: > {}\n  expected < {}\n  actual   < {}",
                d.line, d.input, d.expected, d.actual
            )?;
        }
        let differed = self.quirks.iter().filter(|(_, d)| *d).count();
        write!(
            f,
            "{} answers compared, {} agree, {} disagree; {} not compared (#@nocompare); {} \
             documented quirks (#@quirk), {differed} of which differed",
            self.compared,
            self.compared - self.disagreements.len(),
            self.disagreements.len(),
            self.not_compared,
            self.quirks.len()
        )
    }
}

/// Two transcripts that are not of the same inputs.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "line {line}: the transcripts are not of the same inputs (`{expected}` against `{actual}`)"
)]
pub struct TranscriptError {
    pub line: usize,
    pub expected: String,
    pub actual: String,
}

/// Compares `actual` with `expected` answer by answer. Both must be transcripts of the same
/// inputs file (every line other than the answers equal).
pub fn compare(expected: &str, actual: &str) -> Result<Comparison, TranscriptError> {
    let (e, a): (Vec<&str>, Vec<&str>) = (expected.lines().collect(), actual.lines().collect());
    let mut out = Comparison::default();
    let mut mark: Option<Option<String>> = None;
    let mut input = "";
    for i in 0..e.len().max(a.len()) {
        let (x, y) = (
            e.get(i).copied().unwrap_or(""),
            a.get(i).copied().unwrap_or(""),
        );
        let answer = |l: &str| l == "<" || l.starts_with("< ");
        if !(answer(x) && answer(y)) {
            if x != y {
                return Err(TranscriptError {
                    line: i + 1,
                    expected: x.into(),
                    actual: y.into(),
                });
            }
            if x == "#@nocompare" {
                mark = Some(None);
            } else if let Some(q) = x.strip_prefix("#@quirk") {
                mark = Some(Some(q.trim().to_string()));
            } else if let Some(text) = x.strip_prefix("> ") {
                input = text;
            }
            continue;
        }
        match mark.take() {
            Some(None) => out.not_compared += 1,
            Some(Some(quirk)) => out.quirks.push((quirk, x != y)),
            None => {
                out.compared += 1;
                if x != y {
                    let text = |l: &str| l.strip_prefix("< ").unwrap_or("").to_string();
                    out.disagreements.push(Disagreement {
                        line: i + 1,
                        input: input.into(),
                        expected: text(x),
                        actual: text(y),
                    });
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transcript_format() {
        let mut bot = Bot::new(Default::default(), 1);
        bot.add_text(
            "<aiml><category><pattern>HI</pattern><template>Hello!<br/>Again.</template></category></aiml>",
            std::path::Path::new("t.aiml"),
        );
        let t = transcript(
            &mut bot,
            "# a comment\nhi\n\nnothing matches\n#@session two\n#@nocompare\nhi\n",
        );
        assert_eq!(
            t,
            "# a comment\n> hi\n< Hello!\\nAgain.\n\n> nothing matches\n<\n#@session two\n#@nocompare\n> hi\n< Hello!\\nAgain.\n"
        );
    }

    #[test]
    fn comparison_skips_marked_answers_only() {
        let expected = "#@session a\n> hi\n< Hello\n#@nocompare\n> pick\n< red\n#@quirk html\n> html\n<\n> bye\n< Bye\n";
        let actual = "#@session a\n> hi\n< Hello\n#@nocompare\n> pick\n< blue\n#@quirk html\n> html\n< text\n> bye\n< Ciao\n";
        let c = compare(expected, actual).unwrap();
        assert_eq!(c.compared, 2);
        assert_eq!(c.not_compared, 1);
        assert_eq!(c.quirks, vec![("html".to_string(), true)]);
        assert_eq!(
            c.disagreements,
            vec![Disagreement {
                line: 11,
                input: "bye".into(),
                expected: "Bye".into(),
                actual: "Ciao".into()
            }]
        );
        assert!(
            c.to_string()
                .contains("2 answers compared, 1 agree, 1 disagree")
        );
        let e = compare("> hi\n< a\n", "> ho\n< a\n").unwrap_err();
        assert_eq!(e.line, 1);
    }
}
