//! The recorder's logic without DDS: which topics to record, the node's config, and the
//! [`Recorder`] that turns received samples into bag messages.

use std::time::{SystemTime, UNIX_EPOCH};

use magscan_msgs::topics::{self, TopicInfo};
use serde::{Deserialize, Serialize};

use crate::qos::design_qos_in;
use crate::raw::RawCdr;
use crate::{BagError, BagOptions, BagSummary, BagWriter};

/// Topics of the table that the recorder does not subscribe to from the start: it records them
/// once it discovers them, with ROS's default QoS (reliable, volatile, keep last 10), as it did
/// before the table existed, so that bags stay byte for byte what they were. (/magnet/initial_pose
/// is published transient local; recording it so would change the bags' channels and QoS.)
pub const RECORDED_ON_DISCOVERY: &[&str] = &[topics::INITIAL_POSE.name(), topics::POLICY_WEIGHTS.name(), topics::ROLLOUTS.name()];

/// The topics the recorder subscribes to from the start (before any publisher is discovered)
/// whenever the selection includes them, with their types and design QoS: the table's
/// (`magscan_msgs::topics::ALL`) but [`RECORDED_ON_DISCOVERY`], in table order (the order of the
/// bag's channels). Names are relative: resolved in the recorder's namespace.
pub fn design_topics() -> impl Iterator<Item = &'static TopicInfo> {
    topics::ALL.iter().filter(|t| !RECORDED_ON_DISCOVERY.contains(&t.name))
}

/// ROS's own topics, never recorded unless listed explicitly.
const INFRASTRUCTURE_TOPICS: &[&str] = &["/rosout", "/parameter_events", "/ros_discovery_info"];

/// The recorder node's parameters (`--ros-args -p name:=value`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RecorderConfig {
    /// Bag directory to create; "" = `rosbag2_YYYY_MM_DD-HH_MM_SS` in the working directory.
    pub bag: String,
    /// Comma-separated topics to record; "" with `regex` "" = every topic.
    pub topics: String,
    /// Record the topics whose name matches this regular expression (in addition to `topics`).
    pub regex: String,
    /// Reader history depth (samples): large, so bursts are not lost before they are taken.
    #[schemars(range(min = MIN_DEPTH, max = MAX_DEPTH))]
    pub depth: i64,
    /// Flush the bag at least this often (s): the most a SIGKILL loses.
    pub flush_interval_s: f64,
    /// How often to look for newly discovered topics (s).
    pub discovery_interval_s: f64,
}

impl Default for RecorderConfig {
    fn default() -> Self {
        RecorderConfig { bag: String::new(), topics: String::new(), regex: String::new(), depth: 1000, flush_interval_s: 0.5, discovery_interval_s: 0.5 }
    }
}

/// Which topics to record.
#[derive(Debug, Clone)]
pub struct TopicFilter {
    list: Vec<String>,
    regex: Option<regex::Regex>,
    /// The recorder's namespace: "every topic" means every topic under it.
    namespace: String,
}

impl TopicFilter {
    /// From the config; a bad regular expression is a one-line error.
    pub fn new(config: &RecorderConfig) -> Result<TopicFilter, RecordConfigError> {
        let list = config.topics.split(',').map(str::trim).filter(|t| !t.is_empty()).map(String::from).collect();
        let regex = if config.regex.is_empty() {
            None
        } else {
            Some(regex::Regex::new(&config.regex).map_err(|error| RecordConfigError::Regex { regex: config.regex.clone(), error })?)
        };
        Ok(TopicFilter { list, regex, namespace: "/".into() })
    }

    /// The same filter for a recorder in `namespace` (`-r __ns:=`): with no list and no regex it
    /// records the topics under that namespace only, so loops side by side get one bag each.
    pub fn in_namespace(mut self, namespace: &str) -> TopicFilter {
        self.namespace = namespace.to_string();
        self
    }

    /// Whether `topic` is recorded.
    pub fn matches(&self, topic: &str) -> bool {
        if self.list.iter().any(|t| t == topic) {
            return true;
        }
        match &self.regex {
            Some(r) => r.is_match(topic),
            None => {
                let ns = self.namespace.trim_end_matches('/');
                let ours = ns.is_empty() || topic.strip_prefix(ns).is_some_and(|rest| rest.starts_with('/'));
                self.list.is_empty() && ours && !INFRASTRUCTURE_TOPICS.iter().any(|t| topic.ends_with(t))
            }
        }
    }
}

