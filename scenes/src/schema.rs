//! The scene format as data: a JSON Schema generated from the Rust types
//! the scene files are read into ([`scene_schema`]: one subschema per
//! `[mechanism] kind`), the scene reference page generated from it
//! ([`reference_markdown`]), and the load-time check that reports **every**
//! missing required key at once, each with its line and column
//! ([`missing_required`]). The checked-in copies are
//! `schemas/scene.schema.json` and `schemas/scene-reference.md`;
//! `scenes/tests/schema.rs` fails when either is out of date
//! (`MECHLAB_BLESS=1` rewrites them).

use serde_json::{json, Map, Value};

/// The scene kinds of the schema: (mechanism kind(s), title, schema of the
/// file, the `[task] kind` values that pick it among subschemas of the same
/// mechanism kind — empty: every other task).
fn kinds() -> Vec<(&'static str, &'static str, Value, &'static [&'static str])> {
    let s = |v: schemars::Schema| v.to_value();
    vec![
        ("serial", "Serial arm: joint-space task ([reference]) or §9 contact task ([task])", s(schemars::schema_for!(crate::scene::Scene)), &[]),
        (
            "serial",
            "Serial arm, §8 redundancy: a hand-path [task] (kind = line | circle) with [redundancy] null-space resolutions side by side",
            s(schemars::schema_for!(crate::redundancy::RedundancyScene)),
            &crate::redundancy::HAND_PATH_TASKS,
        ),
        (
            "parallel_3rrr | parallel_3rrr_redundant | wire_planar_4",
            "§7 3-RRR parallel link (plain or with actuated elbows) and §7.3 wire-driven body",
            s(schemars::schema_for!(crate::chapter7::Chapter7Scene)),
            &[],
        ),
        ("hand_two_finger", "§7.2 two-finger gripper", s(schemars::schema_for!(crate::gripper::GripperScene)), &[]),
    ]
}

/// The JSON Schema of a scene file: `oneOf` the kinds, each with its
/// definitions inlined under `$defs` with a kind prefix.
pub fn scene_schema() -> Value {
    let mut one_of = Vec::new();
    let mut defs = Map::new();
    for (i, (kind, title, mut schema, tasks)) in kinds().into_iter().enumerate() {
        let prefix = ["Serial", "Redundancy", "Chapter7", "Hand"][i];
        if let Some(Value::Object(d)) = schema.as_object_mut().and_then(|o| o.remove("$defs")) {
            for (k, v) in d {
                defs.insert(format!("{prefix}{k}"), rename_refs(v, prefix));
            }
        }
        let mut schema = rename_refs(schema, prefix);
        if let Some(o) = schema.as_object_mut() {
            o.remove("$schema");
            o.insert("title".into(), json!(title));
            o.insert("x-mechanism-kind".into(), json!(kind));
            if !tasks.is_empty() {
                o.insert("x-task-kinds".into(), json!(tasks));
            }
        }
        one_of.push(schema);
    }
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://github.com/mechlab/mechlab/schemas/scene.schema.json",
        "title": "mechlab scene file",
        "description": "A scene (TOML). [mechanism] kind picks the subschema. Generated from the Rust types in scenes/src by scenes::schema; do not edit.",
        "oneOf": one_of,
        "$defs": defs,
    })
}

/// Doc-comment markup made plain for the schema: `\[s\]` → `[s]`, and
/// intra-doc links [`crate::x`] named from outside the crate (`scenes::x`).
fn plain(d: &str) -> String {
    d.replace("\\[", "[").replace("\\]", "]").replace("[`crate::", "[`scenes::")
}

fn rename_refs(v: Value, prefix: &str) -> Value {
    match v {
        Value::String(d) => Value::String(d),
        Value::Object(o) => Value::Object(
            o.into_iter()
                .map(|(k, v)| {
                    if k == "$ref" {
                        let r = v.as_str().unwrap_or_default().replace("#/$defs/", &format!("#/$defs/{prefix}"));
                        (k, Value::String(r))
                    } else if k == "description" {
                        let d = plain(v.as_str().unwrap_or_default());
                        (k, Value::String(d))
                    } else {
                        (k, rename_refs(v, prefix))
                    }
                })
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.into_iter().map(|v| rename_refs(v, prefix)).collect()),
        v => v,
    }
}

