//! The context every validation step needs: which file, and where its keys are.

use super::error::CaseError;
use super::locate::Locator;
use std::path::Path;

pub struct Ctx<'a> {
    /// The case file as the user named it (shown in messages).
    pub file: &'a Path,
    /// The folder relative paths in the case resolve against.
    pub dir: &'a Path,
    pub loc: Locator<'a>,
}

impl<'a> Ctx<'a> {
    pub fn new(file: &'a Path, dir: &'a Path, text: &'a str) -> Self {
        Ctx {
            file,
            dir,
            loc: Locator::new(text),
        }
    }

    /// An error at `key`, showing the value as written in the file when there is one.
    pub fn err(&self, key: &str, message: impl Into<String>) -> CaseError {
        let e = CaseError::new(self.file, message).line(self.loc.line_of(key)).key(key);
        match self.loc.value_text(key) {
            Some(v) => e.value(v),
            None => e,
        }
    }
}
