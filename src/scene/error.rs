//! `CaseError`: one line that says where (file, line, key), what is wrong, and how to fix it.

use std::fmt;
use std::path::{Path, PathBuf};

/// An error in a case file (or in a CSV file it names).
///
/// `Display` is always a single line:
/// `<file>:<line>: <key> = <value>: <what is wrong>; <what is allowed / how to fix>`,
/// with the parts that are not known left out.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseError {
    /// The file the error is in: the case file, or a particle CSV file.
    pub file: PathBuf,
    /// 1-based line in `file`.
    pub line: Option<usize>,
    /// The TOML key path with array indices, e.g. `materials[1].restitution`.
    pub key: Option<String>,
    /// The CSV column, for errors in a particle CSV file.
    pub column: Option<String>,
    /// The offending value as written (or as read), when there is one.
    pub value: Option<String>,
    /// What is wrong.
    pub message: String,
    /// What is allowed, or how to fix it.
    pub hint: Option<String>,
}

impl CaseError {
    pub fn new(file: &Path, message: impl Into<String>) -> Self {
        CaseError {
            file: file.to_path_buf(),
            line: None,
            key: None,
            column: None,
            value: None,
            message: one_line(&message.into()),
            hint: None,
        }
    }

    pub fn line(mut self, line: Option<usize>) -> Self {
        self.line = line;
        self
    }

    pub fn key(mut self, key: impl Into<String>) -> Self {
        self.key = Some(key.into());
        self
    }

    pub fn column(mut self, column: impl Into<String>) -> Self {
        self.column = Some(column.into());
        self
    }

    pub fn value(mut self, value: impl Into<String>) -> Self {
        self.value = Some(one_line(&value.into()));
        self
    }

    pub fn hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(one_line(&hint.into()));
        self
    }
}

/// Multi-line messages (toml's syntax errors) are joined so the error stays one line.
fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": ")?;
        let mut subject = String::new();
        if let Some(key) = &self.key {
            subject.push_str(key);
        }
        if let Some(column) = &self.column {
            if !subject.is_empty() {
                subject.push(' ');
            }
            subject.push_str("column ");
            subject.push_str(column);
        }
        if let Some(value) = &self.value {
            if subject.is_empty() {
                subject.push_str(value);
            } else {
                subject.push_str(" = ");
                subject.push_str(value);
            }
        }
        if !subject.is_empty() {
            write!(f, "{subject}: ")?;
        }
        write!(f, "{}", self.message)?;
        if let Some(hint) = &self.hint {
            write!(f, "; {hint}")?;
        }
        Ok(())
    }
}

impl std::error::Error for CaseError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_is_one_line_with_all_parts() {
        let e = CaseError::new(Path::new("dem-bed/case.toml"), "the Poisson ratio must be in (-1, 0.5)")
            .line(Some(14))
            .key("materials[0].poisson_ratio")
            .value("0.5")
            .hint("glass: 0.22");
        assert_eq!(
            e.to_string(),
            "dem-bed/case.toml:14: materials[0].poisson_ratio = 0.5: the Poisson ratio must be in (-1, 0.5); glass: 0.22"
        );
    }

    #[test]
    fn multi_line_messages_are_joined() {
        let e = CaseError::new(Path::new("a.toml"), "invalid table header\nexpected `.`, `]`");
        assert_eq!(e.to_string(), "a.toml: invalid table header; expected `.`, `]`");
        assert!(!e.to_string().contains('\n'));
    }

    #[test]
    fn csv_errors_name_the_column() {
        let e = CaseError::new(Path::new("p.csv"), "not a number")
            .line(Some(3))
            .key("particles.file[0]")
            .column("d")
            .value("\"abc\"");
        assert_eq!(
            e.to_string(),
            "p.csv:3: particles.file[0] column d = \"abc\": not a number"
        );
    }
}
