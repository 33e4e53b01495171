//! Entry points: read a case folder or file, and turn toml's own errors into `CaseError`s.

use super::build::build;
use super::ctx::Ctx;
use super::error::CaseError;
use super::locate::line_of_offset;
use super::model::Scene;
use super::raw::RawCase;
use std::path::{Path, PathBuf};

/// Loads a case: `path` is a case folder (read `<dir>/case.toml`) or a `.toml` file.
pub fn load(path: &Path) -> Result<Scene, CaseError> {
    load_with(path, &[]).map(|(scene, _)| scene)
}

/// `load` with the `--set PATH=VALUE` edits of `sets` applied to the text first
/// (`overrides`); returns the scene and the edited text.
pub fn load_with(path: &Path, sets: &[String]) -> Result<(Scene, String), CaseError> {
    let file: PathBuf = if path.is_dir() {
        path.join("case.toml")
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|e| {
        let hint = if path.is_dir() {
            "a case folder must hold case.toml; or pass the .toml file itself"
        } else {
            "pass a case folder (holding case.toml) or a .toml file"
        };
        CaseError::new(&file, format!("cannot read the case file: {e}")).hint(hint)
    })?;
    let text = super::overrides::apply(&text, &file, sets)?;
    let scene = load_str(&text, &file).map_err(|e| {
        if sets.is_empty() {
            return e;
        }
        // Line numbers are those of the edited text: say so.
        let edits = format!("in the case as edited by --set {}", sets.join(" --set "));
        let hint = match &e.hint {
            Some(h) => format!("{h} ({edits})"),
            None => edits,
        };
        e.hint(hint)
    })?;
    Ok((scene, text))
}

/// Loads a case from its text; `case_file` names it in messages and anchors relative paths.
pub fn load_str(text: &str, case_file: &Path) -> Result<Scene, CaseError> {
    let dir = match case_file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if let Err(e) = toml_edit::ImDocument::parse(text) {
        let line = e.span().map(|s| line_of_offset(text, s.start));
        return Err(CaseError::new(case_file, format!("TOML syntax error: {}", e.message()))
            .line(line)
            .hint("fix the TOML syntax: text values in quotes, vectors as [x, y, z], tables as [name], repeated tables as [[name]]"));
    }
    let ctx = Ctx::new(case_file, dir, text);
    let raw: RawCase = toml::from_str(text).map_err(|e| serde_error(&ctx, text, &e))?;
    build(&ctx, raw)
}

/// toml reports the span of the offending key or value; find the key path and line from it.
fn serde_error(ctx: &Ctx, text: &str, e: &toml::de::Error) -> CaseError {
    let message = e.message().to_string();
    let span = e.span();
    let mut key = span.as_ref().and_then(|s| ctx.loc.path_at(s.start));
    let line = span.as_ref().map(|s| line_of_offset(text, s.start));
    // "missing field `end`" points at the table; name the key that is missing.
    if let Some(field) = message
        .strip_prefix("missing field `")
        .and_then(|m| m.strip_suffix('`'))
    {
        key = Some(match key {
            Some(k) => format!("{k}.{field}"),
            None => field.to_string(),
        });
    }
    let hint = if message.starts_with("unknown field") {
        "remove the key or fix its spelling (docs/case-file.md lists every key)"
    } else if message.starts_with("missing field") {
        "add the key (docs/case-file.md lists every key with its units)"
    } else if message.starts_with("invalid type") {
        "numbers are written without quotes, names in quotes, vectors as [x, y, z]"
    } else if message.starts_with("invalid length") {
        "vectors have three components: [x, y, z]"
    } else if message.starts_with("unknown variant") {
        "use one of the values listed"
    } else if message.starts_with("invalid value") {
        "see docs/case-file.md for the allowed values"
    } else {
        "see docs/case-file.md"
    };
    let mut err = CaseError::new(ctx.file, message).line(line).hint(hint);
    if let Some(k) = key {
        err = err.key(k);
    }
    err
}
