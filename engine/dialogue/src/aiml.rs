//! Reading AIML 1.0 / 1.0.1 files (quick-xml) into categories: pattern, that, topic, template.
//! A malformed category is reported with file:line and skipped; the rest of the file loads. A
//! file whose XML breaks stops at the break, keeping every category before it.

use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};
use quick_xml::reader::Reader;

/// A template node: text, or an element with attributes and children.
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    Text(String),
    Elem(Elem),
}

/// An element of a template.
#[derive(Debug, Clone, PartialEq)]
pub struct Elem {
    /// The tag name, lower case.
    pub name: String,
    /// Its attributes, in order.
    pub attrs: Vec<(String, String)>,
    /// What it encloses.
    pub children: Vec<Node>,
    /// Where it starts (1-based line).
    pub line: usize,
}

impl Elem {
    /// The value of attribute `name`.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// One category, its paths already split into words (upper case; `*` and `_` are wildcards).
#[derive(Debug, Clone, PartialEq)]
pub struct Category {
    pub pattern: Vec<String>,
    pub that: Vec<String>,
    pub topic: Vec<String>,
    pub template: Vec<Node>,
    /// Where it was defined.
    pub file: PathBuf,
    pub line: usize,
}

/// A problem in an AIML file; the category (or the rest of the file) was skipped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}:{line}: {message}", file.display())]
pub struct AimlWarning {
    pub file: PathBuf,
    pub line: usize,
    pub message: String,
}

/// Line numbers of byte offsets that mostly move forward, counted incrementally (a large file
/// has tens of thousands of elements).
struct Lines<'a> {
    text: &'a [u8],
    offset: usize,
    line: usize,
}

impl Lines<'_> {
    fn at(&mut self, offset: usize) -> usize {
        let offset = offset.min(self.text.len());
        if offset < self.offset {
            self.offset = 0;
            self.line = 1;
        }
        self.line += self.text[self.offset..offset]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.offset = offset;
        self.line
    }
}

fn element(start: &BytesStart<'_>, line: usize) -> Elem {
    let name = start.local_name().as_ref().to_lowercase();
    let attrs = start
        .attributes()
        .flatten()
        .map(|a| {
            let key = a.key.local_name().as_ref().to_lowercase();
            let value = a
                .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .map(|v| v.into_owned())
                .unwrap_or_else(|_| a.value.to_string());
            (key, value)
        })
        .collect();
    Elem {
        name,
        attrs,
        children: Vec::new(),
        line,
    }
}

fn entity(name: &str) -> Option<char> {
    Some(match name {
        "lt" => '<',
        "gt" => '>',
        "amp" => '&',
        "quot" => '"',
        "apos" => '\'',
        "nbsp" => ' ',
        _ => return None,
    })
}

/// Parses a whole document into its top-level nodes; on broken XML, what came before the break
/// and a warning.
pub fn parse_document(text: &str, file: &Path) -> (Vec<Node>, Option<AimlWarning>) {
    let mut reader = Reader::from_str(text);
    let mut lines = Lines {
        text: text.as_bytes(),
        offset: 0,
        line: 1,
    };
    reader.config_mut().check_end_names = true;
    let mut stack: Vec<Elem> = vec![Elem {
        name: String::new(),
        attrs: vec![],
        children: vec![],
        line: 1,
    }];
    let push = |stack: &mut Vec<Elem>, node: Node| {
        let top = stack.last_mut().expect("the document root");
        match (&node, top.children.last_mut()) {
            (Node::Text(t), Some(Node::Text(prev))) => prev.push_str(t),
            _ => top.children.push(node),
        }
    };
    loop {
        let at = reader.buffer_position() as usize;
        match reader.read_event() {
            Ok(Event::Start(_)) if stack.len() > adverb_limits::MAX_NESTING => {
                // Templates are evaluated (and dropped) recursively: a deeper tree could
                // overflow the stack, so it ends the file like malformed XML.
                let line = lines.at(at);
                let message = format!(
                    "elements nested deeper than {}; the rest of the file is skipped",
                    adverb_limits::MAX_NESTING
                );
                return abandon(stack, file, line, message);
            }
            Ok(Event::Start(s)) => stack.push(element(&s, lines.at(at))),
            Ok(Event::Empty(s)) => {
                let e = element(&s, lines.at(at));
                push(&mut stack, Node::Elem(e));
            }
            Ok(Event::End(_)) => {
                if stack.len() > 1 {
                    let e = stack.pop().expect("checked");
                    push(&mut stack, Node::Elem(e));
                }
            }
            Ok(Event::Text(t)) => push(&mut stack, Node::Text(t.into_inner().into_owned())),
            Ok(Event::CData(t)) => push(&mut stack, Node::Text(t.into_inner().into_owned())),
            Ok(Event::GeneralRef(r)) => {
                let name = r.into_inner().into_owned();
                let c = match name.strip_prefix('#') {
                    Some(code) => {
                        let n = match code.strip_prefix(['x', 'X']) {
                            Some(hex) => u32::from_str_radix(hex, 16).ok(),
                            None => code.parse().ok(),
                        };
                        n.and_then(char::from_u32)
                    }
                    None => entity(&name),
                };
                push(
                    &mut stack,
                    Node::Text(c.map_or(format!("&{name};"), String::from)),
                );
            }
            Ok(Event::Eof) => break,
            Ok(_) => {}
            Err(e) => {
                let line = lines.at(reader.error_position() as usize);
                let message = format!("not well-formed XML ({e}); the rest of the file is skipped");
                return abandon(stack, file, line, message);
            }
        }
    }
    (stack.pop().expect("root").children, None)
}

