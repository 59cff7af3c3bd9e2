//! The one metre–kilometre seam (`src/units.rs`): no other line of the engine converts a length
//! or a coefficient between the two by hand.

/// Lines of `src/` outside `units.rs` that multiply or divide by a thousand next to a name of
/// a metre or kilometre quantity (`…_m`, `…_km`, `…_per_m`, `…_per_km`).
fn conversions_by_hand(folder: &std::path::Path, found: &mut Vec<String>) {
    for entry in std::fs::read_dir(folder).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            conversions_by_hand(&path, found);
            continue;
        }
        if path.extension().is_none_or(|extension| extension != "rs") || path.ends_with("units.rs")
        {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        for (number, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            let thousand = ["1000.0", "1_000.0", "1e3", "1.0e3", "1000f64", "1000."]
                .iter()
                .any(|literal| {
                    code.contains(&format!("* {literal}")) || code.contains(&format!("/ {literal}"))
                });
            let length = code
                .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .any(|name| name.ends_with("_m") || name.ends_with("_km") || name == "km");
            if thousand && length {
                found.push(format!(
                    "{}:{}: {}",
                    path.display(),
                    number + 1,
                    line.trim()
                ));
            }
        }
    }
}

#[test]
fn no_length_is_converted_outside_the_units_module() {
    let mut found = Vec::new();
    conversions_by_hand(&crate::common::repository("src"), &mut found);
    assert!(
        found.is_empty(),
        "convert with skylut::units instead:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_check_finds_a_conversion_by_hand() {
    let folder = crate::common::scratch("units", "planted");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::write(
        folder.join("planted.rs"),
        "let radius_km = radius_m / 1000.0;\n",
    )
    .unwrap();
    let mut found = Vec::new();
    conversions_by_hand(&folder, &mut found);
    assert_eq!(found.len(), 1, "{found:?}");
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn conversions_are_inverse_and_scale_by_a_thousand() {
    assert_eq!(skylut::units::km_from_m(6_360_000.0), 6360.0);
    assert_eq!(
        skylut::units::m_from_km(skylut::units::km_from_m(1234.5)),
        1234.5
    );
    assert!((skylut::units::per_km_from_per_m(5.8e-6) - 5.8e-3).abs() < 1e-18);
    assert_eq!(
        skylut::units::km_from_m_vector(glam::DVec3::new(0.0, 0.0, 2000.0)),
        glam::DVec3::new(0.0, 0.0, 2.0)
    );
}
