//! Normalising JSON output for byte-for-byte comparisons.

use serde_json::Value;

/// The wall-clock fields of a plan report's `timings` object (milliseconds), the only
/// values that differ between runs of the same input.
pub const TIMING_FIELDS: [&str; 4] = ["load_ms", "stability_ms", "feasibility_ms", "total_ms"];

/// Replaces the wall-clock fields of every `timings` object in `value` by `null` —
/// a plan report, a batch record holding one under `report`, or any value nesting them —
/// and returns how many `timings` objects it found. Nothing else is touched.
///
/// Panics when a `timings` member is not an object holding exactly [`TIMING_FIELDS`]: a
/// new or renamed field must be classified before it can be ignored.
pub fn strip_timings(value: &mut Value) -> usize {
    match value {
        Value::Object(map) => {
            let mut found = 0;
            for (key, member) in map.iter_mut() {
                if key == "timings" {
                    null_timings(member);
                    found += 1;
                } else {
                    found += strip_timings(member);
                }
            }
            found
        }
        Value::Array(items) => items.iter_mut().map(strip_timings).sum(),
        _ => 0,
    }
}

fn null_timings(timings: &mut Value) {
    let Some(t) = timings.as_object_mut() else {
        panic!("`timings` is not an object: {timings}");
    };
    let mut keys: Vec<&str> = t.keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut expected = TIMING_FIELDS;
    expected.sort_unstable();
    assert_eq!(keys, expected, "`timings` fields");
    for v in t.values_mut() {
        *v = Value::Null;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn timings(x: f64) -> Value {
        json!({"load_ms": x, "stability_ms": x, "feasibility_ms": x, "total_ms": x})
    }

    #[test]
    fn nulls_exactly_the_timings_of_reports_and_nested_records() {
        let mut v = json!({
            "item": 3,
            "total_ms": 7.0,
            "report": {"status": "feasible", "q": [0.5, 1.0], "timings": timings(12.5)},
            "runs": [{"timings": timings(1.0), "iterations": 4}, {"other": null}],
        });
        assert_eq!(strip_timings(&mut v), 2);
        let nulls = json!({"load_ms": null, "stability_ms": null, "feasibility_ms": null, "total_ms": null});
        assert_eq!(
            v,
            json!({
                "item": 3,
                "total_ms": 7.0,
                "report": {"status": "feasible", "q": [0.5, 1.0], "timings": nulls},
                "runs": [{"timings": nulls, "iterations": 4}, {"other": null}],
            })
        );
        // Idempotent, and a value without timings is left alone.
        let before = v.clone();
        assert_eq!(strip_timings(&mut v), 2);
        assert_eq!(v, before);
        let mut error_line = json!({"item": 1, "error": "bad mesh"});
        assert_eq!(strip_timings(&mut error_line), 0);
        assert_eq!(error_line, json!({"item": 1, "error": "bad mesh"}));
    }

    #[test]
    #[should_panic(expected = "`timings` fields")]
    fn an_unknown_timing_field_is_refused() {
        let mut v = json!({"timings": {"load_ms": 1.0, "stability_ms": 1.0, "feasibility_ms": 1.0, "total_ms": 1.0, "physics_ms": 2.0}});
        strip_timings(&mut v);
    }
}
