//! The AIML interpreter: input normalisation, matching, and template evaluation, with one
//! [`Session`] per user.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::aiml::{AimlWarning, Category, Elem, Node, categories};
use super::graph::{Graph, Stars, THAT, TOPIC, TooManySteps};
use super::subs;

/// How deep `<srai>` may recurse before the reply is given up (empty, with a warning).
pub const MAX_DEPTH: usize = 64;
/// How many inputs and replies a session remembers.
pub const HISTORY: usize = 10;
/// Stands for an empty that or topic: only a `*` matches it, and a star over it is empty.
const NOTHING: &str = "<NOTHING>";

/// One user's conversation: predicates and history. Serialisable, so the person memory can keep
/// it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Session {
    /// The session's name (`<id/>`).
    pub id: String,
    /// Predicates set with `<set>`.
    pub predicates: BTreeMap<String, String>,
    /// The user's last sentences, newest last.
    pub inputs: VecDeque<String>,
    /// The bot's last replies, newest last.
    pub outputs: VecDeque<String>,
}

impl Session {
    /// A fresh session called `id`.
    pub fn new(id: &str) -> Session {
        Session {
            id: id.into(),
            ..Session::default()
        }
    }

    fn remember(list: &mut VecDeque<String>, s: String) {
        list.push_back(s);
        while list.len() > HISTORY {
            list.pop_front();
        }
    }
}

/// A loaded AIML bot.
pub struct Bot {
    graph: Graph,
    /// Every category's template, by the id its path ends in.
    templates: Vec<Vec<Node>>,
    properties: BTreeMap<String, String>,
    /// Where `<learn>` may read from.
    root: Option<PathBuf>,
    /// The files `<learn>` has loaded: each once a session (a template that learns on every
    /// call re-added a file's categories each time: 36 s and 2.5 GB for one input).
    learned: std::collections::HashSet<PathBuf>,
    rng: fastrand::Rng,
    /// Problems found while running (srai loops, learn refused), drained by the caller.
    pub warnings: Vec<String>,
    /// `<srai>` calls left for the sentence being answered.
    srai_left: usize,
    /// Matching steps left for the sentence being answered (all its srai matches share them).
    steps_left: usize,
}

/// One file's categories and load warnings.
type Parsed = (Vec<Category>, Vec<AimlWarning>);

/// Parses one AIML document, with `<bot name="…"/>` in patterns read from `properties`.
fn parse(text: &str, file: &Path, properties: &BTreeMap<String, String>) -> Parsed {
    let bot = |name: &str| {
        properties
            .get(&name.to_lowercase())
            .cloned()
            .unwrap_or_default()
    };
    categories(text, file, &bot)
}

/// Bot properties from `key=value` lines (`#` comments).
pub fn parse_properties(text: &str) -> BTreeMap<String, String> {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .filter_map(|l| l.split_once('='))
        .map(|(k, v)| (k.trim().to_lowercase(), v.trim().to_string()))
        .collect()
}

/// Every `*.aiml` under `dir`, recursively, in sorted path order (a symlink loop is walked
/// once; FIFOs and devices are left out).
pub fn aiml_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let (_, files) = adverb_limits::walk(dir)?;
    Ok(files
        .into_iter()
        .filter(|p| {
            p.extension()
                .is_some_and(|x| x.eq_ignore_ascii_case("aiml"))
        })
        .collect())
}

impl Bot {
    /// An empty bot with these properties and a seed for `<random>`.
    pub fn new(properties: BTreeMap<String, String>, seed: u64) -> Bot {
        Bot {
            graph: Graph::default(),
            templates: Vec::new(),
            properties,
            root: None,
            learned: Default::default(),
            rng: fastrand::Rng::with_seed(seed),
            warnings: Vec::new(),
            srai_left: adverb_limits::MAX_SRAI_CALLS,
            steps_left: adverb_limits::MAX_MATCH_STEPS,
        }
    }

