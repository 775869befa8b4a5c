//! Prints every sample message as JSON lines: `{"type", "definition", "value", "cdr_hex"}`.
//! Read by tests/python/test_msgs_cdr.py, which compares the bytes with Python `rosbags`.

fn main() {
    for sample in magscan_msgs::samples::all() {
        let hex: String = sample.cdr.iter().map(|b| format!("{b:02x}")).collect();
        let line = serde_json::json!({
            "type": sample.type_name,
            "definition": sample.definition,
            "value": sample.json,
            "cdr_hex": hex,
        });
        println!("{line}");
    }
}
