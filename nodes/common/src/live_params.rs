//! What `ros2 param describe` and `ros2 param set` do with a node's config (issue 12 item 2).
//!
//! - **Describe**: every parameter's description is its field's doc comment in the config struct (one
//!   home), read through the struct's `schemars::JsonSchema`; an enum's values are its constraint, and
//!   `#[schemars(range(min = .., max = ..))]` on a field is its range.
//! - **Set**: a node names the parameters that may change while it runs ([`NodeParameters::live`]); a new
//!   value is applied to a copy of the config, which must deserialize and pass the node's own check,
//!   before `set` is accepted, and the node picks the new config up with [`LiveConfig::poll`]. Every other
//!   parameter is read-only (refused with the reason; its descriptor says `read_only`).

use std::collections::BTreeMap;
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};

use ros2_client::parameters::{NumericRange, ParameterDescriptor};
use ros2_client::ParameterValue;
use schemars::JsonSchema;
use serde::{de::DeserializeOwned, Serialize};
use serde_json::Value;

/// What `describe` says of one parameter.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParamDoc {
    /// The field's doc comment.
    pub description: String,
    /// E.g. the values an enum takes.
    pub constraints: String,
    /// Inclusive range from the schema (`minimum`, `maximum`), if the field has one.
    pub range: Option<(f64, f64)>,
    /// The field is an integer (its range is an IntegerRange).
    pub integer: bool,
}

/// The doc of every parameter of `C` (dotted names, as [`crate::params::to_ros_parameters`] flattens).
pub fn docs<C: JsonSchema>() -> BTreeMap<String, ParamDoc> {
    let schema = schemars::schema_for!(C);
    let root = schema.as_value();
    let defs = root.get("$defs").cloned().unwrap_or(Value::Null);
    let mut out = BTreeMap::new();
    walk("", root, &defs, &mut out);
    out
}

fn resolve<'a>(node: &'a Value, defs: &'a Value) -> &'a Value {
    let reference = node.get("$ref").or_else(|| node.get("allOf").and_then(|a| a.get(0)).and_then(|x| x.get("$ref")));
    match reference.and_then(Value::as_str).and_then(|r| r.strip_prefix("#/$defs/")) {
        Some(name) => defs.get(name).unwrap_or(node),
        None => node,
    }
}

fn walk(prefix: &str, node: &Value, defs: &Value, out: &mut BTreeMap<String, ParamDoc>) {
    let target = resolve(node, defs);
    if let Some(props) = target.get("properties").and_then(Value::as_object) {
        for (k, child) in props {
            let name = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            walk(&name, child, defs, out);
        }
        return;
    }
    let text = |v: &Value, key: &str| v.get(key).and_then(Value::as_str).map(str::to_string);
    let description = text(node, "description").or_else(|| text(target, "description")).unwrap_or_default();
    let mut values: Vec<String> = Vec::new();
    if let Some(e) = target.get("enum").and_then(Value::as_array) {
        values.extend(e.iter().filter_map(Value::as_str).map(str::to_string));
    }
    for variant in target.get("oneOf").and_then(Value::as_array).into_iter().flatten() {
        if let Some(c) = variant.get("const").and_then(Value::as_str) {
            values.push(c.to_string());
        }
        values.extend(variant.get("enum").and_then(Value::as_array).into_iter().flatten().filter_map(Value::as_str).map(str::to_string));
    }
    let constraints = if values.is_empty() { String::new() } else { format!("one of: {}", values.join(", ")) };
    let bound = |key: &str| node.get(key).or_else(|| target.get(key)).and_then(Value::as_f64);
    let range = match (bound("minimum"), bound("maximum")) {
        (None, None) => None,
        (lo, hi) => Some((lo.unwrap_or(f64::MIN), hi.unwrap_or(f64::MAX))),
    };
    let integer = [node, target].iter().any(|v| match v.get("type") {
        Some(Value::String(t)) => t == "integer",
        Some(Value::Array(ts)) => ts.iter().any(|t| t == "integer"),
        _ => false,
    });
    out.insert(prefix.to_string(), ParamDoc { description: first_paragraph(&description), constraints, range, integer });
}

