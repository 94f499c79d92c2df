//! A JSON Schema of the tree format, built from the registry, so an editor's YAML extension
//! (yaml-language-server: `# yaml-language-server: $schema=reel.schema.json`) completes node
//! types and ports and shows their documentation.

use serde_json::{Map, Value as J, json};

use crate::registry::{Category, Registry};

/// The schema document.
pub fn json_schema(reg: &Registry) -> J {
    let mut variants = Vec::new();
    let mut names = Vec::new();
    for spec in reg.specs() {
        names.push(J::String(spec.name.clone()));
        let mut props = Map::new();
        props.insert("name".into(), json!({"type": "string", "description": "name used in traces and errors"}));
        for p in &spec.ports {
            let mut s = p.ty.json_schema();
            let mut desc = format!("{} ({}, {})", p.doc, p.direction.as_str(), p.ty);
            if let Some(d) = &p.default {
                desc.push_str(&format!(", default {d}"));
            }
            s["description"] = J::String(desc.trim_start().to_string());
            props.insert(p.name.clone(), s);
        }
        let required: Vec<J> = spec.ports.iter().filter(|p| p.required && p.default.is_none()).map(|p| J::String(p.name.clone())).collect();
        let body = match spec.category {
            Category::Control { .. } => {
                props.insert("children".into(), json!({"type": "array", "items": {"$ref": "#/$defs/node"}}));
                json!({"anyOf": [
                    {"type": "array", "items": {"$ref": "#/$defs/node"}},
                    {"type": "object", "properties": props, "additionalProperties": false, "required": required}
                ]})
            }
            Category::Decorator => {
                props.insert("child".into(), json!({"$ref": "#/$defs/node"}));
                let mut req = required.clone();
                req.push(J::String("child".into()));
                json!({"type": "object", "properties": props, "additionalProperties": false, "required": req})
            }
            Category::Subtree => json!({"anyOf": [
                {"type": "string", "description": "tree name"},
                {"type": "object", "properties": {
                    "tree": {"type": "string"},
                    "ports": {"type": "object", "description": "subtree key -> `{parent_key}` or literal"},
                    "autoremap": {"type": "boolean"},
                    "name": {"type": "string"}
                }, "required": ["tree"], "additionalProperties": false}
            ]}),
            Category::Action | Category::Condition => {
                if matches!(spec.category, Category::Action) {
                    props.insert("halt_timeout".into(), json!({"type": "string", "description": "deadline for the cleanup after a halt"}));
                }
                json!({"anyOf": [{"type": "null"}, {"type": "object", "properties": props, "additionalProperties": false, "required": required}]})
            }
        };
        let mut obj = Map::new();
        obj.insert(spec.name.clone(), body);
        variants.push(json!({
            "type": "object",
            "description": format!("{}: {}", spec.category.as_str(), spec.doc),
            "properties": obj,
            "required": [spec.name],
            "additionalProperties": false
        }));
    }
    let leaf_names: Vec<J> = reg
        .specs()
        .filter(|s| matches!(s.category, Category::Action | Category::Condition))
        .map(|s| J::String(s.name.clone()))
        .collect();
    variants.push(json!({"type": "string", "enum": leaf_names, "description": "a leaf without ports"}));
    json!({
        "$schema": "http://json-schema.org/draft-07/schema#",
        "title": "reel behaviour tree file",
        "type": "object",
        "properties": {
            "main": {"type": "string", "description": "the tree to run"},
            "library": {"type": "boolean", "description": "a file only for `include:`, with no tree to run"},
            "include": {"anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]},
            "blackboard": {"type": "object", "description": "initial values of the main tree's keys"},
            "trees": {"type": "object", "additionalProperties": {"$ref": "#/$defs/node"}}
        },
        "required": ["trees"],
        "additionalProperties": false,
        "$defs": {"node": {"oneOf": variants}, "node_types": {"enum": names}}
    })
}