    /// Loads every `*.aiml` under `dir` (sorted path order; a later category with the same
    /// path replaces an earlier one). `<learn>` may then read files inside `dir` only.
    ///
    /// The files are read and parsed on every core at once (ALICE's 63 files: most of the load
    /// time); their categories then go into the graph one file after another, in path order.
    pub fn load_dir(&mut self, dir: &Path) -> std::io::Result<Vec<AimlWarning>> {
        self.root = Some(dir.canonicalize()?);
        let files = aiml_files(dir)?;
        let next = std::sync::atomic::AtomicUsize::new(0);
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(files.len().max(1));
        let properties = &self.properties;
        let mut parsed: Vec<(usize, std::io::Result<Parsed>)> = std::thread::scope(|scope| {
            let workers: Vec<_> = (0..threads)
                .map(|_| {
                    scope.spawn(|| {
                        let mut done = Vec::new();
                        loop {
                            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                            let Some(file) = files.get(i) else { break };
                            let result = adverb_limits::read(file, adverb_limits::MAX_TEXT_BYTES)
                                .map_err(std::io::Error::other)
                                .map(|bytes| {
                                    parse(&String::from_utf8_lossy(&bytes), file, properties)
                                });
                            done.push((i, result));
                        }
                        done
                    })
                })
                .collect();
            workers
                .into_iter()
                .flat_map(|w| w.join().expect("a parser thread panicked"))
                .collect()
        });
        parsed.sort_by_key(|(i, _)| *i);
        let mut warnings = Vec::new();
        for (_, result) in parsed {
            let (cats, w) = result?;
            self.insert(cats);
            warnings.extend(w);
        }
        Ok(warnings)
    }

    /// Adds the categories of one AIML document.
    pub fn add_text(&mut self, text: &str, file: &Path) -> Vec<AimlWarning> {
        let (cats, warnings) = parse(text, file, &self.properties);
        self.insert(cats);
        warnings
    }

    /// Puts categories into the graph, in order (a later one with the same path wins).
    fn insert(&mut self, cats: Vec<Category>) {
        for c in cats {
            let mut path = c.pattern.clone();
            path.push(THAT.into());
            path.extend(c.that.iter().cloned());
            path.push(TOPIC.into());
            path.extend(c.topic.iter().cloned());
            let id = self.templates.len();
            self.templates.push(c.template);
            self.graph.insert(&path, id);
        }
    }

    /// How many categories are loaded (later duplicates included).
    pub fn size(&self) -> usize {
        self.templates.len()
    }

    /// A bot property.
    pub fn property(&self, name: &str) -> &str {
        self.properties.get(name).map_or("", String::as_str)
    }

    /// The reply to `input`: each sentence answered in turn, each answer followed by two spaces,
    /// the whole trimmed (python-aiml's joining, so multi-sentence transcripts agree).
    pub fn respond(&mut self, session: &mut Session, input: &str) -> String {
        let mut out = String::new();
        for sentence in subs::sentences(input) {
            Session::remember(&mut session.inputs, sentence.clone());
            self.srai_left = adverb_limits::MAX_SRAI_CALLS;
            self.steps_left = adverb_limits::MAX_MATCH_STEPS;
            let reply = self.reply(session, &sentence, 0);
            out.push_str(&reply);
            out.push_str("  ");
            Session::remember(&mut session.outputs, reply);
        }
        out.trim().to_string()
    }