/// Stops reading a file at `line`: the category open there is dropped, and what is open around
/// it closed, so the categories read so far are kept.
fn abandon(
    mut stack: Vec<Elem>,
    file: &Path,
    line: usize,
    message: String,
) -> (Vec<Node>, Option<AimlWarning>) {
    if let Some(i) = stack.iter().position(|e| e.name == "category") {
        stack.truncate(i);
    }
    while stack.len() > 1 {
        let e = stack.pop().expect("checked");
        stack
            .last_mut()
            .expect("the document root")
            .children
            .push(Node::Elem(e));
    }
    let warning = AimlWarning {
        file: file.to_path_buf(),
        line,
        message,
    };
    (stack.pop().expect("root").children, Some(warning))
}

/// The words of a pattern-side element (pattern, that, or a topic name): text upper-cased and
/// split; `<bot name="x"/>` becomes the bot property's words.
fn path_words(nodes: &[Node], bot: &dyn Fn(&str) -> String) -> Result<Vec<String>, String> {
    let mut text = String::new();
    for n in nodes {
        match n {
            Node::Text(t) => text.push_str(t),
            Node::Elem(e) if e.name == "bot" => {
                text.push(' ');
                text.push_str(&bot(e.attr("name").unwrap_or("")));
                text.push(' ');
            }
            Node::Elem(e) => return Err(format!("<{}> is not allowed in a pattern", e.name)),
        }
    }
    Ok(text.split_whitespace().map(str::to_uppercase).collect())
}

