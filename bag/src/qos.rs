//! QoS profiles as rosbag2 stores them in `offered_qos_profiles` (metadata.yaml and the MCAP
//! channel metadata): a YAML list of profiles with the rmw enums as integers, the form that both
//! Humble (which only knows integers) and Jazzy (which reads integers for bag versions below 9)
//! read.

use magscan_msgs::topics;
use serde::{Deserialize, Serialize};

/// `rmw_qos_history_policy_e`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum History {
    /// RMW_QOS_POLICY_HISTORY_SYSTEM_DEFAULT = 0.
    SystemDefault = 0,
    /// RMW_QOS_POLICY_HISTORY_KEEP_LAST = 1.
    KeepLast = 1,
    /// RMW_QOS_POLICY_HISTORY_KEEP_ALL = 2.
    KeepAll = 2,
}

/// `rmw_qos_reliability_policy_e`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reliability {
    /// RMW_QOS_POLICY_RELIABILITY_SYSTEM_DEFAULT = 0.
    SystemDefault = 0,
    /// RMW_QOS_POLICY_RELIABILITY_RELIABLE = 1.
    Reliable = 1,
    /// RMW_QOS_POLICY_RELIABILITY_BEST_EFFORT = 2.
    BestEffort = 2,
}

/// `rmw_qos_durability_policy_e`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    /// RMW_QOS_POLICY_DURABILITY_SYSTEM_DEFAULT = 0.
    SystemDefault = 0,
    /// RMW_QOS_POLICY_DURABILITY_TRANSIENT_LOCAL = 1.
    TransientLocal = 1,
    /// RMW_QOS_POLICY_DURABILITY_VOLATILE = 2.
    Volatile = 2,
}

/// `rmw_time_t` as rosbag2 writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RmwTime {
    /// Seconds (s).
    pub sec: u64,
    /// Nanoseconds (ns).
    pub nsec: u64,
}

/// One offered QoS profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QosProfile {
    /// History kind.
    pub history: History,
    /// History depth (samples); 0 with KeepAll.
    pub depth: u32,
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
}

impl QosProfile {
    /// Reliable, volatile, keep last `depth`.
    pub fn reliable(depth: u32) -> QosProfile {
        QosProfile { history: History::KeepLast, depth, reliability: Reliability::Reliable, durability: Durability::Volatile }
    }
    /// Best effort, volatile, keep last `depth`.
    pub fn best_effort(depth: u32) -> QosProfile {
        QosProfile { reliability: Reliability::BestEffort, ..QosProfile::reliable(depth) }
    }
    /// Reliable, transient local, keep last `depth` (latched topics: /stomach/mesh, /episode, /tf_static).
    pub fn latched(depth: u32) -> QosProfile {
        QosProfile { durability: Durability::TransientLocal, ..QosProfile::reliable(depth) }
    }
}

/// The YAML record of one profile, field names and order as rosbag2 writes them.
#[derive(Debug, Serialize, Deserialize)]
struct QosYaml {
    history: i64,
    depth: u64,
    reliability: i64,
    durability: i64,
    deadline: RmwTime,
    lifespan: RmwTime,
    liveliness: i64,
    liveliness_lease_duration: RmwTime,
    avoid_ros_namespace_conventions: bool,
}

/// RMW_QOS_POLICY_LIVELINESS_AUTOMATIC.
const LIVELINESS_AUTOMATIC: i64 = 1;

/// The `offered_qos_profiles` string for these profiles (durations 0 = the rmw default,
/// i.e. unset deadline, lifespan and lease duration).
pub fn offered_qos_profiles_yaml(profiles: &[QosProfile]) -> String {
    let records: Vec<QosYaml> = profiles
        .iter()
        .map(|p| QosYaml {
            history: p.history as i64,
            depth: p.depth as u64,
            reliability: p.reliability as i64,
            durability: p.durability as i64,
            deadline: RmwTime::default(),
            lifespan: RmwTime::default(),
            liveliness: LIVELINESS_AUTOMATIC,
            liveliness_lease_duration: RmwTime::default(),
            avoid_ros_namespace_conventions: false,
        })
        .collect();
    if records.is_empty() {
        return String::new();
    }
    serde_norway::to_string(&records).expect("QoS records serialize to YAML")
}

/// Why an `offered_qos_profiles` string did not parse.
#[derive(Debug, thiserror::Error)]
pub enum QosParseError {
    /// Not YAML.
    #[error("offered_qos_profiles: {0}")]
    Yaml(serde_norway::Error),
    /// A field that is not an integer.
    #[error("offered_qos_profiles: bad {0}")]
    Bad(String),
    /// A field name that is not one of the policy's names.
    #[error("offered_qos_profiles: unknown {key} {value:?}")]
    Unknown {
        /// The field.
        key: String,
        /// Its value.
        value: String,
    },
    /// A field that is missing.
    #[error("offered_qos_profiles: missing {0}")]
    Missing(String),
}

