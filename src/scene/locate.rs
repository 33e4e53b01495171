//! Where a key is in the case file, and which key is at a byte offset.
//!
//! serde gives us values without positions, so validation errors find the line of a key path
//! (`particles.fill[0].species[1].count`) in a span-keeping `toml_edit` parse of the same text.
//! The reverse direction names the key of a toml/serde error, which only carries a byte span.

use std::ops::Range;
use toml_edit::{ImDocument, Item, Table, Value};

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// A node of the parsed document; tables and values are different types in toml_edit.
#[derive(Clone, Copy)]
enum Node<'a> {
    Item(&'a Item),
    /// An element of an array of tables (toml_edit hands those out as `&Table`, not `&Item`).
    Table(&'a Table),
    Value(&'a Value),
}

/// A child of a node: the path step, the span of its key (tables only), and the node.
struct Child<'a> {
    seg: Seg,
    key_span: Option<Range<usize>>,
    node: Node<'a>,
}

pub struct Locator<'t> {
    text: &'t str,
    doc: Option<ImDocument<&'t str>>,
}

impl<'t> Locator<'t> {
    /// A locator over `text`; if the text does not parse, lookups fall back to "unknown".
    pub fn new(text: &'t str) -> Self {
        Locator {
            text,
            doc: ImDocument::parse(text).ok(),
        }
    }

    /// 1-based line of a byte offset.
    pub fn line_of_offset(&self, offset: usize) -> usize {
        line_of_offset(self.text, offset)
    }

    /// The line of a key path, or of its nearest ancestor that is written in the file
    /// (a key left at its default is reported at the table that would hold it).
    pub fn line_of(&self, path: &str) -> Option<usize> {
        let doc = self.doc.as_ref()?;
        let mut node = Node::Item(doc.as_item());
        let mut best: Option<usize> = None;
        for seg in parse_path(path) {
            let Some(child) = children(node).into_iter().find(|c| c.seg == seg) else {
                break;
            };
            let span = child.key_span.clone().or_else(|| own_span(child.node));
            if let Some(span) = span {
                best = Some(span.start);
            }
            node = child.node;
        }
        best.map(|o| self.line_of_offset(o))
    }

    /// The value of a key path exactly as written in the file (strings keep their quotes).
    pub fn value_text(&self, path: &str) -> Option<&'t str> {
        let doc = self.doc.as_ref()?;
        let mut node = Node::Item(doc.as_item());
        for seg in parse_path(path) {
            node = children(node).into_iter().find(|c| c.seg == seg)?.node;
        }
        let span = match node {
            Node::Item(Item::Value(v)) | Node::Value(v) => v.span()?,
            _ => return None,
        };
        self.text.get(span)
    }

    /// The key path (with indices) of the innermost key whose text contains `offset`.
    pub fn path_at(&self, offset: usize) -> Option<String> {
        let doc = self.doc.as_ref()?;
        let mut node = Node::Item(doc.as_item());
        let mut segs = Vec::new();
        'descend: loop {
            for child in children(node) {
                let in_key = child.key_span.as_ref().is_some_and(|s| contains(s, offset));
                let in_node = extent(child.node).is_some_and(|s| contains(&s, offset));
                if in_key || in_node {
                    segs.push(child.seg);
                    if in_key {
                        break 'descend;
                    }
                    node = child.node;
                    continue 'descend;
                }
            }
            break;
        }
        if segs.is_empty() {
            None
        } else {
            Some(format_path(&segs))
        }
    }
}

pub fn line_of_offset(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    1 + text.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count()
}

fn contains(span: &Range<usize>, offset: usize) -> bool {
    // A zero-width span (end of file) still claims its offset.
    span.start <= offset && (offset < span.end || span.start == span.end && offset == span.start)
}

fn parse_path(path: &str) -> Vec<Seg> {
    let mut segs = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !name.is_empty() {
            segs.push(Seg::Key(name.to_string()));
        }
        while let Some(close) = rest.find(']') {
            if let Some(Ok(i)) = rest.get(1..close).map(str::parse) {
                segs.push(Seg::Index(i));
            }
            rest = rest.get(close + 1..).unwrap_or("");
        }
    }
    segs
}

