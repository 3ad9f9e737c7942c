//! Grouped warnings: a big file with 10^5 degenerate faces gives one warning with a
//! count and the first place, not 10^5 warnings.

use std::collections::HashMap;

use crate::survey::Warning;

/// Most entity types named in the "skipped" warning; the rest are summed up.
const MAX_NAMED: usize = 24;

/// One kind of recoverable problem, its count and where it was first met.
struct Note {
    key: &'static str,
    count: usize,
    line: Option<usize>,
    entity: Option<String>,
    message: String,
}

/// Warnings grouped by kind, in the order they were first met.
#[derive(Default)]
pub(super) struct Notes {
    list: Vec<Note>,
    /// Skipped entity types with counts, in the order first met.
    skipped: Vec<(String, usize)>,
    /// Position of each type in `skipped` (a damaged file may invent many types).
    skipped_at: HashMap<Vec<u8>, usize>,
    /// Entities skipped because they are in paper space.
    paper: usize,
    /// Curves skipped for want of a chord tolerance, by type, in the order first met.
    curves: Vec<(String, usize)>,
}

impl Notes {
    /// Records one problem of kind `key`; `what` gives (line, entity, message) and is
    /// called only for the first of its kind.
    pub fn add(&mut self, key: &'static str, what: impl FnOnce() -> (Option<usize>, Option<String>, String)) {
        if let Some(n) = self.list.iter_mut().find(|n| n.key == key) {
            n.count += 1;
            return;
        }
        let (line, entity, message) = what();
        self.list.push(Note { key, count: 1, line, entity, message });
    }

    /// Counts one skipped entity of type `kind`.
    pub fn skip(&mut self, kind: &[u8]) {
        if let Some(&i) = self.skipped_at.get(kind) {
            self.skipped[i].1 += 1;
        } else {
            self.skipped_at.insert(kind.to_vec(), self.skipped.len());
            self.skipped.push((crate::read::shown(kind), 1));
        }
    }

    /// Counts one curve (ARC, CIRCLE, ELLIPSE, SPLINE) skipped without a chord tolerance.
    pub fn skip_curve(&mut self, kind: &[u8]) {
        let kind = crate::read::shown(kind);
        match self.curves.iter_mut().find(|c| c.0 == kind) {
            Some(c) => c.1 += 1,
            None => self.curves.push((kind, 1)),
        }
    }

    /// Adds the notes of `later` (met after these), keeping first-met order.
    pub fn absorb(&mut self, later: Notes) {
        for note in later.list {
            match self.list.iter_mut().find(|n| n.key == note.key) {
                Some(n) => n.count += note.count,
                None => self.list.push(note),
            }
        }
        for (kind, n) in later.skipped {
            match self.skipped.iter_mut().find(|s| s.0 == kind) {
                Some(s) => s.1 += n,
                None => self.skipped.push((kind, n)),
            }
        }
        for (kind, n) in later.curves {
            match self.curves.iter_mut().find(|c| c.0 == kind) {
                Some(c) => c.1 += n,
                None => self.curves.push((kind, n)),
            }
        }
        self.paper += later.paper;
    }

    /// Counts one entity skipped because it is in paper space.
    pub fn paper(&mut self) {
        self.paper += 1;
    }

    /// The warnings, one per kind.
    pub fn finish(self, source: &str) -> Vec<Warning> {
        let mut out = Vec::new();
        if !self.skipped.is_empty() {
            let mut list: Vec<String> =
                self.skipped.iter().take(MAX_NAMED).map(|(k, n)| format!("{n} {k}")).collect();
            if self.skipped.len() > MAX_NAMED {
                let rest = &self.skipped[MAX_NAMED..];
                let n: usize = rest.iter().map(|r| r.1).sum();
                list.push(format!("{n} of {} other types", rest.len()));
            }
            out.push(Warning::new(
                source,
                format!(
                    "skipped {} (not supported: text, solids and annotations carry no survey \
                     points; explode or convert them to polylines or faces to use them)",
                    list.join(", ")
                ),
            ));
        }
        if !self.curves.is_empty() {
            let n: usize = self.curves.iter().map(|c| c.1).sum();
            let list: Vec<String> = self.curves.iter().map(|(k, n)| format!("{n} {k}")).collect();
            out.push(Warning::new(
                source,
                format!(
                    "skipped {n} curve{} ({}): give a chord tolerance (the `chord` setting, in file \
                     units) to read curves as points",
                    if n == 1 { "" } else { "s" },
                    list.join(", ")
                ),
            ));
        }
        if self.paper > 0 {
            out.push(Warning::new(
                source,
                format!(
                    "skipped {} entit{} in paper space (layouts are not survey data)",
                    self.paper,
                    if self.paper == 1 { "y" } else { "ies" }
                ),
            ));
        }
        for n in self.list {
            let message = if n.count == 1 {
                n.message
            } else {
                format!("{} ({} times; the first is shown)", n.message, n.count)
            };
            out.push(Warning { source: source.into(), line: n.line, entity: n.entity, message });
        }
        out
    }
}
