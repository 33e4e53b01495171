//! `--set PATH=VALUE`: edits of the case file applied to its text before it is read, so that a
//! parameter sweep is a shell loop. PATH is a dotted TOML path with array elements by index
//! (`materials.0.density`, `fluid.coupling.drag`), VALUE a TOML literal (a bare word such as
//! `wc` is taken as text). The edit keeps the file's layout, so an error the edited case
//! raises is reported as it would be in the file; a key the case does not know is refused by
//! the same validation as in the file, which names the keys it accepts.

use super::error::CaseError;
use std::path::Path;
use toml_edit::{DocumentMut, Item, Table, Value};

/// The case text with every `PATH=VALUE` of `sets` applied in order.
pub fn apply(text: &str, case_file: &Path, sets: &[String]) -> Result<String, CaseError> {
    if sets.is_empty() {
        return Ok(text.to_string());
    }
    let mut doc: DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| CaseError::new(case_file, format!("TOML syntax error: {}", e.message())))?;
    for set in sets {
        let err = |message: String, hint: &str| {
            CaseError::new(case_file, format!("--set {set}: {message}")).hint(hint.to_string())
        };
        let Some((path, value)) = set.split_once('=') else {
            return Err(err(
                "no '='".into(),
                "write --set PATH=VALUE, e.g. --set materials.0.density=2500",
            ));
        };
        let (path, value) = (path.trim(), value.trim());
        let segments: Vec<&str> = path.split('.').collect();
        if path.is_empty() || segments.iter().any(|s| s.is_empty()) {
            return Err(err(
                format!("'{path}' is not a dotted path"),
                "e.g. time.end, materials.0.density",
            ));
        }
        let value = literal(value).ok_or_else(|| {
            err(
                format!("'{value}' is not a TOML value"),
                "numbers as 2500 or 1e-3, text as wc or '\"wc\"', vectors as '[0, 0, -9.81]', true/false",
            )
        })?;
        set_path(doc.as_item_mut(), &segments, value, 0)
            .map_err(|m| err(m, "PATH names keys of the case file; indices count from 0"))?;
    }
    Ok(doc.to_string())
}

/// `new` with the spacing and comments around `old`, so an edit keeps the file's layout.
fn keeping_decor(old: Option<&Value>, mut new: Value) -> Value {
    if let Some(old) = old {
        *new.decor_mut() = old.decor().clone();
    }
    new
}

fn entries(here: &str, len: usize, i: usize) -> String {
    let noun = if len == 1 { "entry" } else { "entries" };
    format!("{here} has {len} {noun}, not {}", i + 1)
}

/// A TOML literal, or a bare word (letters, digits, `_`, `-`, starting with a letter) as text.
fn literal(s: &str) -> Option<Value> {
    if let Ok(v) = s.parse::<Value>() {
        return Some(v);
    }
    let word = s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    word.then(|| Value::from(s))
}

/// Sets `path[at..]` below `item` to `value`; missing tables on the way are made.
fn set_path(item: &mut Item, path: &[&str], value: Value, at: usize) -> Result<(), String> {
    let seg = path[at];
    let last = at + 1 == path.len();
    let here = path[..at].join(".");
    let index = seg.parse::<usize>().ok();
    match item {
        Item::Table(t) => set_in_table(t, path, value, at),
        Item::ArrayOfTables(a) => {
            let len = a.len();
            let i = index.ok_or_else(|| format!("{here} is a list of {len} tables: index it, e.g. {here}.0"))?;
            let t = a.get_mut(i).ok_or_else(|| entries(&here, len, i))?;
            if last {
                return Err(format!("{here}.{i} is a table: set one of its keys"));
            }
            set_in_table(t, path, value, at + 1)
        }
        Item::Value(v) => set_in_value(v, path, value, at),
        Item::None => Err(format!("{here} does not exist")),
    }
}

fn set_in_table(t: &mut Table, path: &[&str], value: Value, at: usize) -> Result<(), String> {
    let seg = path[at];
    if seg.parse::<usize>().is_ok() {
        return Err(format!(
            "{} is a table, not a list: no index {seg}",
            path[..at].join(".")
        ));
    }
    if at + 1 == path.len() {
        let value = keeping_decor(t.get(seg).and_then(Item::as_value), value);
        t.insert(seg, Item::Value(value));
        return Ok(());
    }
    let next = t.entry(seg).or_insert_with(|| {
        let mut table = Table::new();
        table.set_implicit(true);
        Item::Table(table)
    });
    set_path(next, path, value, at + 1)
}

fn set_in_value(v: &mut Value, path: &[&str], value: Value, at: usize) -> Result<(), String> {
    let seg = path[at];
    let last = at + 1 == path.len();
    let here = path[..at].join(".");
    let target = match v {
        Value::Array(a) => {
            let len = a.len();
            let i = seg
                .parse::<usize>()
                .map_err(|_| format!("{here} is a list of {len}: index it, e.g. {here}.0"))?;
            a.get_mut(i).ok_or_else(|| entries(&here, len, i))?
        }
        Value::InlineTable(t) => {
            if last {
                let value = keeping_decor(t.get(seg), value);
                t.insert(seg, value);
                return Ok(());
            }
            t.entry(seg).or_insert(Value::InlineTable(Default::default()))
        }
        _ => return Err(format!("{here} is a value, not a table or list: it has no {seg}")),
    };
    if last {
        *target = keeping_decor(Some(target), value);
        return Ok(());
    }
    set_in_value(target, path, value, at + 1)
}
