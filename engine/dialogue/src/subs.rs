//! Input normalisation and the word swaps of `<person>`, `<person2>` and `<gender>`.

/// English contractions expanded before matching (the AIML "normal" substitutions).
const CONTRACTIONS: &[(&str, &str)] = &[
    ("i'm", "i am"),
    ("i've", "i have"),
    ("i'll", "i will"),
    ("i'd", "i would"),
    ("you're", "you are"),
    ("you've", "you have"),
    ("you'll", "you will"),
    ("you'd", "you would"),
    ("he's", "he is"),
    ("she's", "she is"),
    ("it's", "it is"),
    ("that's", "that is"),
    ("what's", "what is"),
    ("where's", "where is"),
    ("who's", "who is"),
    ("how's", "how is"),
    ("there's", "there is"),
    ("we're", "we are"),
    ("we've", "we have"),
    ("they're", "they are"),
    ("they've", "they have"),
    ("let's", "let us"),
    ("isn't", "is not"),
    ("aren't", "are not"),
    ("wasn't", "was not"),
    ("weren't", "were not"),
    ("don't", "do not"),
    ("doesn't", "does not"),
    ("didn't", "did not"),
    ("can't", "can not"),
    ("cannot", "can not"),
    ("won't", "will not"),
    ("wouldn't", "would not"),
    ("shouldn't", "should not"),
    ("couldn't", "could not"),
    ("haven't", "have not"),
    ("hasn't", "has not"),
    ("wanna", "want to"),
    ("gonna", "going to"),
];

/// First ↔ third person (`<person>`, AIML 1.0.1).
const PERSON: &[(&str, &str)] = &[
    ("i", "he"),
    ("me", "him"),
    ("my", "his"),
    ("mine", "his"),
    ("myself", "himself"),
    ("he", "I"),
    ("him", "me"),
    ("his", "my"),
    ("himself", "myself"),
    ("she", "I"),
    ("her", "me"),
    ("hers", "mine"),
    ("herself", "myself"),
];

/// First ↔ second person (`<person2>`).
const PERSON2: &[(&str, &str)] = &[
    ("i", "you"),
    ("me", "you"),
    ("my", "your"),
    ("mine", "yours"),
    ("myself", "yourself"),
    ("am", "are"),
    ("you", "me"),
    ("your", "my"),
    ("yours", "mine"),
    ("yourself", "myself"),
];

/// Male ↔ female (`<gender>`).
const GENDER: &[(&str, &str)] = &[
    ("he", "she"),
    ("him", "her"),
    ("his", "her"),
    ("himself", "herself"),
    ("she", "he"),
    ("her", "him"),
    ("hers", "his"),
    ("herself", "himself"),
];