fn format_path(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

fn own_span(node: Node) -> Option<Range<usize>> {
    match node {
        Node::Item(item) => item.span(),
        Node::Table(table) => table.span(),
        Node::Value(value) => value.span(),
    }
}

/// The span of a node together with everything inside it (a `[table]` header's span does not
/// cover the sub-tables written after it).
fn extent(node: Node) -> Option<Range<usize>> {
    let mut acc = own_span(node);
    for child in children(node) {
        for span in [child.key_span.clone(), extent(child.node)].into_iter().flatten() {
            acc = Some(match acc {
                Some(a) => a.start.min(span.start)..a.end.max(span.end),
                None => span,
            });
        }
    }
    acc
}

fn children(node: Node) -> Vec<Child> {
    match node {
        Node::Item(Item::Table(table)) | Node::Table(table) => table
            .iter()
            .filter_map(|(k, _)| table.get_key_value(k))
            .map(|(key, item)| Child {
                seg: Seg::Key(key.get().to_string()),
                key_span: key.span(),
                node: Node::Item(item),
            })
            .collect(),
        Node::Item(Item::ArrayOfTables(array)) => array
            .iter()
            .enumerate()
            .map(|(i, table)| Child {
                seg: Seg::Index(i),
                key_span: None,
                node: Node::Table(table),
            })
            .collect(),
        Node::Item(Item::Value(value)) => children(Node::Value(value)),
        Node::Item(Item::None) => Vec::new(),
        Node::Value(Value::Array(array)) => array
            .iter()
            .enumerate()
            .map(|(i, v)| Child {
                seg: Seg::Index(i),
                key_span: None,
                node: Node::Value(v),
            })
            .collect(),
        Node::Value(Value::InlineTable(table)) => table
            .iter()
            .filter_map(|(k, _)| table.get_key_value(k))
            .filter_map(|(key, item)| {
                item.as_value().map(|v| Child {
                    seg: Seg::Key(key.get().to_string()),
                    key_span: key.span(),
                    node: Node::Value(v),
                })
            })
            .collect(),
        Node::Value(_) => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"name = "x"

[domain]
min = [0.0, 0.0, 0.0]

[[materials]]
name = "a"

[[materials]]
name = "b"
restitution = 1.5

[[particles.fill]]
region_min = [0, 0, 0]
[[particles.fill.species]]
count = 1
[[particles.fill.species]]
count = 2
diameter = { distribution = "uniform", min = 1 }
"#;

    #[test]
    fn finds_lines_of_key_paths() {
        let l = Locator::new(TEXT);
        assert_eq!(l.line_of("name"), Some(1));
        assert_eq!(l.line_of("domain"), Some(3));
        assert_eq!(l.line_of("domain.min"), Some(4));
        assert_eq!(l.line_of("domain.min[2]"), Some(4));
        assert_eq!(l.line_of("materials[1]"), Some(9));
        assert_eq!(l.line_of("materials[1].restitution"), Some(11));
        // A key left at its default: the line of the table that would hold it.
        assert_eq!(l.line_of("materials[1].friction"), Some(9));
        assert_eq!(l.line_of("particles.fill[0].species[1].count"), Some(18));
        assert_eq!(l.line_of("particles.fill[0].species[1].diameter.min"), Some(19));
        assert_eq!(l.line_of("nothing.here"), None);
        assert_eq!(l.value_text("materials[1].restitution"), Some("1.5"));
        assert_eq!(l.value_text("materials[1].name"), Some("\"b\""));
        assert_eq!(l.value_text("domain.min[1]"), Some("0.0"));
        assert_eq!(l.value_text("domain"), None);
    }

    #[test]
    fn finds_key_paths_at_offsets() {
        let l = Locator::new(TEXT);
        let at = |needle: &str| l.path_at(TEXT.find(needle).unwrap());
        assert_eq!(at("1.5").as_deref(), Some("materials[1].restitution"));
        assert_eq!(at("count = 2").as_deref(), Some("particles.fill[0].species[1].count"));
        assert_eq!(
            at("min = 1").as_deref(),
            Some("particles.fill[0].species[1].diameter.min")
        );
        assert_eq!(at("0.0, 0.0]").as_deref(), Some("domain.min[1]"));
    }

    #[test]
    fn unparsable_text_has_no_lines() {
        let l = Locator::new("[[[");
        assert_eq!(l.line_of("a"), None);
        assert_eq!(l.path_at(1), None);
        assert_eq!(l.line_of_offset(10), 1);
    }
}