/// Why a recorder config was refused (one line).
#[derive(Debug, thiserror::Error)]
pub enum RecordConfigError {
    /// `depth` out of range.
    #[error("depth must be in 1..=1000000 samples, got {0}")]
    Depth(i64),
    /// An interval that is not a positive number of seconds.
    #[error("{name} must be a positive number of seconds, got {value}")]
    NotPositive {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A regular expression that does not compile (its multi-line message on one line).
    #[error("regex {regex:?}: {}", error.to_string().replace('\n', " "))]
    Regex {
        /// The expression.
        regex: String,
        /// Why.
        error: regex::Error,
    },
}

/// The recorder's reader history depth limits (samples).
pub const MIN_DEPTH: i64 = 1;
/// See [`MIN_DEPTH`].
pub const MAX_DEPTH: i64 = 1_000_000;

/// Check the config: one-line errors.
pub fn check_config(c: &RecorderConfig) -> Result<(), RecordConfigError> {
    if !(MIN_DEPTH..=MAX_DEPTH).contains(&c.depth) {
        return Err(RecordConfigError::Depth(c.depth));
    }
    for (name, v) in [("flush_interval_s", c.flush_interval_s), ("discovery_interval_s", c.discovery_interval_s)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(RecordConfigError::NotPositive { name, value: v });
        }
    }
    TopicFilter::new(c).map(|_| ())
}

/// `rosbag2_YYYY_MM_DD-HH_MM_SS` (UTC) for a time since the epoch, as `ros2 bag record` names bags.
pub fn default_bag_name(since_epoch_s: u64) -> String {
    let days = (since_epoch_s / 86_400) as i64;
    let secs = since_epoch_s % 86_400;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + if month <= 2 { 1 } else { 0 };
    format!("rosbag2_{year:04}_{month:02}_{day:02}-{:02}_{:02}_{:02}", secs / 3600, secs % 3600 / 60, secs % 60)
}

/// Wall-clock nanoseconds since the epoch.
pub fn wall_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
}

/// Counters of a recording.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordStats {
    /// Messages written.
    pub messages: u64,
    /// Topics recorded.
    pub topics: usize,
    /// Topics skipped because their type has no definition here.
    pub skipped_topics: Vec<String>,
}

/// Turns received samples into a bag.
pub struct Recorder {
    bag: BagWriter,
    stats: RecordStats,
    /// The recorder node's namespace (for the design QoS of its graph's topics).
    namespace: String,
}

impl Recorder {
    /// Create the bag.
    pub fn create(dir: &std::path::Path, config: &RecorderConfig) -> Result<Recorder, BagError> {
        let options = BagOptions { flush_interval: std::time::Duration::from_secs_f64(config.flush_interval_s), ..Default::default() };
        Ok(Recorder { bag: BagWriter::create(dir, options)?, stats: RecordStats::default(), namespace: "/".into() })
    }

    /// The recorder of a node in `namespace` (its graph's topics get the design QoS).
    pub fn in_namespace(mut self, namespace: &str) -> Recorder {
        self.namespace = namespace.to_string();
        self
    }

    /// Start recording `topic` of `type_name`; false (and the topic is remembered as skipped)
    /// when magscan_msgs has no definition for the type, which the bag's schema needs.
    pub fn add_topic(&mut self, topic: &str, type_name: &str) -> Result<bool, BagError> {
        let Some(definition) = magscan_msgs::definition(type_name) else {
            if !self.stats.skipped_topics.iter().any(|t| t == topic) {
                self.stats.skipped_topics.push(topic.to_string());
            }
            return Ok(false);
        };
        self.bag.add_topic(topic, type_name, definition, &[design_qos_in(&self.namespace, topic)])?;
        self.stats.topics += 1;
        Ok(true)
    }

    /// One received sample: payload, receive time and the publisher's source timestamp (ns).
    pub fn on_sample(&mut self, topic: &str, sample: &RawCdr, received_ns: u64, source_ns: Option<u64>) -> Result<(), BagError> {
        self.bag.write(topic, received_ns, source_ns.unwrap_or(received_ns), &sample.to_bag_bytes())?;
        self.stats.messages += 1;
        Ok(())
    }

    /// Flush if due (call while idle).
    pub fn tick(&mut self) -> Result<(), BagError> {
        self.bag.flush_if_due()
    }

