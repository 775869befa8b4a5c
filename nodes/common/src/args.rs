//! The usual subset of ROS 2 command-line arguments (`--ros-args ... [--]`):
//! `-p name:=value` / `--param name:=value`, `--params-file FILE`, `-r from:=to` / `--remap from:=to`
//! (including `-r __ns:=/ns` and `-r __node:=name`, optionally prefixed `node_name:`), and
//! `--log-level LEVEL` / `--log-level NAME:=LEVEL` (honoured by [`crate::RosNode::log`]). Everything outside `--ros-args ... --` is returned
//! untouched as the node's own arguments.

use std::collections::BTreeMap;
use std::path::PathBuf;

/// Why the command line could not be parsed (one line, names the argument).
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ArgsError {
    /// A flag that needs a value came last.
    #[error("--ros-args: `{0}` needs a value")]
    MissingValue(String),
    /// `-p` / `-r` argument without `:=`.
    #[error("--ros-args: `{flag} {arg}` is not of the form name:=value")]
    NoAssignment {
        /// The flag (`-p` or `-r`).
        flag: String,
        /// The offending argument.
        arg: String,
    },
    /// A `--ros-args` flag we do not support.
    #[error("--ros-args: unsupported argument `{0}` (supported: -p, --params-file, -r, --log-level)")]
    Unsupported(String),
    /// A `-p` value that is not valid YAML.
    #[error("--ros-args: value of parameter `{name}` is not valid YAML: {reason}")]
    BadValue {
        /// Parameter name.
        name: String,
        /// Parser message.
        reason: String,
    },
    /// A `--log-level` value that is not one of rcl's levels.
    #[error("--ros-args: --log-level `{0}`: the level must be debug, info, warn, error or fatal")]
    BadLogLevel(String),
}

/// Why a `--params-file` could not be used (one line, names the file).
#[derive(Debug, thiserror::Error)]
pub enum ParamsFileError {
    /// The file could not be read.
    #[error("--params-file {}: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why (not the `source`: the message already includes it).
        error: std::io::Error,
    },
    /// The file is not YAML.
    #[error("--params-file {}: not valid YAML: {error}", path.display())]
    Yaml {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        error: serde_norway::Error,
    },
    /// The top level is not a mapping.
    #[error("--params-file {}: top level must be a mapping of node names", path.display())]
    NotMapping {
        /// The file.
        path: PathBuf,
    },
    /// A node's section without `ros__parameters`.
    #[error("--params-file {}: section `{section}` has no `ros__parameters`", path.display())]
    NoParameters {
        /// The file.
        path: PathBuf,
        /// The section.
        section: String,
    },
}

/// Parsed ROS arguments.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosArgs {
    /// `-p name:=value` in order of appearance (value parsed as YAML, as rcl does).
    pub params: Vec<(String, serde_json::Value)>,
    /// `--params-file FILE` in order of appearance.
    pub params_files: Vec<PathBuf>,
    /// `-r from:=to` topic/service remappings (`__ns`/`__node` are taken out into the fields below).
    /// Each entry is `(node_prefix, from, to)`; `node_prefix` is `Some(name)` for `name:from:=to`.
    pub remaps: Vec<(Option<String>, String, String)>,
    /// `-r __ns:=/ns`.
    pub namespace: Option<String>,
    /// `-r __node:=name`.
    pub node_name: Option<String>,
    /// `--log-level LEVEL` (logger `None`: every node's) and `--log-level NAME:=LEVEL`, in order.
    pub log_levels: Vec<(Option<String>, ros2_client::log::LogLevel)>,
    /// Arguments that were not inside `--ros-args` (program name excluded).
    pub user_args: Vec<String>,
}

