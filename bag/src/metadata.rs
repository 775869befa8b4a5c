//! `metadata.yaml` of a rosbag2 bag directory, version 5 (Humble's; Jazzy reads it too, with the
//! QoS enums as integers).

use serde::{Deserialize, Serialize};

/// rosbag2 metadata format version written.
pub const METADATA_VERSION: u32 = 5;

/// The whole file: one top-level key.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MetadataFile {
    /// The bag's information.
    pub rosbag2_bagfile_information: BagInfo,
}

/// Nanoseconds (duration).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Nanoseconds {
    /// Duration (ns).
    pub nanoseconds: u64,
}

/// Nanoseconds since the epoch (time point).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct NanosecondsSinceEpoch {
    /// Time since the epoch (ns).
    pub nanoseconds_since_epoch: u64,
}

/// `rosbag2_bagfile_information`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BagInfo {
    /// Format version.
    pub version: u32,
    /// Storage plugin (`mcap`).
    pub storage_identifier: String,
    /// Log time from the first to the last message.
    pub duration: Nanoseconds,
    /// Log time of the first message.
    pub starting_time: NanosecondsSinceEpoch,
    /// Messages in the bag.
    pub message_count: u64,
    /// Every topic with its message count.
    pub topics_with_message_count: Vec<TopicWithMessageCount>,
    /// "" (chunk compression inside MCAP is not rosbag2 compression).
    #[serde(default)]
    pub compression_format: String,
    /// "".
    #[serde(default)]
    pub compression_mode: String,
    /// The storage files, relative to the bag directory.
    pub relative_file_paths: Vec<String>,
    /// Per-file statistics.
    #[serde(default)]
    pub files: Vec<FileInfo>,
}

/// A topic and how many messages it has.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TopicWithMessageCount {
    /// The topic.
    pub topic_metadata: TopicMetadata,
    /// Messages on it.
    pub message_count: u64,
}

/// A topic's name, type, serialization and QoS.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TopicMetadata {
    /// Topic name.
    pub name: String,
    /// `pkg/msg/Type`.
    #[serde(rename = "type")]
    pub type_name: String,
    /// `cdr`.
    pub serialization_format: String,
    /// YAML list of offered QoS profiles (see [`crate::qos`]).
    #[serde(default)]
    pub offered_qos_profiles: String,
}

/// One storage file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FileInfo {
    /// Path relative to the bag directory.
    pub path: String,
    /// Log time of its first message.
    pub starting_time: NanosecondsSinceEpoch,
    /// Log time span.
    pub duration: Nanoseconds,
    /// Messages in it.
    pub message_count: u64,
}