    /// Close the bag.
    pub fn close(self) -> Result<(BagSummary, RecordStats), BagError> {
        let stats = self.stats;
        Ok((self.bag.close()?, stats))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(topics: &str, regex: &str) -> RecorderConfig {
        RecorderConfig { topics: topics.into(), regex: regex.into(), ..Default::default() }
    }

    /// The topics and order of the recorder's table before it was derived from
    /// `magscan_msgs::topics`: the bag's channels come in this order.
    #[test]
    fn design_topics_are_the_recorders_table() {
        let expected = [
            ("clock", "rosgraph_msgs/msg/Clock"),
            ("capsule/odom", "nav_msgs/msg/Odometry"),
            ("capsule/camera/pose", "geometry_msgs/msg/PoseStamped"),
            ("coverage", "magscan_msgs/msg/Coverage"),
            ("coverage/map", "sensor_msgs/msg/PointCloud2"),
            ("coverage/regions", "sensor_msgs/msg/PointCloud2"),
            ("stomach/mesh", "visualization_msgs/msg/Marker"),
            ("magnet/cmd_vel", "geometry_msgs/msg/Twist"),
            ("magnet/pose", "geometry_msgs/msg/PoseStamped"),
            ("tf", "tf2_msgs/msg/TFMessage"),
            ("tf_static", "tf2_msgs/msg/TFMessage"),
            ("episode", "magscan_msgs/msg/Episode"),
        ];
        let got: Vec<(&str, &str)> = design_topics().map(|t| (t.name, t.type_name)).collect();
        assert_eq!(got, expected);
    }

    #[test]
    fn topic_selection() {
        let all = TopicFilter::new(&config("", "")).unwrap();
        assert!(all.matches("/coverage") && all.matches("/anything"));
        assert!(!all.matches("/rosout"));
        let list = TopicFilter::new(&config("/coverage, /episode", "")).unwrap();
        assert!(list.matches("/coverage") && list.matches("/episode") && !list.matches("/clock"));
        let re = TopicFilter::new(&config("/clock", "^/capsule/")).unwrap();
        assert!(re.matches("/capsule/odom") && re.matches("/clock") && !re.matches("/coverage"));
        let err = TopicFilter::new(&config("", "(")).unwrap_err().to_string();
        assert!(err.starts_with("regex \"(\":") && !err.contains('\n'), "{err}");
    }

    #[test]
    fn bad_configs_are_one_line_errors() {
        assert!(check_config(&RecorderConfig::default()).is_ok());
        assert!(check_config(&RecorderConfig { depth: 0, ..Default::default() }).unwrap_err().to_string().contains("depth"));
        assert!(check_config(&RecorderConfig { flush_interval_s: f64::NAN, ..Default::default() }).unwrap_err().to_string().contains("flush_interval_s"));
    }

    #[test]
    fn bag_names_follow_ros2_bag_record() {
        assert_eq!(default_bag_name(0), "rosbag2_1970_01_01-00_00_00");
        assert_eq!(default_bag_name(1_781_234_567), "rosbag2_2026_06_12-03_22_47");
        assert_eq!(default_bag_name(951_782_400), "rosbag2_2000_02_29-00_00_00");
    }

    #[test]
    fn recorder_writes_samples_and_skips_unknown_types() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("rec");
        let mut rec = Recorder::create(&dir, &RecorderConfig::default()).unwrap();
        assert!(rec.add_topic("/coverage", "magscan_msgs/msg/Coverage").unwrap());
        assert!(!rec.add_topic("/image", "sensor_msgs/msg/Image").unwrap());
        let sample = &magscan_msgs::samples::of_type("magscan_msgs/msg/Coverage");
        let raw = RawCdr::from_bag_bytes(&sample.cdr).unwrap();
        rec.on_sample("/coverage", &raw, 2_000, Some(1_500)).unwrap();
        rec.on_sample("/coverage", &raw, 3_000, None).unwrap();
        let (summary, stats) = rec.close().unwrap();
        assert_eq!(summary.message_count, 2);
        assert_eq!(stats, RecordStats { messages: 2, topics: 1, skipped_topics: vec!["/image".into()] });
        let messages = crate::BagReader::open(&dir).unwrap().messages(None).unwrap();
        assert_eq!((messages[0].log_time, messages[0].publish_time), (2_000, 1_500));
        assert_eq!((messages[1].log_time, messages[1].publish_time), (3_000, 3_000));
        assert_eq!(messages[0].data, sample.cdr);
    }
}