impl RosArgs {
    /// Parses `args` (without the program name).
    pub fn parse<I, S>(args: I) -> Result<RosArgs, ArgsError>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let mut out = RosArgs::default();
        let mut it = args.into_iter().map(Into::into);
        let mut in_ros = false;
        while let Some(a) = it.next() {
            if !in_ros {
                if a == "--ros-args" {
                    in_ros = true;
                } else {
                    out.user_args.push(a);
                }
                continue;
            }
            match a.as_str() {
                "--ros-args" => {}
                "--" => in_ros = false,
                "-p" | "--param" => {
                    let v = it.next().ok_or_else(|| ArgsError::MissingValue(a.clone()))?;
                    let (name, value) = split_assignment(&a, &v)?;
                    let value = parse_yaml_scalar(&name, &value)?;
                    out.params.push((name, value));
                }
                "--params-file" => {
                    let v = it.next().ok_or_else(|| ArgsError::MissingValue(a.clone()))?;
                    out.params_files.push(PathBuf::from(v));
                }
                "-r" | "--remap" => {
                    let v = it.next().ok_or_else(|| ArgsError::MissingValue(a.clone()))?;
                    let (from, to) = split_assignment(&a, &v)?;
                    let (prefix, from) = match from.split_once(':') {
                        Some((node, rest)) if !node.is_empty() => (Some(node.to_string()), rest.to_string()),
                        _ => (None, from),
                    };
                    match from.as_str() {
                        "__ns" => out.namespace = Some(to),
                        "__node" | "__name" => out.node_name = Some(to),
                        _ => out.remaps.push((prefix, from, to)),
                    }
                }
                "--log-level" => {
                    let v = it.next().ok_or_else(|| ArgsError::MissingValue(a.clone()))?;
                    let (logger, level) = match v.split_once(":=") {
                        Some((name, level)) => (Some(name.to_string()), level),
                        None => (None, v.as_str()),
                    };
                    let level = parse_log_level(level).ok_or_else(|| ArgsError::BadLogLevel(v.clone()))?;
                    out.log_levels.push((logger, level));
                }
                "--enable-rosout-logs" | "--disable-stdout-logs" | "--enable-stdout-logs" => {}
                other => return Err(ArgsError::Unsupported(other.to_string())),
            }
        }
        Ok(out)
    }

    /// The least severe level node `node_name` logs: its own `--log-level NAME:=LEVEL` if given, else the
    /// last plain `--log-level LEVEL`, else INFO (rcl's default).
    pub fn log_threshold(&self, node_name: &str) -> ros2_client::log::LogLevel {
        let named = self.log_levels.iter().rev().find(|(n, _)| n.as_deref() == Some(node_name));
        let plain = self.log_levels.iter().rev().find(|(n, _)| n.is_none());
        named.or(plain).map(|(_, l)| *l).unwrap_or(ros2_client::log::LogLevel::Info)
    }

    /// The fully qualified name of topic `topic` for node `node_name` in `namespace`, as rcl
    /// resolves it: a relative name (`capsule/odom`) goes under the namespace, `~/x` under the node
    /// (`/ns/node/x`), an absolute one stays; then the first remap rule whose `from`, resolved the
    /// same way, equals it replaces it with its `to`, also resolved.
    pub fn resolve_topic(&self, node_name: &str, namespace: &str, topic: &str) -> String {
        let fqn = resolve_name(node_name, namespace, topic);
        for (prefix, from, to) in &self.remaps {
            if prefix.as_deref().is_some_and(|p| p != node_name) {
                continue;
            }
            if resolve_name(node_name, namespace, from) == fqn {
                return resolve_name(node_name, namespace, to);
            }
        }
        fqn
    }

    /// All parameters for node `node_name` in `namespace`: params files first (in order; `/**` and
    /// the node's own section), then `-p` (later wins), as a map from dotted name to value.
    pub fn collect_params(&self, node_name: &str, namespace: &str) -> Result<BTreeMap<String, serde_json::Value>, ParamsFileError> {
        let mut map = BTreeMap::new();
        for file in &self.params_files {
            let text = std::fs::read_to_string(file).map_err(|error| ParamsFileError::Read { path: file.clone(), error })?;
            let doc: serde_json::Value = serde_norway::from_str(&text).map_err(|error| ParamsFileError::Yaml { path: file.clone(), error })?;
            let obj = doc.as_object().ok_or_else(|| ParamsFileError::NotMapping { path: file.clone() })?;
            let fqn = format!("{}/{}", namespace.trim_end_matches('/'), node_name);
            for (key, section) in obj {
                let matches = key == "/**" || key == node_name || key == &fqn || key == &format!("/{node_name}") || key == &format!("/**/{node_name}");
                if !matches {
                    continue;
                }
                let params = section
                    .get("ros__parameters")
                    .ok_or_else(|| ParamsFileError::NoParameters { path: file.clone(), section: key.clone() })?;
                flatten("", params, &mut map);
            }
        }
        for (name, value) in &self.params {
            map.insert(name.clone(), value.clone());
        }
        Ok(map)
    }
}

