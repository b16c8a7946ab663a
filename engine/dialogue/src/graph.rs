//! The graphmaster: every category's path (pattern words, `<THAT>`, that words, `<TOPIC>`, topic
//! words) in one tree, matched word by word with `_` before exact words before `*`, each
//! wildcard taking one word or more, backtracking when a branch fails.

use std::collections::{HashMap, HashSet};

/// Separates the pattern from the that part of a path.
pub const THAT: &str = "<THAT>";
/// Separates the that part from the topic part of a path.
pub const TOPIC: &str = "<TOPIC>";

const NONE: u32 = u32::MAX;

/// A node: its wildcard children and template (`NONE` when absent). Exact-word children live in
/// the graph's one edge map, keyed by (node, interned word): ALICE has ~94k categories and a
/// map per node cost more memory than the rest of the bot.
#[derive(Debug, Clone, Copy)]
struct Node {
    underscore: u32,
    star: u32,
    template: u32,
}

impl Default for Node {
    fn default() -> Self {
        Node {
            underscore: NONE,
            star: NONE,
            template: NONE,
        }
    }
}

fn some(x: u32) -> Option<usize> {
    (x != NONE).then_some(x as usize)
}

/// Where the wildcards of a match fell: word ranges of the input path, by part.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Stars {
    /// `(start, end)` word ranges (end exclusive) into the path, in order.
    pub ranges: Vec<(usize, usize)>,
}

/// The tree.
#[derive(Debug, Clone)]
pub struct Graph {
    nodes: Vec<Node>,
    words: HashMap<String, u32>,
    edges: HashMap<(u32, u32), u32>,
}

impl Default for Graph {
    fn default() -> Self {
        Graph {
            nodes: vec![Node::default()],
            words: HashMap::new(),
            edges: HashMap::new(),
        }
    }
}

impl Graph {
    fn new_node(&mut self) -> u32 {
        self.nodes.push(Node::default());
        (self.nodes.len() - 1) as u32
    }

    /// Adds a path ending in `template`; a path already there gets the new template (later
    /// files win). Returns the template it replaced, if any.
    pub fn insert(&mut self, path: &[String], template: usize) -> Option<usize> {
        let mut at = 0u32;
        for w in path {
            at = match w.as_str() {
                "_" | "*" => {
                    let slot = if w == "_" {
                        self.nodes[at as usize].underscore
                    } else {
                        self.nodes[at as usize].star
                    };
                    if slot != NONE {
                        slot
                    } else {
                        let n = self.new_node();
                        let node = &mut self.nodes[at as usize];
                        if w == "_" {
                            node.underscore = n
                        } else {
                            node.star = n
                        }
                        n
                    }
                }
                _ => {
                    let next_word = self.words.len() as u32;
                    let word = *self.words.entry(w.clone()).or_insert(next_word);
                    match self.edges.get(&(at, word)) {
                        Some(&n) => n,
                        None => {
                            let n = self.new_node();
                            self.edges.insert((at, word), n);
                            n
                        }
                    }
                }
            };
        }
        let old = std::mem::replace(&mut self.nodes[at as usize].template, template as u32);
        some(old)
    }

    /// The template whose path matches `path` best, with where its wildcards fell, taking at
    /// most `steps` of the caller's budget (what is used is taken off it). `Err` when the
    /// budget runs out first.
    pub fn find(
        &self,
        path: &[&str],
        steps: &mut usize,
    ) -> Result<Option<(usize, Stars)>, TooManySteps> {
        let ids: Vec<u32> = path
            .iter()
            .map(|w| self.words.get(*w).copied().unwrap_or(NONE))
            .collect();
        // Where each position's part ends: a wildcard takes words up to (not including) the
        // next `<THAT>` or `<TOPIC>`. Found once here, not by a scan at every step.
        let mut part_ends = vec![path.len(); path.len()];
        for i in (0..path.len()).rev() {
            if path[i] == THAT || path[i] == TOPIC {
                part_ends[i] = i;
            } else if i + 1 < path.len() {
                part_ends[i] = part_ends[i + 1];
            }
        }
        let mut search = Search {
            path,
            ids: &ids,
            part_ends: &part_ends,
            stars: Vec::new(),
            failed: HashSet::new(),
            steps_left: *steps,
        };
        let found = self.walk(0, 0, &mut search);
        *steps = search.steps_left;
        if search.steps_left == 0 {
            return Err(TooManySteps);
        }
        let ranges = search.stars;
        Ok(found.map(|t| (t, Stars { ranges })))
    }

    /// The best match from `node` at input word `i`. Whether a (node, word) pair can match
    /// does not depend on how the wildcards before it fell, so a pair that failed once is not
    /// tried again: with that, `* * … * ZZZ` against a long input is polynomial, not
    /// exponential, and the first match found is the same.
    fn walk(&self, node: usize, i: usize, search: &mut Search<'_>) -> Option<usize> {
        if search.steps_left == 0 || search.failed.contains(&(node, i)) {
            return None;
        }
        search.steps_left -= 1;
        let found = self.walk_from(node, i, search);
        if found.is_none() {
            search.failed.insert((node, i));
        }
        found
    }