/// Doc comments can run over several paragraphs; `describe` shows the first, on one line.
fn first_paragraph(s: &str) -> String {
    s.split("\n\n").next().unwrap_or("").split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The parameters a node declares: their values, their docs, and which of them may change while it runs.
pub struct NodeParameters {
    /// Flat `(name, value)` pairs.
    pub values: Vec<(String, ParameterValue)>,
    /// What `describe` says of each.
    pub docs: BTreeMap<String, ParamDoc>,
    pub(crate) live: Option<LiveSetter>,
}

impl LiveSetter {
    /// Whether `name` is one of the live parameters.
    pub(crate) fn covers(&self, name: &str) -> bool {
        self.names.iter().any(|n| n == name)
    }
}

/// Undescribed, read-only parameters (probes and tests).
impl From<Vec<(String, ParameterValue)>> for NodeParameters {
    fn from(values: Vec<(String, ParameterValue)>) -> NodeParameters {
        NodeParameters { values, docs: BTreeMap::new(), live: None }
    }
}

/// The validator and set action behind live parameters (type-erased over the config).
pub(crate) struct LiveSetter {
    pub(crate) names: Vec<String>,
    /// Checks a new value: `Ok` = accept, else the reason (a string, as the ROS protocol carries it).
    pub(crate) validate: Box<dyn Fn(&str, &ParameterValue) -> Result<(), String> + Send + Sync>,
    /// Applies an accepted value.
    pub(crate) apply: Box<dyn Fn(&str, &ParameterValue) + Send + Sync>,
}

impl NodeParameters {
    /// Every field of `config` as a read-only parameter, described from `C`'s schema.
    pub fn of<C: Serialize + JsonSchema>(config: &C) -> NodeParameters {
        NodeParameters { values: crate::params::to_ros_parameters(config), docs: docs::<C>(), live: None }
    }

    /// As [`Self::of`], with `names` settable while the node runs: a value is accepted when the config with
    /// it deserializes and passes `check`; the node reads accepted changes from the returned [`LiveConfig`].
    /// `check` is the node's own config check; its error's message is the reason `set` gives (the ROS
    /// protocol carries the reason as a string).
    pub fn live<C, E>(config: &C, names: &[&str], check: fn(&C) -> Result<(), E>) -> (NodeParameters, LiveConfig<C>)
    where
        C: Serialize + DeserializeOwned + JsonSchema + 'static,
        E: std::fmt::Display + 'static,
    {
        let mut p = Self::of(config);
        let tree = Arc::new(Mutex::new(serde_json::to_value(config).unwrap_or(Value::Null)));
        let (tx, rx): (Sender<Value>, Receiver<Value>) = channel();
        let candidate = {
            let tree = tree.clone();
            move |name: &str, value: &ParameterValue| -> Result<Value, String> {
                let mut t = tree.lock().unwrap_or_else(|e| e.into_inner()).clone();
                let slot = lookup_mut(&mut t, name).ok_or_else(|| format!("no parameter `{name}`"))?;
                *slot = from_parameter_value(value).ok_or_else(|| format!("`{name}`: unsupported value type"))?;
                Ok(t)
            }
        };
        let candidate = Arc::new(candidate);
        let validate = {
            let candidate = candidate.clone();
            move |name: &str, value: &ParameterValue| -> Result<(), String> {
                let t = candidate(name, value)?;
                let c: C = serde_json::from_value(t).map_err(|e| format!("`{name}`: {e}"))?;
                check(&c).map_err(|e| e.to_string())
            }
        };
        let apply = {
            let tree = tree.clone();
            move |name: &str, value: &ParameterValue| {
                if let Ok(t) = candidate(name, value) {
                    *tree.lock().unwrap_or_else(|e| e.into_inner()) = t.clone();
                    let _ = tx.send(t);
                }
            }
        };
        p.live = Some(LiveSetter { names: names.iter().map(|s| s.to_string()).collect(), validate: Box::new(validate), apply: Box::new(apply) });
        (p, LiveConfig { rx, _config: std::marker::PhantomData })
    }

    /// Whether `name` may be set while the node runs.
    pub fn is_live(&self, name: &str) -> bool {
        self.live.as_ref().is_some_and(|l| l.covers(name))
    }

    /// The names settable while the node runs.
    pub(crate) fn live_names(&self) -> Vec<String> {
        self.live.as_ref().map(|l| l.names.clone()).unwrap_or_default()
    }
}

impl ParamDoc {
    /// The ROS descriptor of parameter `name` with this doc.
    pub fn descriptor(&self, name: &str, read_only: bool) -> ParameterDescriptor {
        let mut constraints = self.constraints.clone();
        if read_only {
            let note = "read-only while the node runs (set it at start with -p)";
            constraints = if constraints.is_empty() { note.to_string() } else { format!("{constraints}; {note}") };
        }
        ParameterDescriptor {
            name: name.to_string(),
            param_type: ros2_client::parameters::ParameterType::NotSet, // the store puts the value's type
            description: self.description.clone(),
            additional_constraints: constraints,
            read_only,
            dynamic_typing: false,
            range: match self.range {
                Some((lo, hi)) if self.integer => NumericRange::IntegerRange {
                    from_value: lo.max(i64::MIN as f64) as i64,
                    to_value: hi.min(i64::MAX as f64) as i64,
                    step: 0,
                },
                Some((from_value, to_value)) => NumericRange::FloatingPointRange { from_value, to_value, step: 0.0 },
                None => NumericRange::NotSpecified,
            },
        }
    }
}

/// A node's view of its live parameters: the newest config after accepted `ros2 param set`s.
pub struct LiveConfig<C> {
    rx: Receiver<Value>,
    _config: std::marker::PhantomData<fn() -> C>,
}

impl<C: DeserializeOwned> LiveConfig<C> {
    /// The config as changed since the last poll, if it changed (never blocks).
    pub fn poll(&mut self) -> Option<C> {
        let newest = self.rx.try_iter().last()?;
        serde_json::from_value(newest).ok()
    }
}

fn lookup_mut<'a>(tree: &'a mut Value, dotted: &str) -> Option<&'a mut Value> {
    let mut cur = tree;
    for part in dotted.split('.') {
        cur = cur.as_object_mut()?.get_mut(part)?;
    }
    if cur.is_object() { None } else { Some(cur) }
}