    /// The reply to one sentence at srai depth `depth`.
    fn reply(&mut self, session: &mut Session, sentence: &str, depth: usize) -> String {
        if depth > MAX_DEPTH {
            self.warnings.push(format!(
                "srai recursion deeper than {MAX_DEPTH} at {sentence:?}: empty reply"
            ));
            return String::new();
        }
        let input = subs::words(&subs::normal(sentence));
        if input.is_empty() {
            return String::new();
        }
        let that = session
            .outputs
            .back()
            .and_then(|o| subs::sentences(o).pop())
            .map(|s| subs::words(&subs::normal(&s)))
            .filter(|w| !w.is_empty())
            .unwrap_or_else(|| vec![NOTHING.to_string()]);
        let topic = session
            .predicates
            .get("topic")
            .map(|t| subs::words(t))
            .filter(|w| !w.is_empty())
            .unwrap_or_else(|| vec![NOTHING.to_string()]);
        let mut path: Vec<String> = input.iter().map(|w| w.to_uppercase()).collect();
        path.push(THAT.into());
        path.extend(that.iter().map(|w| w.to_uppercase()));
        path.push(TOPIC.into());
        path.extend(topic.iter().map(|w| w.to_uppercase()));
        let refs: Vec<&str> = path.iter().map(String::as_str).collect();
        let (id, stars) = match self.graph.find(&refs, &mut self.steps_left) {
            Ok(Some(found)) => found,
            Ok(None) => return String::new(),
            Err(TooManySteps) => {
                self.warnings.push(format!(
                    "answering {sentence:?} took more than {} matching steps: empty reply",
                    adverb_limits::MAX_MATCH_STEPS
                ));
                return String::new();
            }
        };
        let mut words: Vec<String> = input;
        words.push(THAT.into());
        words.extend(that);
        words.push(TOPIC.into());
        words.extend(topic);
        let m = Match { words, stars };
        let template = self.templates[id].clone();
        let out = self.eval(&template, session, &m, depth);
        subs::squeeze(&out)
    }

    /// One `<srai>` (or `<sr>`): the reply to `q` one level deeper, while the sentence's
    /// budget of calls lasts (branching srais are exponential without it).
    fn srai(&mut self, s: &mut Session, q: &str, depth: usize) -> String {
        if self.srai_left == 0 {
            return String::new();
        }
        self.srai_left -= 1;
        if self.srai_left == 0 {
            self.warnings.push(format!(
                "{:?} reached {} <srai> calls: later ones are empty",
                s.inputs.back().map_or("", String::as_str),
                adverb_limits::MAX_SRAI_CALLS
            ));
        }
        self.reply(s, q, depth + 1)
    }

    /// A template's text, at most [`adverb_limits::MAX_REPLY_BYTES`] (a `<set>` that doubles
    /// itself through srai grew without bound).
    fn eval(&mut self, nodes: &[Node], s: &mut Session, m: &Match, depth: usize) -> String {
        let mut out = String::new();
        for n in nodes {
            match n {
                Node::Text(t) => out.push_str(&subs::squeeze_keep_edges(t)),
                Node::Elem(e) => {
                    let v = self.element(e, s, m, depth);
                    out.push_str(&v);
                }
            }
            if out.len() > adverb_limits::MAX_REPLY_BYTES {
                let mut end = adverb_limits::MAX_REPLY_BYTES;
                while !out.is_char_boundary(end) {
                    end -= 1;
                }
                out.truncate(end);
                break;
            }
        }
        out
    }

    /// The contents of `e`, or `<star/>` when it is empty (for the atomic forms).
    fn contents_or_star(&mut self, e: &Elem, s: &mut Session, m: &Match, depth: usize) -> String {
        if e.children.is_empty() {
            m.star(Part::Pattern, 1)
        } else {
            self.eval(&e.children, s, m, depth)
        }
    }