/// Resolves `$ref` (and a nullable `anyOf [X, null]` of an `Option`) to the
/// object schema it names.
fn resolve<'a>(root: &'a Value, mut s: &'a Value) -> &'a Value {
    for _ in 0..16 {
        if let Some(r) = s.get("$ref").and_then(Value::as_str) {
            let name = r.trim_start_matches("#/$defs/");
            match root.get("$defs").and_then(|d| d.get(name)) {
                Some(d) => s = d,
                None => return s,
            }
        } else if let Some(Value::Array(any)) = s.get("anyOf").or_else(|| s.get("oneOf")) {
            match any.iter().find(|x| x.get("type") != Some(&json!("null"))) {
                Some(x) if any.len() <= 2 => s = x,
                _ => return s,
            }
        } else {
            return s;
        }
    }
    s
}

fn type_name(root: &Value, s: &Value) -> String {
    let r = resolve(root, s);
    if let Some(e) = r.get("enum").and_then(Value::as_array) {
        return format!("one of {}", e.iter().map(|v| format!("`{v}`")).collect::<Vec<_>>().join(", "));
    }
    if let Some(Value::Array(any)) = r.get("oneOf").or_else(|| r.get("anyOf")) {
        let consts: Vec<String> = any.iter().filter_map(|x| x.get("const").map(|c| format!("`{c}`"))).collect();
        if !consts.is_empty() {
            return format!("one of {}", consts.join(", "));
        }
    }
    let t = match r.get("type") {
        Some(Value::Array(ts)) => ts.iter().filter(|t| *t != "null").map(|t| t.as_str().unwrap_or("").to_string()).collect::<Vec<_>>().join(" | "),
        Some(Value::String(t)) => t.clone(),
        _ => "any".into(),
    };
    match t.as_str() {
        "array" => match r.get("items") {
            Some(items) => format!("array of {}", type_name(root, items)),
            None => "array".into(),
        },
        "object" if r.get("properties").is_none() => "table".into(),
        "object" => "table".into(),
        "number" => "number".into(),
        _ => t,
    }
}

/// The scene reference page: for every kind and every table, each key with
/// its type, whether it is required, its default and its description (units
/// in brackets, as in the doc comments of the Rust types).
pub fn reference_markdown() -> String {
    let root = scene_schema();
    let mut out = String::from(
        "# Scene file reference\n\n\
         Generated from the Rust types by `scenes::schema` (the JSON Schema is `schemas/scene.schema.json`); \
         do not edit — `MECHLAB_BLESS=1 cargo test --release -p scenes --test schema` rewrites it. \
         A scene is a TOML file; `[mechanism] kind` says which of the sections below it follows. \
         Units are in brackets in each description. Unknown keys are errors.\n",
    );
    for kind in root["oneOf"].as_array().into_iter().flatten() {
        out.push_str(&format!(
            "\n## `kind = {}` — {}\n",
            kind["x-mechanism-kind"].as_str().unwrap_or(""),
            kind["title"].as_str().unwrap_or("")
        ));
        let mut tables = vec![(String::new(), kind.clone())];
        let mut seen = std::collections::BTreeSet::new();
        while let Some((path, schema)) = tables.first().cloned() {
            tables.remove(0);
            let s = resolve(&root, &schema).clone();
            let Some(props) = s.get("properties").and_then(Value::as_object) else { continue };
            if !seen.insert(path.clone()) {
                continue;
            }
            let required: Vec<&str> = s.get("required").and_then(Value::as_array).into_iter().flatten().filter_map(Value::as_str).collect();
            out.push_str(&format!("\n### {}\n\n", if path.is_empty() { "top level".to_string() } else { format!("`[{path}]`") }));
            out.push_str("| key | type | required | default | description |\n|---|---|---|---|---|\n");
            for (key, p) in props {
                let r = resolve(&root, p);
                let desc = p
                    .get("description")
                    .or_else(|| r.get("description"))
                    .and_then(Value::as_str)
                    .unwrap_or("")
                    .replace('\n', " ")
                    .replace('|', "\\|");
                let default = p.get("default").filter(|d| !d.is_null()).map_or(String::new(), |d| format!("`{d}`"));
                let ty = type_name(&root, p);
                out.push_str(&format!(
                    "| `{key}` | {} | {} | {default} | {desc} |\n",
                    ty.replace('|', "\\|"),
                    if required.contains(&key.as_str()) { "yes" } else { "" }
                ));
                let sub = if key == "path" { continue } else { p };
                let full = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
                if r.get("properties").is_some() {
                    tables.push((full.clone(), sub.clone()));
                } else if let Some(items) = r.get("items") {
                    if resolve(&root, items).get("properties").is_some() {
                        tables.push((format!("[{full}]"), items.clone()));
                    }
                }
            }
        }
    }
    out
}

