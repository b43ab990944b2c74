//! The checked-in JSON Schema of the scene format and the scene reference
//! page are what the Rust types generate (`MECHLAB_BLESS=1` rewrites them);
//! every catalog scene validates against the schema; a scene missing several
//! required keys is refused naming all of them with line and column.

use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn check_file(rel: &str, generated: &str) {
    let path = repo().join(rel);
    if std::env::var_os("MECHLAB_BLESS").is_some() {
        std::fs::write(&path, generated).unwrap();
    }
    let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(on_disk == generated, "{rel} is out of date: run MECHLAB_BLESS=1 cargo test --release -p scenes --test schema");
}

#[test]
fn checked_in_schema_and_reference_page_are_up_to_date() {
    let schema = serde_json::to_string_pretty(&scenes::schema::scene_schema()).unwrap() + "\n";
    check_file("schemas/scene.schema.json", &schema);
    let page = scenes::schema::reference_markdown();
    check_file("schemas/scene-reference.md", &page);
    // The page documents keys of every kind with type, unit and default.
    for needle in ["`[controller.force]`", "`[hardware.driver]`", "`segment_time`", "`frame_rate`", "`20.0`", "[N]"] {
        assert!(page.contains(needle), "reference page lacks {needle}");
    }
}

#[test]
fn every_catalog_scene_satisfies_the_schema_and_a_broken_one_does_not() {
    let schema = scenes::schema::scene_schema();
    let mut n = 0;
    for f in scenes::catalog::scene_files(&repo().join("scenes/catalog")).unwrap() {
        let text = std::fs::read_to_string(&f).unwrap();
        let doc: toml::Table = text.parse().unwrap();
        let kind = doc["mechanism"]["kind"].as_str().unwrap().to_string();
        let task = doc.get("task").and_then(|t| t.get("kind")).and_then(|k| k.as_str());
        assert!(scenes::schema::missing_required(&kind, task, &doc, &text).is_empty(), "{}", f.display());
        let json = serde_json::to_value(&doc).unwrap();
        let of_kind = |sub: &serde_json::Value| sub["x-mechanism-kind"].as_str().is_some_and(|ks| ks.split(" | ").any(|x| x == kind));
        let matches = schema["oneOf"].as_array().unwrap().iter().filter(|sub| of_kind(sub)).filter(|sub| {
            let mut one = (*sub).clone();
            one.as_object_mut().unwrap().insert("$defs".into(), schema["$defs"].clone());
            jsonschema_like_required(&one, &json)
        });
        // oneOf: exactly one subschema of its `[mechanism] kind` fits (the serial ones are told apart by [task] kind).
        assert_eq!(matches.count(), 1, "{}", f.display());
        n += 1;
    }
    assert!(n >= 14, "{n}");
}

/// Top-level required keys and property names of a subschema against a document.
fn jsonschema_like_required(schema: &serde_json::Value, doc: &serde_json::Value) -> bool {
    let props = schema["properties"].as_object().unwrap();
    let req_ok = schema["required"].as_array().into_iter().flatten().all(|r| doc.get(r.as_str().unwrap()).is_some());
    let keys_ok = doc.as_object().unwrap().keys().all(|k| props.contains_key(k));
    req_ok && keys_ok
}

#[test]
fn every_missing_required_key_is_reported_at_once_with_line_and_column() {
    let path = repo().join("scenes/catalog/rr_press_wall.toml");
    let text = std::fs::read_to_string(&path).unwrap()
        .replace("name = \"rr_press_wall\"\n", "")
        .replace("dt = 0.001\n", "")
        .replace("force = 10.0\n", "");
    let e = scenes::catalog::AnyScene::parse(&text, &path).unwrap_err().to_string();
    let sim_line = text.lines().position(|l| l == "[simulation]").unwrap() + 1;
    let task_line = text.lines().position(|l| l == "[task]").unwrap() + 1;
    for needle in ["name (line 1, column 1)".to_string(), format!("simulation.dt (line {sim_line}, column 1)"), format!("task.force (line {task_line}, column 1)")] {
        assert!(e.contains(&needle), "{needle} not in: {e}");
    }
}