    fn element(&mut self, e: &Elem, s: &mut Session, m: &Match, depth: usize) -> String {
        let index = |e: &Elem| {
            e.attr("index")
                .and_then(|i| i.split(',').next()?.trim().parse().ok())
                .unwrap_or(1usize)
        };
        match e.name.as_str() {
            "star" => m.star(Part::Pattern, index(e)),
            "thatstar" => m.star(Part::That, index(e)),
            "topicstar" => m.star(Part::Topic, index(e)),
            "that" => {
                let mut idx = e
                    .attr("index")
                    .unwrap_or("1,1")
                    .split(',')
                    .map(|x| x.trim().parse().unwrap_or(1usize));
                let (n, k) = (idx.next().unwrap_or(1), idx.next().unwrap_or(1));
                let reply = s
                    .outputs
                    .iter()
                    .rev()
                    .nth(n.saturating_sub(1))
                    .cloned()
                    .unwrap_or_default();
                let mut sentences = subs::sentences(&reply);
                sentences.reverse();
                sentences
                    .get(k.saturating_sub(1))
                    .cloned()
                    .unwrap_or_default()
            }
            "input" => s
                .inputs
                .iter()
                .rev()
                .nth(index(e).saturating_sub(1))
                .cloned()
                .unwrap_or_default(),
            "get" => s
                .predicates
                .get(&e.attr("name").unwrap_or("").to_lowercase())
                .cloned()
                .unwrap_or_default(),
            "set" => {
                let v = subs::squeeze(&self.eval(&e.children, s, m, depth));
                let name = e.attr("name").unwrap_or("").to_lowercase();
                s.predicates.insert(name, v.clone());
                v
            }
            "bot" => self
                .property(&e.attr("name").unwrap_or("").to_lowercase())
                .to_string(),
            "think" => {
                self.eval(&e.children, s, m, depth);
                String::new()
            }
            "srai" => {
                let q = self.eval(&e.children, s, m, depth);
                self.srai(s, &q, depth)
            }
            "sr" => {
                let q = m.star(Part::Pattern, 1);
                self.srai(s, &q, depth)
            }
            "random" => {
                let items: Vec<&Elem> = li(e).collect();
                if items.is_empty() {
                    return String::new();
                }
                let pick = items[self.rng.usize(..items.len())].children.clone();
                self.eval(&pick, s, m, depth)
            }
            "condition" => self.condition(e, s, m, depth),
            "uppercase" => self.eval(&e.children, s, m, depth).to_uppercase(),
            "lowercase" => self.eval(&e.children, s, m, depth).to_lowercase(),
            "formal" => subs::formal(&self.eval(&e.children, s, m, depth)),
            "sentence" => subs::sentence_case(&self.eval(&e.children, s, m, depth)),
            "person" => subs::person(&self.contents_or_star(e, s, m, depth)),
            "person2" => subs::person2(&self.contents_or_star(e, s, m, depth)),
            "gender" => subs::gender(&self.contents_or_star(e, s, m, depth)),
            "date" => date(),
            "id" => s.id.clone(),
            "size" => self.size().to_string(),
            "version" => format!("adverb {}", env!("CARGO_PKG_VERSION")),
            "learn" => {
                let name = subs::squeeze(&self.eval(&e.children, s, m, depth));
                self.learn(&name);
                String::new()
            }
            // Never executed: a chatbot's content must not run programs on the robot.
            "system" | "javascript" => {
                self.warnings
                    .push(format!("<{}> at line {} is never executed", e.name, e.line));
                String::new()
            }
            "gossip" => {
                self.eval(&e.children, s, m, depth);
                String::new()
            }
            "br" => "\n".into(),
            "p" => format!("\n{}", self.eval(&e.children, s, m, depth)),
            "img" => String::new(),
            // HTML and anything unknown keep their text.
            _ => self.eval(&e.children, s, m, depth),
        }
    }

    fn condition(&mut self, e: &Elem, s: &mut Session, m: &Match, depth: usize) -> String {
        let value_of = |s: &Session, name: &str| {
            s.predicates
                .get(&name.to_lowercase())
                .cloned()
                .unwrap_or_default()
        };
        // Block form: <condition name="x" value="v">…</condition>.
        if let (Some(name), Some(value)) = (e.attr("name"), e.attr("value")) {
            return if subs::value_matches(value, &value_of(s, name)) {
                self.eval(&e.children, s, m, depth)
            } else {
                String::new()
            };
        }
        // Single-predicate (name on the condition) and multi-predicate (name on each li).
        let outer = e.attr("name");
        let items: Vec<Elem> = li(e).cloned().collect();
        for item in &items {
            let name = item.attr("name").or(outer);
            match (name, item.attr("value")) {
                (Some(n), Some(v)) => {
                    if subs::value_matches(v, &value_of(s, n)) {
                        return self.eval(&item.children, s, m, depth);
                    }
                }
                // The default item.
                (_, None) => return self.eval(&item.children, s, m, depth),
                (None, Some(_)) => {}
            }
        }
        String::new()
    }