/// Every required key the TOML document `doc` of mechanism kind `kind`
/// (and `[task] kind` `task`, which picks between the serial subschemas)
/// lacks, as (dotted key, line, column) — the position of the table it
/// belongs in (the table header in `text`, or 1:1 for the top level).
pub fn missing_required(kind: &str, task: Option<&str>, doc: &toml::Table, text: &str) -> Vec<(String, usize, usize)> {
    let root = scene_schema();
    let tasks = |k: &Value| -> Vec<String> {
        k["x-task-kinds"].as_array().into_iter().flatten().filter_map(Value::as_str).map(String::from).collect()
    };
    let candidates: Vec<&Value> = root["oneOf"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|k| k["x-mechanism-kind"].as_str().is_some_and(|ks| ks.split(" | ").any(|x| x == kind)))
        .collect();
    // The subschema made for this task kind, else the one for every other task.
    let Some(schema) = candidates
        .iter()
        .find(|k| task.is_some_and(|t| tasks(k).iter().any(|x| x == t)))
        .or_else(|| candidates.iter().find(|k| tasks(k).is_empty()))
    else {
        return Vec::new();
    };
    let mut out = Vec::new();
    walk(&root, schema, &toml::Value::Table(doc.clone()), "", text, &mut out);
    out
}

fn walk(root: &Value, schema: &Value, v: &toml::Value, path: &str, text: &str, out: &mut Vec<(String, usize, usize)>) {
    let s = resolve(root, schema);
    match v {
        toml::Value::Table(t) => {
            for req in s.get("required").and_then(Value::as_array).into_iter().flatten().filter_map(Value::as_str) {
                if !t.contains_key(req) {
                    let (line, col) = header_position(text, path);
                    out.push((if path.is_empty() { req.to_string() } else { format!("{path}.{req}") }, line, col));
                }
            }
            if let Some(props) = s.get("properties").and_then(Value::as_object) {
                for (k, sub) in t {
                    if let Some(p) = props.get(k) {
                        walk(root, p, sub, &if path.is_empty() { k.clone() } else { format!("{path}.{k}") }, text, out);
                    }
                }
            }
        }
        toml::Value::Array(a) => {
            if let Some(items) = s.get("items") {
                for x in a {
                    walk(root, items, x, path, text, out);
                }
            }
        }
        _ => {}
    }
}

/// Line and column (1-based) of the header `[path]` or `[[path]]` in `text`; 1:1 when absent.
fn header_position(text: &str, path: &str) -> (usize, usize) {
    if path.is_empty() {
        return (1, 1);
    }
    for (i, line) in text.lines().enumerate() {
        let l = line.trim_start();
        let name = l.trim_start_matches('[').split(']').next().unwrap_or("").trim();
        if l.starts_with('[') && name == path {
            return (i + 1, line.len() - l.len() + 1);
        }
    }
    (1, 1)
}
