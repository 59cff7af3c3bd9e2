//! A scene from the query of a page's address (`?quality=fast&sun_zenith_deg=60`): the web
//! page's scene knobs, checked as a scene file's are.
//!
//! Each `key=value` pair sets one field of the scene file:
//! - `quality` takes a quality preset's `[bake]` (`fast`, `balanced`, `reference-grade`);
//! - `section.field` (any depth: `atmosphere.turbidity`, `clouds.coverage`) sets that field;
//! - `section_field` (`sun_zenith_deg`, `camera_altitude_m`) is the same, as the command line's
//!   options spell it;
//! - a bare field name (`view_zenith_deg`, `width`) sets the one section's field of that name.
//!
//! Values are TOML values (`60`, `true`, `"hable"`); a word that is not one is a string
//! (`tonemap=aces`). Unknown keys and refused values are errors naming the key.

use super::{Quality, Scene, SceneFile};
use crate::error::FieldError;

/// The scene `query` describes (the text after `?`, with or without it), on top of the default
/// scene.
pub fn scene_from_query(query: &str) -> Result<Scene, FieldError> {
    let query = query.strip_prefix('?').unwrap_or(query);
    let sections = toml::Table::try_from(SceneFile::default())
        .expect("the default scene file serialises (tested)");
    let mut fields = Vec::new();
    let mut quality = None;
    for pair in query.split('&').filter(|pair| !pair.is_empty()) {
        let (key, value) = pair.split_once('=').unwrap_or((pair, "true"));
        let (key, value) = (percent_decode(key), percent_decode(value));
        if key == "quality" {
            quality = Some(parse_quality(&value)?);
            continue;
        }
        fields.push((field_path(&sections, &key)?, value));
    }
    let file_of = |fields: &[(Vec<String>, String)]| {
        let mut file = toml::Table::new();
        for (path, value) in fields {
            set_field(&mut file, path, parse_value(value));
        }
        toml::Value::Table(file).try_into::<SceneFile>()
    };
    let file = file_of(&fields).map_err(|error| {
        // The field refused: the first that its type refuses alone.
        let refused = fields
            .iter()
            .find_map(|field| Some((field, file_of(std::slice::from_ref(field)).err()?)));
        match refused {
            Some(((path, value), error)) => FieldError::new(
                path.join("."),
                value,
                format!(
                    "accepted: a value of the field's type ({})",
                    error.message().trim()
                ),
            ),
            None => FieldError::new(
                "the page's address",
                query,
                format!(
                    "accepted: values of the scene file's types ({})",
                    error.message().trim()
                ),
            ),
        }
    })?;
    let mut scene = Scene::resolve(file)?;
    if let Some(quality) = quality {
        scene.bake = quality.apply(&scene.bake);
    }
    Ok(scene)
}

fn parse_quality(value: &str) -> Result<Quality, FieldError> {
    Quality::ALL
        .into_iter()
        .find(|quality| quality.name() == value)
        .ok_or_else(|| {
            FieldError::new(
                "quality",
                value,
                "accepted: fast, balanced, reference-grade",
            )
        })
}

/// The scene file's path of `key`: dotted, `section_field`, or a field name that one section
/// has (`sections` is the default file, whose tables list the fields).
fn field_path(sections: &toml::Table, key: &str) -> Result<Vec<String>, FieldError> {
    let unknown = || {
        let names: Vec<&str> = sections.keys().map(String::as_str).collect();
        FieldError::new(
            key,
            "an address key",
            format!(
                "accepted: quality, section.field, section_field or a field name, the sections being {}",
                names.join(", ")
            ),
        )
    };
    if key.contains('.') {
        return Ok(key.split('.').map(str::to_owned).collect());
    }
    // A section has the field where its default lists it, or where the scene file does not
    // refuse it as unknown (the optional fields, which the default leaves out).
    let has = |section: &str, field: &str| {
        let listed = sections
            .get(section)
            .and_then(toml::Value::as_table)
            .is_some_and(|table| table.contains_key(field));
        listed || {
            let mut probe = toml::Table::new();
            set_field(
                &mut probe,
                &[section.to_owned(), field.to_owned()],
                toml::Value::Boolean(true),
            );
            match toml::Value::Table(probe).try_into::<SceneFile>() {
                Ok(_) => true,
                Err(error) => !error.message().contains("unknown field"),
            }
        }
    };
    for section in sections.keys() {
        if let Some(field) = key.strip_prefix(&format!("{section}_")) {
            if has(section, field) {
                return Ok(vec![section.clone(), field.to_owned()]);
            }
        }
    }
    let owners: Vec<&String> = sections
        .keys()
        .filter(|section| has(section, key))
        .collect();
    match owners.as_slice() {
        [section] => Ok(vec![(*section).clone(), key.to_owned()]),
        [] => Err(unknown()),
        several => Err(FieldError::new(
            key,
            "an address key",
            format!(
                "accepted: one section's field; name the section ({})",
                several
                    .iter()
                    .map(|section| format!("{section}.{key}"))
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
        )),
    }
}

fn set_field(table: &mut toml::Table, path: &[String], value: toml::Value) {
    match path {
        [] => {}
        [last] => {
            table.insert(last.clone(), value);
        }
        [first, rest @ ..] => {
            let entry = table
                .entry(first.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if !entry.is_table() {
                *entry = toml::Value::Table(toml::Table::new());
            }
            if let toml::Value::Table(inner) = entry {
                set_field(inner, rest, value);
            }
        }
    }
}

/// A TOML value where `text` is one, else the text as a string.
fn parse_value(text: &str) -> toml::Value {
    format!("value = {text}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut table| table.remove("value"))
        .unwrap_or_else(|| toml::Value::String(text.to_owned()))
}

/// `%XX` escapes and `+` (a space) of an address's query undone; a malformed escape stays as
/// written.
fn percent_decode(text: &str) -> String {
    let bytes = text.as_bytes();
    let hex = |index: usize| {
        bytes
            .get(index)
            .and_then(|&byte| (byte as char).to_digit(16))
    };
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut index = 0;
    while index < bytes.len() {
        match (bytes[index], hex(index + 1), hex(index + 2)) {
            (b'%', Some(high), Some(low)) => {
                decoded.push((high * 16 + low) as u8);
                index += 3;
                continue;
            }
            (b'+', _, _) => decoded.push(b' '),
            (byte, _, _) => decoded.push(byte),
        }
        index += 1;
    }
    String::from_utf8_lossy(&decoded).into_owned()
}