    fn learn(&mut self, name: &str) {
        let Some(root) = self.root.clone() else {
            self.warnings.push(format!(
                "<learn>{name}</learn>: this bot was not loaded from a folder"
            ));
            return;
        };
        // A learn costs what an srai does: a sentence's budget bounds both.
        if self.srai_left == 0 {
            return;
        }
        self.srai_left -= 1;
        let target = root.join(name);
        match target.canonicalize() {
            Ok(p) if self.learned.contains(&p) => {}
            Ok(p) if p.starts_with(&root) => match adverb_limits::read_text(&p) {
                Ok(text) => {
                    let w = self.add_text(&text, &p);
                    self.warnings.extend(w.iter().map(|w| w.to_string()));
                    self.learned.insert(p);
                }
                Err(e) => self.warnings.push(format!("<learn>{name}</learn>: {e}")),
            },
            Ok(_) => self.warnings.push(format!(
                "<learn>{name}</learn>: outside {}, refused",
                root.display()
            )),
            Err(e) => self.warnings.push(format!("<learn>{name}</learn>: {e}")),
        }
    }
}

/// The `<li>` children of an element.
fn li(e: &Elem) -> impl Iterator<Item = &Elem> {
    e.children.iter().filter_map(|c| match c {
        Node::Elem(x) if x.name == "li" => Some(x),
        _ => None,
    })
}

/// The date as `<date/>` gives it (UTC, e.g. `Sun Dec 13 21:50:00 2026`).
fn date() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    let t = UtcTime::at(secs);
    const DAYS: [&str; 7] = ["Mon", "Tue", "Wed", "Thu", "Fri", "Sat", "Sun"];
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    format!(
        "{} {} {:2} {:02}:{:02}:{:02} {}",
        DAYS[t.weekday as usize],
        MONTHS[(t.month - 1) as usize],
        t.day,
        t.hour,
        t.minute,
        t.second,
        t.year
    )
}

/// A moment as a calendar reads it, in UTC (no time-zone database needed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UtcTime {
    pub year: i64,
    /// 1..=12.
    pub month: i64,
    /// 1..=31.
    pub day: i64,
    pub hour: i64,
    pub minute: i64,
    pub second: i64,
    /// 0 Monday ..= 6 Sunday.
    pub weekday: i64,
}

impl UtcTime {
    /// The moment `secs` seconds after the Unix epoch (Howard Hinnant's civil-from-days).
    pub fn at(secs: i64) -> UtcTime {
        let days = secs.div_euclid(86_400);
        let rem = secs.rem_euclid(86_400);
        let z = days + 719_468;
        let era = z.div_euclid(146_097);
        let doe = z - era * 146_097;
        let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
        let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
        let mp = (5 * doy + 2) / 153;
        let day = doy - (153 * mp + 2) / 5 + 1;
        let month = if mp < 10 { mp + 3 } else { mp - 9 };
        UtcTime {
            year: yoe + era * 400 + i64::from(month <= 2),
            month,
            day,
            hour: rem / 3600,
            minute: rem % 3600 / 60,
            second: rem % 60,
            // 1970-01-01 was a Thursday.
            weekday: (days + 3).rem_euclid(7),
        }
    }
}

impl std::fmt::Display for UtcTime {
    /// `2026-12-17 23:55:01 UTC`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:04}-{:02}-{:02} {:02}:{:02}:{:02} UTC",
            self.year, self.month, self.day, self.hour, self.minute, self.second
        )
    }
}

#[derive(Clone, Copy)]
enum Part {
    Pattern,
    That,
    Topic,
}

/// A match: the input path (original case) and where its wildcards fell.
struct Match {
    words: Vec<String>,
    stars: Stars,
}

