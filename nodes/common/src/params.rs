//! One config struct per node, mapped to ROS parameters: every field (nested structs as dotted
//! names) is a parameter; `-p` / `--params-file` values override the defaults; an unknown name or a
//! wrong type is a one-line error. The resulting values are declared on the ROS node so that
//! `ros2 param list` / `ros2 param get` show them.

use std::collections::BTreeMap;

use ros2_client::ParameterValue;
use serde::{de::DeserializeOwned, Serialize};
use serde_json::Value;

/// Why parameters could not be applied to a node's config (one line).
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    /// The defaults do not serialize to JSON.
    #[error("{node}: config not serializable: {error}")]
    NotSerializable {
        /// Node name.
        node: String,
        /// Why.
        error: serde_json::Error,
    },
    /// No parameter of that name.
    #[error("unknown parameter `{name}` for {node} (known: {known})")]
    Unknown {
        /// The name given.
        name: String,
        /// Node name.
        node: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// A value of the wrong type.
    #[error("bad parameter value for {node}: {error} (given: {given})")]
    BadValue {
        /// Node name.
        node: String,
        /// Why.
        error: serde_json::Error,
        /// The overrides given.
        given: String,
    },
}

/// Applies `overrides` (dotted name → value) to `defaults` and returns the new config.
///
/// Errors (one line): an unknown parameter (listing the known ones), or a value of the wrong type.
pub fn apply_params<C: Serialize + DeserializeOwned>(
    node_name: &str,
    defaults: &C,
    overrides: &BTreeMap<String, Value>,
) -> Result<C, ParamsError> {
    let mut tree = serde_json::to_value(defaults).map_err(|error| ParamsError::NotSerializable { node: node_name.to_string(), error })?;
    let known = param_names(&tree);
    for (name, value) in overrides {
        if name == "use_sim_time" {
            // A standard ROS parameter every node accepts; our nodes always follow /clock.
            continue;
        }
        let slot = lookup_mut(&mut tree, name).ok_or_else(|| ParamsError::Unknown {
            name: name.clone(),
            node: node_name.to_string(),
            known: known.join(", "),
        })?;
        *slot = coerce(slot, value.clone());
    }
    serde_json::from_value(tree.clone()).map_err(|error| ParamsError::BadValue { node: node_name.to_string(), error, given: describe(overrides) })
}

/// The config as flat `(name, value)` ROS parameters, for declaring them on the node.
pub fn to_ros_parameters<C: Serialize>(config: &C) -> Vec<(String, ParameterValue)> {
    let tree = serde_json::to_value(config).unwrap_or(Value::Null);
    let mut flat = BTreeMap::new();
    crate::args::flatten("", &tree, &mut flat);
    flat.into_iter().map(|(k, v)| (k, to_parameter_value(&v))).collect()
}

fn param_names(tree: &Value) -> Vec<String> {
    let mut flat = BTreeMap::new();
    crate::args::flatten("", tree, &mut flat);
    flat.into_keys().collect()
}

fn lookup_mut<'a>(tree: &'a mut Value, dotted: &str) -> Option<&'a mut Value> {
    let mut cur = tree;
    for part in dotted.split('.') {
        cur = cur.as_object_mut()?.get_mut(part)?;
    }
    // Only leaves are parameters.
    if cur.is_object() { None } else { Some(cur) }
}

/// ROS users write `-p rate:=2` for a double; accept integers where the default is a float.
fn coerce(default: &Value, given: Value) -> Value {
    match (default, &given) {
        (Value::Number(d), Value::Number(g)) if d.is_f64() && !g.is_f64() => {
            g.as_f64().map(Value::from).unwrap_or(given)
        }
        _ => given,
    }
}

fn describe(overrides: &BTreeMap<String, Value>) -> String {
    overrides.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(", ")
}

fn to_parameter_value(v: &Value) -> ParameterValue {
    match v {
        Value::Null => ParameterValue::NotSet,
        Value::Bool(b) => ParameterValue::Boolean(*b),
        Value::Number(n) if n.is_f64() => ParameterValue::Double(n.as_f64().unwrap_or(f64::NAN)),
        Value::Number(n) => n.as_i64().map(ParameterValue::Integer).unwrap_or(ParameterValue::Double(n.as_f64().unwrap_or(f64::NAN))),
        Value::String(s) => ParameterValue::String(s.clone()),
        Value::Array(items) => {
            if items.iter().all(Value::is_boolean) {
                ParameterValue::BooleanArray(items.iter().filter_map(Value::as_bool).collect())
            } else if items.iter().all(|x| x.is_i64() || x.is_u64()) {
                ParameterValue::IntegerArray(items.iter().filter_map(Value::as_i64).collect())
            } else if items.iter().all(Value::is_number) {
                ParameterValue::DoubleArray(items.iter().filter_map(Value::as_f64).collect())
            } else {
                ParameterValue::StringArray(items.iter().map(|x| x.as_str().map(str::to_string).unwrap_or_else(|| x.to_string())).collect())
            }
        }
        Value::Object(_) => ParameterValue::String(v.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;
    use serde_json::json;

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        gap_m: f64,
    }
    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Cfg {
        seed: u64,
        rate: f64,
        name: String,
        inner: Inner,
    }
    fn cfg() -> Cfg {
        Cfg { seed: 1, rate: 1.0, name: "a".into(), inner: Inner { gap_m: 0.05 } }
    }

    #[test]
    fn overrides_nested_and_coerces_int_to_float() {
        let o = BTreeMap::from([("rate".to_string(), json!(2)), ("inner.gap_m".to_string(), json!(0.1))]);
        let c = apply_params("n", &cfg(), &o).unwrap();
        assert_eq!(c, Cfg { seed: 1, rate: 2.0, name: "a".into(), inner: Inner { gap_m: 0.1 } });
    }

    #[test]
    fn unknown_parameter_is_one_line_error_listing_known() {
        let o = BTreeMap::from([("sede".to_string(), json!(2))]);
        let e = apply_params("sim_node", &cfg(), &o).unwrap_err().to_string();
        assert!(e.starts_with("unknown parameter `sede` for sim_node"), "{e}");
        assert!(e.contains("inner.gap_m") && !e.contains('\n'), "{e}");
        let o = BTreeMap::from([("inner".to_string(), json!(2))]);
        assert!(apply_params("n", &cfg(), &o).unwrap_err().to_string().contains("unknown parameter `inner`"));
    }

    #[test]
    fn wrong_type_is_an_error() {
        let o = BTreeMap::from([("seed".to_string(), json!("x"))]);
        let e = apply_params("n", &cfg(), &o).unwrap_err().to_string();
        assert!(e.contains("bad parameter value") && !e.contains('\n'), "{e}");
    }

    #[test]
    fn declares_flat_typed_parameters() {
        let p = to_ros_parameters(&cfg());
        assert!(p.contains(&("inner.gap_m".to_string(), ParameterValue::Double(0.05))));
        assert!(p.contains(&("seed".to_string(), ParameterValue::Integer(1))));
        assert!(p.contains(&("name".to_string(), ParameterValue::String("a".into()))));
    }
}