/// `name` resolved for node `node` in namespace `ns` (ROS 2 name resolution, without substitutions).
pub fn resolve_name(node: &str, ns: &str, name: &str) -> String {
    let ns = ns.trim_end_matches('/');
    if name.starts_with('/') {
        name.to_string()
    } else if let Some(private) = name.strip_prefix('~') {
        format!("{ns}/{node}/{}", private.trim_start_matches('/'))
    } else {
        format!("{ns}/{name}")
    }
}

fn split_assignment(flag: &str, arg: &str) -> Result<(String, String), ArgsError> {
    arg.split_once(":=")
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .filter(|(a, _)| !a.is_empty())
        .ok_or_else(|| ArgsError::NoAssignment { flag: flag.to_string(), arg: arg.to_string() })
}

/// rcl parses `-p` values as YAML: `3` is an integer, `3.0` a double, `true` a bool, `[1, 2]` an array,
/// anything else a string.
fn parse_yaml_scalar(name: &str, value: &str) -> Result<serde_json::Value, ArgsError> {
    if value.is_empty() {
        return Ok(serde_json::Value::String(String::new()));
    }
    serde_norway::from_str::<serde_json::Value>(value)
        .map_err(|e| ArgsError::BadValue { name: name.to_string(), reason: e.to_string() })
}

/// Flattens nested mappings into dotted names (`a: {b: 1}` → `a.b = 1`), as ROS 2 does.
pub fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, serde_json::Value>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, child) in m {
                let name = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten(&name, child, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.clone());
        }
    }
}

