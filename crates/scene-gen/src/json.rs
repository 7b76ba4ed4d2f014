//! A canonical JSON writer: keys sorted, two-space indentation, arrays of scalars on one line.
//! The output depends only on the value, whatever serde_json's map ordering features are.

use serde_json::Value;

/// A JSON number for an f32, written with the shortest decimal that reads back as the same f32.
pub fn num(x: f32) -> Value {
    assert!(x.is_finite(), "scene numbers are finite");
    serde_json::from_str(&format!("{x}")).expect("a finite f32 formats as a JSON number")
}

/// JSON numbers for a vector.
pub fn nums(xs: &[f32]) -> Value {
    Value::Array(xs.iter().map(|&x| num(x)).collect())
}

/// The canonical text of `v`, with a final newline.
pub fn to_string(v: &Value) -> String {
    let mut out = String::new();
    write(v, 0, &mut out);
    out.push('\n');
    out
}

fn scalar(v: &Value) -> bool {
    !matches!(v, Value::Array(_) | Value::Object(_))
}

fn write(v: &Value, depth: usize, out: &mut String) {
    let pad = |d: usize, out: &mut String| out.extend(std::iter::repeat_n("  ", d));
    match v {
        Value::Object(map) if !map.is_empty() => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push_str("{\n");
            for (i, k) in keys.iter().enumerate() {
                pad(depth + 1, out);
                out.push_str(&Value::String((*k).clone()).to_string());
                out.push_str(": ");
                write(&map[*k], depth + 1, out);
                out.push_str(if i + 1 < keys.len() { ",\n" } else { "\n" });
            }
            pad(depth, out);
            out.push('}');
        }
        Value::Array(xs) if !xs.is_empty() && !xs.iter().all(scalar) => {
            out.push_str("[\n");
            for (i, x) in xs.iter().enumerate() {
                pad(depth + 1, out);
                write(x, depth + 1, out);
                out.push_str(if i + 1 < xs.len() { ",\n" } else { "\n" });
            }
            pad(depth, out);
            out.push(']');
        }
        Value::Array(xs) => {
            let items: Vec<String> = xs.iter().map(|x| x.to_string()).collect();
            out.push('[');
            out.push_str(&items.join(", "));
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn sorted_and_round_trips() {
        let v = json!({"b": [1, 2], "a": {"z": [{"k": 0.5}], "y": "s"}, "c": []});
        let s = to_string(&v);
        assert!(s.find("\"a\"").unwrap() < s.find("\"b\"").unwrap());
        assert_eq!(serde_json::from_str::<Value>(&s).unwrap(), v);
        assert_eq!(num(0.8).to_string(), "0.8");
        assert_eq!(num(683.0).to_string(), "683");
        assert_eq!(num(0.8).as_f64().unwrap() as f32, 0.8f32);
    }
}