fn from_parameter_value(v: &ParameterValue) -> Option<Value> {
    Some(match v {
        ParameterValue::NotSet => return None,
        ParameterValue::Boolean(b) => Value::from(*b),
        ParameterValue::Integer(i) => Value::from(*i),
        ParameterValue::Double(d) => Value::from(*d),
        ParameterValue::String(s) => Value::from(s.clone()),
        ParameterValue::ByteArray(b) => Value::from(b.clone()),
        ParameterValue::BooleanArray(b) => Value::from(b.clone()),
        ParameterValue::IntegerArray(i) => Value::from(i.clone()),
        ParameterValue::DoubleArray(d) => Value::from(d.clone()),
        ParameterValue::StringArray(s) => Value::from(s.clone()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    /// A test node's mode.
    #[derive(Serialize, Deserialize, JsonSchema, Clone, Copy, Debug, PartialEq)]
    #[serde(rename_all = "snake_case")]
    enum Mode {
        /// Stepwise.
        Lockstep,
        /// Paced.
        Realtime,
    }
    /// Inner settings.
    #[derive(Serialize, Deserialize, JsonSchema, Clone, Debug, PartialEq)]
    struct Inner {
        /// Gap to keep, m.
        ///
        /// A second paragraph that describe leaves out.
        gap_m: f64,
    }
    /// A test node's config.
    #[derive(Serialize, Deserialize, JsonSchema, Clone, Debug, PartialEq)]
    struct Cfg {
        /// Sim seconds per wall second.
        #[schemars(range(min = 0.01, max = 100.0))]
        rate: f64,
        /// How time advances.
        mode: Mode,
        /// Nested.
        inner: Inner,
        /// Samples kept.
        #[schemars(range(min = 1, max = 1000))]
        depth: i64,
    }
    fn cfg() -> Cfg {
        Cfg { rate: 1.0, mode: Mode::Lockstep, inner: Inner { gap_m: 0.07 }, depth: 10 }
    }
    fn check(c: &Cfg) -> Result<(), String> { // any Display error
        if c.rate > 0.0 { Ok(()) } else { Err(format!("rate must be > 0 (got {})", c.rate)) }
    }

    #[test]
    fn docs_come_from_the_doc_comments_with_enum_values_and_ranges() {
        let d = docs::<Cfg>();
        assert_eq!(d.keys().collect::<Vec<_>>(), ["depth", "inner.gap_m", "mode", "rate"]);
        assert!(d["depth"].integer && !d["rate"].integer);
        assert_eq!(d["rate"].description, "Sim seconds per wall second.");
        assert_eq!(d["rate"].range, Some((0.01, 100.0)));
        assert_eq!(d["inner.gap_m"].description, "Gap to keep, m.");
        assert_eq!(d["mode"].description, "How time advances.");
        assert_eq!(d["mode"].constraints, "one of: lockstep, realtime");
        // Every declared parameter has a doc.
        let names: Vec<String> = crate::params::to_ros_parameters(&cfg()).into_iter().map(|(n, _)| n).collect();
        assert_eq!(names, d.keys().cloned().collect::<Vec<_>>());
    }

    #[test]
    fn a_live_value_is_checked_on_a_copy_and_reaches_the_node_only_when_applied() {
        let (p, mut live) = NodeParameters::live(&cfg(), &["rate"], check);
        assert!(p.is_live("rate") && !p.is_live("mode"));
        let setter = p.live.as_ref().unwrap();
        assert_eq!((setter.validate)("rate", &ParameterValue::Double(-1.0)), Err("rate must be > 0 (got -1)".to_string()));
        assert!(live.poll().is_none(), "a refused value changes nothing");
        assert_eq!((setter.validate)("rate", &ParameterValue::Double(4.0)), Ok(()));
        assert!(live.poll().is_none(), "validating is not applying");
        (setter.apply)("rate", &ParameterValue::Double(4.0));
        (setter.apply)("rate", &ParameterValue::Double(5.0));
        assert_eq!(live.poll(), Some(Cfg { rate: 5.0, ..cfg() }), "the newest config");
        assert!(live.poll().is_none());
    }

    #[test]
    fn descriptors_say_read_only_with_the_reason_and_carry_the_range() {
        let p = NodeParameters::of(&cfg());
        let rate = p.docs["rate"].descriptor("rate", false);
        assert!(!rate.read_only && rate.description == "Sim seconds per wall second.");
        assert!(matches!(rate.range, NumericRange::FloatingPointRange { from_value, to_value, .. } if from_value == 0.01 && to_value == 100.0));
        let depth = p.docs["depth"].descriptor("depth", true);
        assert!(matches!(depth.range, NumericRange::IntegerRange { from_value: 1, to_value: 1000, .. }));
        let mode = p.docs["mode"].descriptor("mode", true);
        assert!(mode.read_only && mode.additional_constraints.starts_with("one of: lockstep, realtime; read-only"), "{}", mode.additional_constraints);
    }
}