    fn walk_from(&self, node: usize, i: usize, search: &mut Search<'_>) -> Option<usize> {
        let (path, ids) = (search.path, search.ids);
        let n = self.nodes[node];
        if i == path.len() {
            return some(n.template);
        }
        let part_end = search.part_ends[i];
        let marker = part_end == i;
        let wildcard = |child: u32, search: &mut Search<'_>| {
            let child = some(child)?;
            if marker {
                return None;
            }
            for end in i + 1..=part_end {
                search.stars.push((i, end));
                if let Some(t) = self.walk(child, end, search) {
                    return Some(t);
                }
                search.stars.pop();
            }
            None
        };
        if let Some(t) = wildcard(n.underscore, search) {
            return Some(t);
        }
        if ids[i] != NONE
            && let Some(&child) = self.edges.get(&(node as u32, ids[i]))
            && let Some(t) = self.walk(child as usize, i + 1, search)
        {
            return Some(t);
        }
        wildcard(n.star, search)
    }
}

/// A match under way.
struct Search<'a> {
    path: &'a [&'a str],
    ids: &'a [u32],
    part_ends: &'a [usize],
    stars: Vec<(usize, usize)>,
    /// (node, input word) pairs known not to match.
    failed: HashSet<(usize, usize)>,
    steps_left: usize,
}

/// A match gave up: its budget of steps ran out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooManySteps;

#[cfg(test)]
mod tests {
    use super::*;

    fn path(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn priority_underscore_word_star_with_backtracking() {
        let mut g = Graph::default();
        g.insert(&path("HELLO * <THAT> * <TOPIC> *"), 1);
        g.insert(&path("HELLO ROBOT <THAT> * <TOPIC> *"), 2);
        g.insert(&path("_ ROBOT <THAT> * <TOPIC> *"), 3);
        g.insert(&path("* <THAT> * <TOPIC> *"), 4);
        g.insert(&path("HELLO * FRIEND <THAT> * <TOPIC> *"), 5);
        let find = |s: &str| {
            g.find(&s.split_whitespace().collect::<Vec<_>>(), &mut 1_000_000)
                .unwrap()
                .map(|(t, _)| t)
        };
        // _ ROBOT beats HELLO ROBOT.
        assert_eq!(find("HELLO ROBOT <THAT> X <TOPIC> Y"), Some(3));
        assert_eq!(find("HELLO THERE <THAT> X <TOPIC> Y"), Some(1));
        // HELLO * FRIEND needs backtracking past HELLO *'s shorter match.
        assert_eq!(find("HELLO MY GOOD FRIEND <THAT> X <TOPIC> Y"), Some(5));
        assert_eq!(find("GOODBYE <THAT> X <TOPIC> Y"), Some(4));
        // A wildcard takes at least one word.
        assert_eq!(find("HELLO <THAT> X <TOPIC> Y"), Some(4));
    }

    #[test]
    fn twelve_stars_and_a_missing_word_end_at_once() {
        let mut g = Graph::default();
        let pattern = format!("{} ZZZ <THAT> * <TOPIC> *", ["*"; 12].join(" "));
        g.insert(&path(&pattern), 1);
        let input = format!("{} <THAT> X <TOPIC> Y", vec!["W"; 60].join(" "));
        let words: Vec<&str> = input.split(' ').collect();
        let mut steps = 1_000_000;
        assert_eq!(g.find(&words, &mut steps), Ok(None));
        // The time bound, in work rather than wall time: a (node, word) pair that failed is
        // not walked again, so no more steps than pairs (without that, C(60, 12) ≈ 1.4e12).
        let pairs = g.nodes.len() * (words.len() + 1);
        let used = 1_000_000 - steps;
        assert!(used <= pairs, "{used} steps for {pairs} (node, word) pairs");
        let input = format!("{} ZZZ <THAT> X <TOPIC> Y", vec!["W"; 60].join(" "));
        let words: Vec<&str> = input.split(' ').collect();
        assert_eq!(
            g.find(&words, &mut 1_000_000).unwrap().map(|(t, _)| t),
            Some(1)
        );
    }

    #[test]
    fn stars_by_part_and_later_wins() {
        let mut g = Graph::default();
        assert_eq!(
            g.insert(&path("I LIKE * <THAT> DO YOU LIKE * <TOPIC> *"), 1),
            None
        );
        assert_eq!(
            g.insert(&path("I LIKE * <THAT> DO YOU LIKE * <TOPIC> *"), 2),
            Some(1)
        );
        let p: Vec<&str> = "I LIKE RED CARS <THAT> DO YOU LIKE CARS <TOPIC> MOTORS"
            .split(' ')
            .collect();
        let (t, stars) = g.find(&p, &mut 1_000_000).unwrap().unwrap();
        assert_eq!(t, 2);
        // I0 LIKE1 RED2 CARS3 <THAT>4 DO5 YOU6 LIKE7 CARS8 <TOPIC>9 MOTORS10
        assert_eq!(stars.ranges, vec![(2, 4), (8, 9), (10, 11)]);
    }
}