/// Parse an `offered_qos_profiles` string back (integers, or Jazzy's strings).
pub fn parse_offered_qos_profiles(yaml: &str) -> Result<Vec<QosProfile>, QosParseError> {
    if yaml.trim().is_empty() {
        return Ok(Vec::new());
    }
    let values: Vec<serde_norway::Value> = serde_norway::from_str(yaml).map_err(QosParseError::Yaml)?;
    let field = |v: &serde_norway::Value, key: &str, names: &[&str]| -> Result<i64, QosParseError> {
        match &v[key] {
            serde_norway::Value::Number(n) => n.as_i64().ok_or_else(|| QosParseError::Bad(key.to_string())),
            serde_norway::Value::String(s) => names
                .iter()
                .position(|n| n.eq_ignore_ascii_case(s))
                .map(|i| i as i64)
                .ok_or_else(|| QosParseError::Unknown { key: key.to_string(), value: s.clone() }),
            _ => Err(QosParseError::Missing(key.to_string())),
        }
    };
    values
        .iter()
        .map(|v| {
            let history = match field(v, "history", &["system_default", "keep_last", "keep_all"])? {
                1 => History::KeepLast,
                2 => History::KeepAll,
                _ => History::SystemDefault,
            };
            let reliability = match field(v, "reliability", &["system_default", "reliable", "best_effort"])? {
                1 => Reliability::Reliable,
                2 => Reliability::BestEffort,
                _ => Reliability::SystemDefault,
            };
            let durability = match field(v, "durability", &["system_default", "transient_local", "volatile"])? {
                1 => Durability::TransientLocal,
                2 => Durability::Volatile,
                _ => Durability::SystemDefault,
            };
            let depth = v["depth"].as_u64().unwrap_or(0) as u32;
            Ok(QosProfile { history, depth, reliability, durability })
        })
        .collect()
}

/// [`design_qos`] of `topic` as seen from namespace `namespace`: a node graph started in `/robot1`
/// has `/robot1/clock`, `/robot1/episode`, ...
pub fn design_qos_in(namespace: &str, topic: &str) -> QosProfile {
    let ns = namespace.trim_end_matches('/');
    match topic.strip_prefix(ns).filter(|rest| !ns.is_empty() && rest.starts_with('/')) {
        Some(rest) => design_qos(rest),
        None => design_qos(topic),
    }
}

/// The offered QoS of magscan's topics (`magscan_msgs::topics`, for the recorder's
/// [`design_topics`](crate::record::design_topics)); ROS defaults (reliable, volatile, keep last
/// 10) for anything else. `topic` is absolute, in the root namespace (see [`design_qos_in`]).
pub fn design_qos(topic: &str) -> QosProfile {
    let relative = topic.strip_prefix('/');
    crate::record::design_topics().find(|t| relative == Some(t.name)).map_or(QosProfile::reliable(10), |t| t.qos.into())
}

impl From<topics::Qos> for QosProfile {
    fn from(qos: topics::Qos) -> QosProfile {
        let (history, depth) = match qos.history {
            topics::History::KeepLast(depth) => (History::KeepLast, depth),
            topics::History::KeepAll => (History::KeepAll, 0),
        };
        let reliability = match qos.reliability {
            topics::Reliability::Reliable => Reliability::Reliable,
            topics::Reliability::BestEffort => Reliability::BestEffort,
        };
        let durability = match qos.durability {
            topics::Durability::Volatile => Durability::Volatile,
            topics::Durability::TransientLocal => Durability::TransientLocal,
        };
        QosProfile { history, depth, reliability, durability }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The values of the recorder's QoS table before it was derived from `magscan_msgs::topics`:
    /// what bags carry in `offered_qos_profiles`.
    #[test]
    fn design_qos_is_unchanged() {
        let expected = [
            ("/clock", QosProfile::best_effort(1)),
            ("/capsule/odom", QosProfile::reliable(10)),
            ("/capsule/camera/pose", QosProfile::reliable(10)),
            ("/coverage", QosProfile::reliable(10)),
            ("/coverage/map", QosProfile::best_effort(1)),
            ("/coverage/regions", QosProfile::reliable(10)),
            ("/stomach/mesh", QosProfile::latched(1)),
            ("/magnet/cmd_vel", QosProfile::reliable(10)),
            ("/magnet/pose", QosProfile::reliable(10)),
            ("/magnet/initial_pose", QosProfile::reliable(10)),
            ("/tf", QosProfile::reliable(100)),
            ("/tf_static", QosProfile::latched(1)),
            ("/episode", QosProfile::latched(10)),
            ("/training/policy_weights", QosProfile::reliable(10)),
            ("/training/rollouts", QosProfile::reliable(10)),
            ("/rosout", QosProfile::reliable(10)),
            ("clock", QosProfile::reliable(10)),
        ];
        for (topic, qos) in expected {
            assert_eq!(design_qos(topic), qos, "{topic}");
        }
        let keep_all = QosProfile::from(magscan_msgs::topics::ROLLOUTS.qos());
        assert_eq!((keep_all.history, keep_all.depth), (History::KeepAll, 0));
    }

    #[test]
    fn design_qos_applies_inside_a_namespace() {
        assert_eq!(design_qos_in("/robot1", "/robot1/clock"), QosProfile::best_effort(1));
        assert_eq!(design_qos_in("/robot1", "/robot1/episode"), QosProfile::latched(10));
        assert_eq!(design_qos_in("/", "/episode"), QosProfile::latched(10));
        assert_eq!(design_qos_in("/robot1", "/robot2/clock"), QosProfile::reliable(10), "another namespace's topic is not ours");
    }

    #[test]
    fn yaml_uses_integers_in_rosbag2_field_order() {
        let yaml = offered_qos_profiles_yaml(&[QosProfile::latched(1)]);
        let expected = "- history: 1\n  depth: 1\n  reliability: 1\n  durability: 1\n  deadline:\n    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n  avoid_ros_namespace_conventions: false\n";
        assert_eq!(yaml, expected);
        assert_eq!(parse_offered_qos_profiles(&yaml).unwrap(), vec![QosProfile::latched(1)]);
    }

    #[test]
    fn jazzy_string_form_parses() {
        let yaml = "- history: keep_last\n  depth: 5\n  reliability: best_effort\n  durability: volatile\n";
        assert_eq!(parse_offered_qos_profiles(yaml).unwrap(), vec![QosProfile::best_effort(5)]);
    }
}
