//! A small YAML writer for scene files: block mappings, and flow sequences for lists of
//! numbers (`[x, y, z]`), so generated scenes stay readable (serde YAML crates only write
//! block sequences, one number per line). Field order is kept (serde_yaml_ng's `Value`
//! mapping preserves insertion order).

use serde_yaml_ng::Value;

fn scalar(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => {
            let t = n.to_string();
            // Keep floats recognisable as floats.
            if n.is_f64() && !t.contains(['.', 'e', 'E', 'i', 'n', 'N']) { format!("{t}.0") } else { t }
        }
        Value::String(s) => {
            let plain = !s.is_empty()
                && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
                && s.parse::<f64>().is_err()
                && !matches!(s.as_str(), "true" | "false" | "null" | "yes" | "no" | "on" | "off" | "~");
            if plain { s.clone() } else { serde_json::to_string(s).unwrap_or_default() }
        }
        _ => String::new(),
    }
}

fn is_scalar(v: &Value) -> bool {
    !matches!(v, Value::Sequence(_) | Value::Mapping(_) | Value::Tagged(_))
}

fn flow(v: &Value) -> Option<String> {
    match v {
        Value::Sequence(a) if a.iter().all(is_scalar) => Some(format!("[{}]", a.iter().map(scalar).collect::<Vec<_>>().join(", "))),
        _ => None,
    }
}

fn write(out: &mut String, v: &Value, indent: usize) {
    let pad = " ".repeat(indent);
    match v {
        Value::Mapping(m) => {
            for (k, val) in m {
                let k = scalar(k);
                match val {
                    Value::Mapping(inner) if inner.is_empty() => out.push_str(&format!("{pad}{k}: {{}}\n")),
                    Value::Mapping(_) => {
                        out.push_str(&format!("{pad}{k}:\n"));
                        write(out, val, indent + 2);
                    }
                    Value::Sequence(a) if a.is_empty() => out.push_str(&format!("{pad}{k}: []\n")),
                    Value::Sequence(_) => match flow(val) {
                        Some(f) => out.push_str(&format!("{pad}{k}: {f}\n")),
                        None => {
                            out.push_str(&format!("{pad}{k}:\n"));
                            write(out, val, indent + 2);
                        }
                    },
                    _ => out.push_str(&format!("{pad}{k}: {}\n", scalar(val))),
                }
            }
        }
        Value::Sequence(a) => {
            for item in a {
                if let Some(f) = flow(item) {
                    out.push_str(&format!("{pad}- {f}\n"));
                } else if is_scalar(item) {
                    out.push_str(&format!("{pad}- {}\n", scalar(item)));
                } else {
                    let mut inner = String::new();
                    write(&mut inner, item, indent + 2);
                    // Put the first line after the dash.
                    let trimmed = inner.trim_start_matches(' ');
                    out.push_str(&format!("{pad}- {trimmed}"));
                }
            }
        }
        _ => out.push_str(&format!("{pad}{}\n", scalar(v))),
    }
}

/// Serialises a value as YAML with flow-style number lists.
pub fn to_yaml<T: serde::Serialize>(value: &T) -> Result<String, serde_yaml_ng::Error> {
    let v = serde_yaml_ng::to_value(value)?;
    let mut out = String::new();
    write(&mut out, &v, 0);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flow_lists_and_nested_maps_round_trip() {
        let src = "z: [1.5, 2, -3.0e-7, 4.0]\nb:\n  c: x y\n  d: [[1, 2], [3, 4]]\n  e:\n  - f: 1\n    g: [0, 1]\nh: true\n";
        let v: Value = serde_yaml_ng::from_str(src).unwrap();
        let y = to_yaml(&v).unwrap();
        assert!(y.starts_with("z: [1.5, 2, -3e-7, 4.0]"), "{y}");
        assert!(y.contains("  - [1, 2]"), "{y}");
        let back: Value = serde_yaml_ng::from_str(&y).unwrap();
        assert_eq!(back, v, "{y}");
    }
}