impl Match {
    /// The `index`-th (1-based) wildcard text of `part`.
    fn star(&self, part: Part, index: usize) -> String {
        let that = self
            .words
            .iter()
            .position(|w| w == THAT)
            .unwrap_or(self.words.len());
        let topic = self
            .words
            .iter()
            .position(|w| w == TOPIC)
            .unwrap_or(self.words.len());
        let (lo, hi) = match part {
            Part::Pattern => (0, that),
            Part::That => (that + 1, topic),
            Part::Topic => (topic + 1, self.words.len()),
        };
        self.stars
            .ranges
            .iter()
            .filter(|(a, b)| *a >= lo && *b <= hi)
            .nth(index.saturating_sub(1))
            .map(|&(a, b)| {
                let w: Vec<&str> = self.words[a..b]
                    .iter()
                    .map(String::as_str)
                    .filter(|w| *w != NOTHING)
                    .collect();
                w.join(" ")
            })
            .unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bot(categories: &str) -> Bot {
        let mut b = Bot::new(
            parse_properties("name=Kay\ngender=female\n# a comment\n"),
            7,
        );
        let w = b.add_text(&format!("<aiml>{categories}</aiml>"), Path::new("t.aiml"));
        assert!(w.is_empty(), "{w:?}");
        b
    }

    fn chat(b: &mut Bot, inputs: &[&str]) -> Vec<String> {
        let mut s = Session::new("test");
        inputs.iter().map(|i| b.respond(&mut s, i)).collect()
    }

    fn cat(p: &str, t: &str) -> String {
        format!("<category><pattern>{p}</pattern><template>{t}</template></category>")
    }

    #[test]
    fn stars_srai_sr_and_normalisation() {
        let mut b = bot(&[
            cat("MY NAME IS *", "Hello <star/>."),
            cat("CALL ME *", "<srai>MY NAME IS <star/></srai>"),
            cat("I AM *", "<sr/>"),
            cat("*", "Noted."),
            cat("_ LIKES *", "<star index=\"1\"/> likes <star index=\"2\"/>"),
        ]
        .concat());
        assert_eq!(
            chat(
                &mut b,
                &[
                    "my name is Ada",
                    "Call me Ada Lovelace!",
                    "I am hungry",
                    "Bob likes red cars"
                ]
            ),
            [
                "Hello Ada.",
                "Hello Ada Lovelace.",
                "Noted.",
                "Bob likes red cars"
            ]
        );
        // Two sentences, two answers joined by two spaces (python-aiml's joining); contractions
        // are expanded before matching.
        assert_eq!(
            chat(&mut b, &["My name is Ada. I'm hungry"]),
            ["Hello Ada.  Noted."]
        );
    }

    #[test]
    fn set_get_think_bot_and_conditions() {
        let mut b = bot(&[
            cat("I LIKE *", "<think><set name=\"likes\"><star/></set></think>OK."),
            cat("WHAT DO I LIKE", "You like <get name=\"likes\"/>."),
            cat("WHO ARE YOU", "I am <bot name=\"name\"/>."),
            cat("MOOD *", "<think><set name=\"mood\"><star/></set></think><condition name=\"mood\"><li value=\"happy\">Yay!</li><li value=\"sad\">Oh no.</li><li>Hm.</li></condition>"),
            cat("CHECK", "<condition><li name=\"likes\" value=\"CATS\">cat person</li><li>no idea</li></condition>"),
            cat("BLOCK", "<condition name=\"mood\" value=\"happy\">still happy</condition>"),
        ]
        .concat());
        assert_eq!(
            chat(
                &mut b,
                &[
                    "I like cats",
                    "what do I like",
                    "who are you",
                    "mood happy",
                    "block",
                    "mood sad",
                    "mood meh",
                    "check"
                ]
            ),
            [
                "OK.",
                "You like cats.",
                "I am Kay.",
                "Yay!",
                "still happy",
                "Oh no.",
                "Hm.",
                "cat person"
            ]
        );
    }

    #[test]
    fn that_topic_input_and_history() {
        let mut b = bot(&[
            cat("HI", "Do you like cats?"),
            "<category><pattern>YES</pattern><that>DO YOU LIKE CATS</that><template>Me too.</template></category>".into(),
            cat("YES", "Yes what?"),
            cat("TALK ABOUT *", "<think><set name=\"topic\"><star/></set></think>OK, <star/>."),
            "<topic name=\"BIG *\"><category><pattern>*</pattern><template>Woof about <topicstar/>, you said <input/>.</template></category></topic>".into(),
            cat("*", "Hm."),
        ]
        .concat());
        assert_eq!(
            chat(
                &mut b,
                &["hi", "yes", "yes", "talk about big dogs", "bones"]
            ),
            [
                "Do you like cats?",
                "Me too.",
                "Yes what?",
                "OK, big dogs.",
                "Woof about dogs, you said bones."
            ]
        );
    }

    #[test]
    fn text_transforms_and_person() {
        let mut b = bot(&[
            cat("UP *", "<uppercase><star/></uppercase>"),
            cat("FORMAL *", "<formal><star/></formal>"),
            cat("SENT *", "<sentence><star/></sentence>"),
            cat("SAY *", "You said <person2/>."),
            cat("HE *", "<person><star/></person>"),
            cat("GENDER *", "<gender/>"),
        ]
        .concat());
        assert_eq!(
            chat(
                &mut b,
                &[
                    "up hello there",
                    "formal ada lovelace",
                    "sent hello world",
                    "say I love my robot",
                    "he gave me his book",
                    "gender she likes him"
                ]
            ),
            [
                "HELLO THERE",
                "Ada Lovelace",
                "Hello world",
                "You said you love your robot.",
                "gave him my book",
                "he likes her"
            ]
        );
    }

    #[test]
    fn an_srai_loop_ends_empty_with_a_warning() {
        let mut b = bot(&[cat("A", "<srai>B</srai>"), cat("B", "<srai>A</srai>")].concat());
        assert_eq!(chat(&mut b, &["a"]), [""]);
        assert!(
            b.warnings[0].contains("srai recursion deeper than 64"),
            "{:?}",
            b.warnings
        );
    }

    #[test]
    fn random_is_seeded_and_system_never_runs() {
        let text = [
            cat("PICK", "<random><li>a</li><li>b</li><li>c</li></random>"),
            cat(
                "RUN",
                "x<system>touch /tmp/adverb-should-not-exist</system>y",
            ),
        ]
        .concat();
        let picks = |seed| {
            let mut b = Bot::new(BTreeMap::new(), seed);
            b.add_text(&format!("<aiml>{text}</aiml>"), Path::new("t.aiml"));
            chat(&mut b, &["pick", "pick", "pick", "pick", "pick", "pick"])
        };
        assert_eq!(picks(1), picks(1));
        let mut b = bot(&text);
        assert_eq!(chat(&mut b, &["run"]), ["xy"]);
        assert!(!Path::new("/tmp/adverb-should-not-exist").exists());
        assert!(b.warnings.iter().any(|w| w.contains("never executed")));
    }

    #[test]
    fn sessions_serialise() {
        let mut b = bot(&cat(
            "I LIKE *",
            "<think><set name=\"likes\"><star/></set></think>OK.",
        ));
        let mut s = Session::new("ada");
        b.respond(&mut s, "I like tea");
        let json = serde_json::to_string(&s).unwrap();
        let back: Session = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.predicates["likes"], "tea");
        assert_eq!(back.inputs.back().unwrap(), "I like tea");
    }

    #[test]
    fn learn_loads_a_file_once_a_session_and_costs_an_srai() {
        let dir = tempfile::tempdir().unwrap();
        let many: String = (0..200)
            .map(|i| {
                format!("<category><pattern>EXTRA {i}</pattern><template>{i}</template></category>")
            })
            .collect();
        std::fs::write(
            dir.path().join("extra.aiml"),
            format!("<aiml>{many}</aiml>"),
        )
        .unwrap();
        // Every call learns it again, and the srai recursion calls it hundreds of times.
        std::fs::write(
            dir.path().join("main.aiml"),
            "<aiml><category><pattern>LEARN *</pattern><template><learn>extra.aiml</learn>\
             <srai>LEARN <star/></srai></template></category></aiml>",
        )
        .unwrap();
        let mut b = Bot::new(BTreeMap::new(), 1);
        b.load_dir(dir.path()).unwrap();
        let before = b.size();
        let mut s = Session::new("test");
        for _ in 0..20 {
            b.respond(&mut s, "learn now");
        }
        // The file's 200 categories, added once, not once per call.
        assert_eq!(b.size(), before + 200);
        assert_eq!(b.respond(&mut s, "extra 7"), "7");
    }
}