/// rcl's level names, any case (`warning` too, as rcutils accepts it).
fn parse_log_level(s: &str) -> Option<ros2_client::log::LogLevel> {
    use ros2_client::log::LogLevel;
    match s.to_ascii_lowercase().as_str() {
        "debug" => Some(LogLevel::Debug),
        "info" => Some(LogLevel::Info),
        "warn" | "warning" => Some(LogLevel::Warn),
        "error" => Some(LogLevel::Error),
        "fatal" => Some(LogLevel::Fatal),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn log_level_sets_the_threshold_globally_or_per_node() {
        use ros2_client::log::LogLevel;
        let a = RosArgs::parse(["--ros-args", "--log-level", "WARN", "--log-level", "sim_node:=debug"]).unwrap();
        assert_eq!(a.log_threshold("sim_node"), LogLevel::Debug);
        assert_eq!(a.log_threshold("policy_node"), LogLevel::Warn);
        assert_eq!(RosArgs::parse(["--ros-args"]).unwrap().log_threshold("x"), LogLevel::Info);
        let e = RosArgs::parse(["--ros-args", "--log-level", "loud"]).unwrap_err();
        assert_eq!(e, ArgsError::BadLogLevel("loud".into()));
        assert!(e.to_string().contains("`loud`"));
    }

    #[test]
    fn parses_params_remaps_ns_and_node() {
        let a = RosArgs::parse([
            "--keys", "k.txt", "--ros-args", "-p", "seed:=3", "-p", "rate:=2.0", "-p", "policy:=random", "-r",
            "__ns:=/robot", "-r", "__node:=sim2", "-r", "/capsule/odom:=/odom", "-p", "v:=[1, 2]", "--", "tail",
        ])
        .unwrap();
        assert_eq!(a.user_args, vec!["--keys", "k.txt", "tail"]);
        assert_eq!(a.params[0], ("seed".into(), json!(3)));
        assert_eq!(a.params[1], ("rate".into(), json!(2.0)));
        assert_eq!(a.params[2], ("policy".into(), json!("random")));
        assert_eq!(a.params[3], ("v".into(), json!([1, 2])));
        assert_eq!(a.namespace.as_deref(), Some("/robot"));
        assert_eq!(a.node_name.as_deref(), Some("sim2"));
        assert_eq!(a.resolve_topic("sim2", "/robot", "capsule/odom"), "/robot/capsule/odom", "relative: under the namespace");
        assert_eq!(a.resolve_topic("sim2", "/robot", "/capsule/odom"), "/odom", "the remap matches the resolved name");
        assert_eq!(a.resolve_topic("sim2", "/robot", "coverage"), "/robot/coverage");
        assert_eq!(a.resolve_topic("sim2", "/robot", "/clock"), "/clock", "absolute names stay");
        assert_eq!(a.resolve_topic("sim2", "/robot", "~/status"), "/robot/sim2/status", "private names go under the node");
    }

    #[test]
    fn relative_remaps_resolve_in_the_namespace() {
        let a = RosArgs::parse(["--ros-args", "-r", "capsule/odom:=odom_raw", "-r", "/coverage:=/all/coverage"]).unwrap();
        assert_eq!(a.resolve_topic("sim_node", "/a", "capsule/odom"), "/a/odom_raw");
        assert_eq!(a.resolve_topic("sim_node", "/", "capsule/odom"), "/odom_raw");
        assert_eq!(a.resolve_topic("sim_node", "/a", "coverage"), "/a/coverage", "/coverage is not /a/coverage");
        assert_eq!(a.resolve_topic("sim_node", "/", "coverage"), "/all/coverage");
    }

    #[test]
    fn node_prefixed_remap_applies_only_to_that_node() {
        let a = RosArgs::parse(["--ros-args", "-r", "policy_node:/magnet/cmd_vel:=/x"]).unwrap();
        assert_eq!(a.resolve_topic("policy_node", "/", "magnet/cmd_vel"), "/x");
        assert_eq!(a.resolve_topic("teleop_node", "/", "magnet/cmd_vel"), "/magnet/cmd_vel");
    }

    #[test]
    fn bad_forms_are_one_line_errors() {
        assert_eq!(
            RosArgs::parse(["--ros-args", "-p", "seed"]).unwrap_err(),
            ArgsError::NoAssignment { flag: "-p".into(), arg: "seed".into() }
        );
        assert_eq!(RosArgs::parse(["--ros-args", "-p"]).unwrap_err(), ArgsError::MissingValue("-p".into()));
        assert!(matches!(RosArgs::parse(["--ros-args", "--enclave", "x"]).unwrap_err(), ArgsError::Unsupported(_)));
    }

    #[test]
    fn params_file_sections_and_precedence() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("p.yaml");
        std::fs::write(
            &f,
            "/**:\n  ros__parameters:\n    seed: 1\n    rate: 1.0\n/**/sim_node:\n  ros__parameters:\n    steps: 7\nsim_node:\n  ros__parameters:\n    seed: 2\n    actuator:\n      gap_m: 0.1\nother:\n  ros__parameters:\n    seed: 9\n",
        )
        .unwrap();
        let a = RosArgs::parse(["--ros-args", "--params-file", f.to_str().unwrap(), "-p", "rate:=4.0"]).unwrap();
        let p = a.collect_params("sim_node", "/").unwrap();
        assert_eq!(p["seed"], json!(2));
        assert_eq!(p["rate"], json!(4.0));
        assert_eq!(p["actuator.gap_m"], json!(0.1));
        assert_eq!(p["steps"], json!(7), "`/**/sim_node` applies");
        assert!(!p.contains_key("other"));
    }
}
