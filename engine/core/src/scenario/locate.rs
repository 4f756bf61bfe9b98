//! Finds the line of a key path (`objects[2].class`) in a TOML text, so that a validation
//! error can name the place as a syntax error does, and the key path of a byte offset
//! ([`path_at`]), so that a type error of the `toml` crate (which names the line but not the
//! key) can name its field. Uses the spanned parse tree of the `toml` crate; falls back to the
//! table's line, then to line 1, never panics.

use std::ops::Range;

use toml::de::{DeTable, DeValue};

/// One step of a key path.
#[derive(Debug, Clone, Copy)]
pub enum Seg<'a> {
    Key(&'a str),
    Index(usize),
}

/// `objects[2].class`
pub fn render(path: &[Seg<'_>]) -> String {
    let mut s = String::new();
    for seg in path {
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

/// 1-based line of a byte offset.
pub fn line_at(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

/// 1-based line of the deepest part of `path` that exists in `text`.
pub fn line_of(text: &str, path: &[Seg<'_>]) -> usize {
    let Ok(root) = DeTable::parse(text) else {
        return 1;
    };
    let mut best = 1;
    let mut table: Option<&DeTable<'_>> = Some(root.get_ref());
    let mut value: Option<&DeValue<'_>> = None;
    for seg in path {
        match (seg, table, value) {
            (Seg::Key(k), Some(t), _) => {
                let Some((key, v)) = t.iter().find(|(key, _)| key.get_ref().as_ref() == *k) else {
                    break;
                };
                best = line_at(text, key.span().start);
                value = Some(v.get_ref());
                table = match v.get_ref() {
                    DeValue::Table(t) => Some(t),
                    _ => None,
                };
            }
            (Seg::Index(i), _, Some(DeValue::Array(a))) => {
                let Some(item) = a.get(*i) else { break };
                best = line_at(text, item.span().start);
                value = Some(item.get_ref());
                table = match item.get_ref() {
                    DeValue::Table(t) => Some(t),
                    _ => None,
                };
            }
            _ => break,
        }
    }
    best
}

/// Whether `span` holds all of `within` (an empty `within` at the span's start included).
fn holds(span: Range<usize>, within: &Range<usize>) -> bool {
    span.start <= within.start
        && within.end <= span.end
        && within.start < span.end.max(span.start + 1)
}

/// Every keyed value under table `t` (at `path`) whose span (or key's span) holds `within`,
/// with the span's length.
fn collect_table(
    t: &DeTable<'_>,
    within: &Range<usize>,
    path: &str,
    out: &mut Vec<(usize, String)>,
) {
    for (key, item) in t.iter() {
        let k = key.get_ref().as_ref();
        let p = if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        };
        for span in [key.span(), item.span()] {
            if holds(span.clone(), within) {
                out.push((span.end.saturating_sub(span.start), p.clone()));
            }
        }
        collect(item.get_ref(), within, &p, out);
    }
}

/// The same for the items of an array or the entries of a table value.
fn collect(v: &DeValue<'_>, within: &Range<usize>, path: &str, out: &mut Vec<(usize, String)>) {
    match v {
        DeValue::Table(t) => collect_table(t, within, path, out),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                let p = format!("{path}[{i}]");
                let span = item.span();
                if holds(span.clone(), within) {
                    out.push((span.end.saturating_sub(span.start), p.clone()));
                }
                collect(item.get_ref(), within, &p, out);
            }
        }
        _ => {}
    }
}

/// The key path (`objects[1].position_m[2]`) of the innermost keyed value (or key) of `text`
/// whose span holds all of `span` (an error's span); None when the text does not parse or no
/// keyed value holds it (an error about the whole document, such as a missing top-level key).
pub fn path_at(text: &str, span: Range<usize>) -> Option<String> {
    let root = DeTable::parse(text).ok()?;
    let mut found = Vec::new();
    collect_table(root.get_ref(), &span, "", &mut found);
    // The innermost: the shortest span; among equal spans the deepest path.
    found
        .into_iter()
        .min_by(|(la, pa), (lb, pb)| la.cmp(lb).then(pb.len().cmp(&pa.len())))
        .map(|(_, p)| p)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"x\"\nseed = \"one\"\n\n[camera]\nposition_m = [1.0, \"a\", 2.0]\n\n[[objects]]\nid = \"a\"\n\n[[objects]]\nid = 3\n";

    #[test]
    fn path_of_an_offset() {
        let at = |needle: &str| {
            let i = TEXT.find(needle).unwrap();
            i..i + 1
        };
        assert_eq!(path_at(TEXT, at("\"one\"")).as_deref(), Some("seed"));
        assert_eq!(
            path_at(TEXT, at("\"a\", 2.0")).as_deref(),
            Some("camera.position_m[1]")
        );
        assert_eq!(path_at(TEXT, at("3\n")).as_deref(), Some("objects[1].id"));
        assert_eq!(path_at(TEXT, 0..TEXT.len()), None);
        assert_eq!(path_at("not = [toml", 3..4), None);
    }

    #[test]
    fn line_of_a_path() {
        assert_eq!(line_of(TEXT, &[Seg::Key("seed")]), 2);
        assert_eq!(
            line_of(TEXT, &[Seg::Key("objects"), Seg::Index(1), Seg::Key("id")]),
            11
        );
        assert_eq!(
            render(&[Seg::Key("objects"), Seg::Index(1), Seg::Key("id")]),
            "objects[1].id"
        );
    }
}