/// Splits input into sentences at `.`, `!` and `?`, dropping empty ones.
pub fn sentences(input: &str) -> Vec<String> {
    input
        .split(['.', '!', '?'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect()
}

/// Replaces whole words from `table` (matched without case).
fn swap(text: &str, table: &[(&str, &str)]) -> String {
    let mut out: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        let lower = word.to_lowercase();
        let core = lower.trim_matches(|c: char| !c.is_alphanumeric() && c != '\'');
        match table.iter().find(|(from, _)| *from == core) {
            Some((_, to)) => out.push(lower.replacen(core, to, 1)),
            None => out.push(word.to_string()),
        }
    }
    out.join(" ")
}

/// Contractions expanded.
pub fn normal(text: &str) -> String {
    swap(text, CONTRACTIONS)
}

/// The words of a sentence for matching: punctuation becomes space (case is kept; matching
/// upper-cases).
pub fn words(text: &str) -> Vec<String> {
    text.chars()
        .map(|c| {
            if c.is_alphanumeric() || c.is_whitespace() || c == '*' || c == '_' {
                c
            } else {
                ' '
            }
        })
        .collect::<String>()
        .split_whitespace()
        .map(String::from)
        .collect()
}

/// `<person>`.
pub fn person(text: &str) -> String {
    swap(text, PERSON)
}

/// `<person2>`.
pub fn person2(text: &str) -> String {
    swap(text, PERSON2)
}

/// `<gender>`.
pub fn gender(text: &str) -> String {
    swap(text, GENDER)
}

/// Every word capitalised (`<formal>`).
pub fn formal(text: &str) -> String {
    text.split(' ')
        .map(|w| {
            let mut c = w.chars();
            match c.next() {
                Some(f) => f
                    .to_uppercase()
                    .chain(c.flat_map(char::to_lowercase))
                    .collect(),
                None => String::new(),
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The first letter capitalised (`<sentence>`).
pub fn sentence_case(text: &str) -> String {
    let t = text.trim_start();
    let mut c = t.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}

/// Runs of spaces and tabs as one space, newlines kept (`<br/>`), ends trimmed.
pub fn squeeze(text: &str) -> String {
    text.split('\n')
        .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect::<Vec<_>>()
        .join("\n")
        .trim()
        .to_string()
}

/// Whitespace runs as one space, keeping a space at either end if there was one (template text
/// between elements).
pub fn squeeze_keep_edges(text: &str) -> String {
    let inner = text.split_whitespace().collect::<Vec<_>>().join(" ");
    if inner.is_empty() {
        return if text.is_empty() {
            String::new()
        } else {
            " ".into()
        };
    }
    let lead = if text.starts_with(char::is_whitespace) {
        " "
    } else {
        ""
    };
    let trail = if text.ends_with(char::is_whitespace) {
        " "
    } else {
        ""
    };
    format!("{lead}{inner}{trail}")
}

/// Does a predicate's value match a condition's `value` (a simple pattern: words without
/// case, `*` for one or more words)?
pub fn value_matches(pattern: &str, value: &str) -> bool {
    let p: Vec<String> = words(pattern).iter().map(|w| w.to_uppercase()).collect();
    let v: Vec<String> = words(value).iter().map(|w| w.to_uppercase()).collect();
    // matches[j]: does the pattern from word i on match the value from word j on? Filled from
    // the last pattern word back, in O(pattern × value) (trying every split recursively was
    // exponential in the wildcards).
    let m = v.len();
    let mut matches = vec![false; m + 1];
    matches[m] = true;
    for w in p.iter().rev() {
        let mut before = vec![false; m + 1];
        if w == "*" || w == "_" {
            // One word or more: some later position matches the rest.
            let mut later = false;
            for j in (0..m).rev() {
                later |= matches[j + 1];
                before[j] = later;
            }
        } else {
            for j in 0..m {
                before[j] = v[j] == *w && matches[j + 1];
            }
        }
        matches = before;
    }
    matches[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalisation() {
        assert_eq!(
            sentences("Hi. How are you?! Fine"),
            ["Hi", "How are you", "Fine"]
        );
        assert_eq!(
            normal("I'm sure it's what's there"),
            "i am sure it is what is there"
        );
        assert_eq!(
            words("Hello, robot-friend: (yes)"),
            ["Hello", "robot", "friend", "yes"]
        );
        assert!(value_matches("happy", "HAPPY"));
        assert!(value_matches("*", "anything at all"));
        assert!(!value_matches("*", ""));
        assert!(value_matches("very *", "very happy indeed"));
        assert!(value_matches("* b *", "a b c"));
        assert!(!value_matches("* b *", "a b"));
        assert!(!value_matches("very", "very happy"));
        // Twelve wildcards and a word that is not there: was exponential, now immediate.
        let value = vec!["w"; 60].join(" ");
        assert!(!value_matches(
            &format!("{} ZZZ", ["*"; 12].join(" ")),
            &value
        ));
        assert_eq!(squeeze("  a \n  b   c "), "a\nb c");
        assert_eq!(squeeze_keep_edges("  x  y "), " x y ");
    }
}