/// Every category of a document, with warnings for the ones skipped.
pub fn categories(
    text: &str,
    file: &Path,
    bot: &dyn Fn(&str) -> String,
) -> (Vec<Category>, Vec<AimlWarning>) {
    let (nodes, broken) = parse_document(text, file);
    let mut warnings: Vec<AimlWarning> = Vec::new();
    let mut out = Vec::new();
    let warn = |warnings: &mut Vec<AimlWarning>, line: usize, message: String| {
        warnings.push(AimlWarning {
            file: file.to_path_buf(),
            line,
            message,
        })
    };
    let Some(root) = nodes.iter().find_map(|n| match n {
        Node::Elem(e) if e.name == "aiml" => Some(e),
        _ => None,
    }) else {
        warn(&mut warnings, 1, "no <aiml> element".into());
        warnings.extend(broken);
        return (out, warnings);
    };
    let mut work: Vec<(&Elem, Vec<String>)> = Vec::new();
    for n in &root.children {
        let Node::Elem(e) = n else { continue };
        match e.name.as_str() {
            "category" => work.push((e, vec!["*".into()])),
            "topic" => {
                let topic = match e.attr("name") {
                    Some(t) => path_words(&[Node::Text(t.into())], bot).unwrap_or_default(),
                    None => {
                        warn(
                            &mut warnings,
                            e.line,
                            "<topic> without a name; skipped".into(),
                        );
                        continue;
                    }
                };
                for c in &e.children {
                    if let Node::Elem(c) = c
                        && c.name == "category"
                    {
                        work.push((c, topic.clone()));
                    }
                }
            }
            _ => {}
        }
    }
    for (e, topic) in work {
        let part = |name: &str| {
            e.children.iter().find_map(|c| match c {
                Node::Elem(x) if x.name == name => Some(x),
                _ => None,
            })
        };
        let (Some(pattern), Some(template)) = (part("pattern"), part("template")) else {
            warn(
                &mut warnings,
                e.line,
                "a category needs a <pattern> and a <template>; skipped".into(),
            );
            continue;
        };
        let words = match path_words(&pattern.children, bot) {
            Ok(w) if !w.is_empty() => w,
            Ok(_) => {
                warn(
                    &mut warnings,
                    pattern.line,
                    "empty <pattern>; category skipped".into(),
                );
                continue;
            }
            Err(m) => {
                warn(
                    &mut warnings,
                    pattern.line,
                    format!("{m}; category skipped"),
                );
                continue;
            }
        };
        let that = match part("that").map(|t| path_words(&t.children, bot)) {
            None => vec!["*".to_string()],
            Some(Ok(w)) if !w.is_empty() => w,
            Some(Ok(_)) => vec!["*".to_string()],
            Some(Err(m)) => {
                warn(&mut warnings, e.line, format!("{m}; category skipped"));
                continue;
            }
        };
        out.push(Category {
            pattern: words,
            that,
            topic: if topic.is_empty() {
                vec!["*".into()]
            } else {
                topic
            },
            template: template.children.clone(),
            file: file.to_path_buf(),
            line: e.line,
        });
    }
    warnings.extend(broken);
    (out, warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> (Vec<Category>, Vec<AimlWarning>) {
        categories(text, Path::new("t.aiml"), &|_| "ROBBY".to_string())
    }

    #[test]
    fn categories_topics_and_bot_names() {
        let (c, w) = load(
            r#"<?xml version="1.0"?>
<aiml version="1.0.1">
<category><pattern>hello <bot name="name"/></pattern><template>Hi &amp; <b>welcome</b>!</template></category>
<topic name="cats">
  <category><pattern>*</pattern><that>DO YOU LIKE CATS</that><template><star/></template></category>
</topic>
</aiml>"#,
        );
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(c[0].pattern, ["HELLO", "ROBBY"]);
        assert_eq!(
            (c[0].that.clone(), c[0].topic.clone()),
            (vec!["*".to_string()], vec!["*".to_string()])
        );
        assert_eq!(c[0].template[0], Node::Text("Hi & ".into()));
        assert_eq!(c[1].topic, ["CATS"]);
        assert_eq!(c[1].that, ["DO", "YOU", "LIKE", "CATS"]);
        assert_eq!(c[1].line, 5);
    }

    #[test]
    fn malformed_categories_are_skipped_with_file_and_line() {
        let (c, w) = load(
            "<aiml>\n<category><pattern>A</pattern></category>\n<category><pattern>B</pattern><template>b</template></category>\n<category><pattern>C <set/></pattern><template>c</template></category>\n<category><pattern>D</pattern><template>d</oops></category>\n<category><pattern>E</pattern><template>e</template></category>\n</aiml>",
        );
        assert_eq!(
            c.iter().map(|c| c.pattern[0].as_str()).collect::<Vec<_>>(),
            ["B"]
        );
        assert_eq!(w.len(), 3, "{w:?}");
        assert_eq!(
            w[0].to_string(),
            "t.aiml:2: a category needs a <pattern> and a <template>; skipped"
        );
        assert!(
            w[1].to_string()
                .starts_with("t.aiml:4: <set> is not allowed in a pattern"),
            "{}",
            w[1]
        );
        assert!(
            w[2].to_string()
                .starts_with("t.aiml:5: not well-formed XML"),
            "{}",
            w[2]
        );
    }

    #[test]
    fn garbage_never_panics() {
        for text in [
            "",
            "<",
            "<aiml",
            "<aiml><category>",
            "&#xFFFFFFFF;",
            "<aiml><topic><category/></topic></aiml>",
        ] {
            let _ = load(text);
        }
    }
}
