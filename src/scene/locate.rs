//! Finding where in the scene text a field is written, for error messages.

use toml::de::{DeTable, DeValue};

/// One-based line and column of byte `offset` in `text`.
pub fn line_and_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map(|newline| before.len() - newline)
        .unwrap_or(before.len() + 1);
    (line, column)
}

/// One segment of a field path: a key, optionally indexed (`constituents[1]`).
fn split_segment(segment: &str) -> (&str, Option<usize>) {
    match segment.split_once('[') {
        Some((key, rest)) => (key, rest.trim_end_matches(']').parse().ok()),
        None => (segment, None),
    }
}

/// Line of the deepest part of `field` (`atmosphere.constituents[1].phase.g`) that the text
/// writes: the field itself when the file sets it, else the nearest table above it. `None` when
/// the file mentions none of it (the value came from a preset or a default).
pub fn line_of_field(text: &str, field: &str) -> Option<usize> {
    let document = DeTable::parse(text).ok()?;
    let mut table: &DeTable = document.get_ref();
    let mut found: Option<usize> = None;
    let mut segments = field.split('.').peekable();
    while let Some(segment) = segments.next() {
        let (key, index) = split_segment(segment);
        let Some((_, value)) = table
            .iter()
            .find(|(name, _)| name.get_ref().as_ref() == key)
        else {
            break;
        };
        found = Some(value.span().start);
        let mut value: &DeValue = value.get_ref();
        if let Some(index) = index {
            match value.as_array().and_then(|array| array.get(index)) {
                Some(element) => {
                    found = Some(element.span().start);
                    value = element.get_ref();
                }
                None => break,
            }
        }
        match value.as_table() {
            Some(inner) if segments.peek().is_some() => table = inner,
            _ => break,
        }
    }
    found.map(|offset| line_and_column(text, offset).0)
}

/// The field (`render.tonemap`, `atmosphere.constituents[1].phase`) whose value spans byte
/// `offset` of `text`, the deepest one; `None` where no value does (the text is no TOML there,
/// or the offset is in a key). For the messages of values the scene's types refuse, which the
/// TOML parser places but does not name. Every table is searched: a table written under a
/// header does not span its keys.
pub fn field_at(text: &str, offset: usize) -> Option<String> {
    let document = DeTable::parse(text).ok()?;
    field_in(document.get_ref(), offset, "")
}

fn field_in(table: &DeTable, offset: usize, prefix: &str) -> Option<String> {
    for (key, value) in table.iter() {
        let path = if prefix.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{prefix}.{}", key.get_ref())
        };
        if let Some(found) = field_of_value(value.get_ref(), value.span(), offset, &path) {
            return Some(found);
        }
    }
    None
}

fn field_of_value(
    value: &DeValue,
    span: std::ops::Range<usize>,
    offset: usize,
    path: &str,
) -> Option<String> {
    if let Some(inner) = value.as_table() {
        return field_in(inner, offset, path);
    }
    if let Some(array) = value.as_array() {
        for (index, element) in array.iter().enumerate() {
            let found = field_of_value(
                element.get_ref(),
                element.span(),
                offset,
                &format!("{path}[{index}]"),
            );
            if found.is_some() {
                return found;
            }
        }
    }
    span.contains(&offset).then(|| path.to_string())
}
