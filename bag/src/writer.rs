//! The rosbag2 bag writer: a directory with `metadata.yaml` and `NAME_0.mcap` (profile `ros2`,
//! one `ros2msg` schema per type, `cdr` channels carrying `offered_qos_profiles`, zstd chunks,
//! statistics and indexes in the summary), flushed so that it is readable at any moment.

use std::collections::{BTreeMap, HashMap};
use std::fs::{self, OpenOptions};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::metadata::*;
use crate::qos::{offered_qos_profiles_yaml, QosProfile};
use crate::sink::{self, SinkFile, TailSink};
use crate::BagError;

/// How a bag is written.
#[derive(Debug, Clone)]
pub struct BagOptions {
    /// Flush (finish the chunk, write it, update metadata.yaml) at least this often; what arrived
    /// after the last flush is what a SIGKILL loses.
    pub flush_interval: Duration,
    /// zstd level (0 = zstd's default, 3).
    pub zstd_level: u32,
    /// Target uncompressed chunk size (bytes).
    pub chunk_size: u64,
}

impl Default for BagOptions {
    fn default() -> Self {
        BagOptions { flush_interval: Duration::from_millis(500), zstd_level: 0, chunk_size: 768 * 1024 }
    }
}

struct Topic {
    channel_id: u16,
    type_name: String,
    qos_yaml: String,
    message_count: u64,
}

/// What a closed bag holds.
#[derive(Debug, Clone)]
pub struct BagSummary {
    /// The bag directory.
    pub dir: PathBuf,
    /// Messages written.
    pub message_count: u64,
    /// Size of the MCAP file (bytes).
    pub file_bytes: u64,
    /// Log time of the first message (ns since the epoch), if any.
    pub start_ns: Option<u64>,
    /// Log time of the last message (ns), if any.
    pub end_ns: Option<u64>,
}

/// Writes one bag directory.
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap: mcap::Writer<TailSink>,
    sink: SinkFile,
    schemas: HashMap<String, u16>,
    topics: BTreeMap<String, Topic>,
    sequence: u32,
    start_ns: Option<u64>,
    end_ns: Option<u64>,
    message_count: u64,
    options: BagOptions,
    last_flush: Instant,
    dirty: bool,
    flushed_messages: u64,
}

impl BagWriter {
    /// Create the bag directory `dir` (it must not exist: bags are never overwritten) with
    /// `<dir name>_0.mcap` and a first `metadata.yaml`.
    pub fn create(dir: &Path, options: BagOptions) -> Result<BagWriter, BagError> {
        if dir.exists() {
            return Err(BagError::Exists(dir.to_path_buf()));
        }
        let name = dir
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| !n.is_empty())
            .ok_or_else(|| BagError::BadPath(dir.to_path_buf()))?
            .to_string();
        fs::create_dir_all(dir).map_err(|e| BagError::io(dir, e))?;
        let file_name = format!("{name}_0.mcap");
        let path = dir.join(&file_name);
        let file = OpenOptions::new().read(true).write(true).create_new(true).open(&path).map_err(|e| BagError::io(&path, e))?;
        let (tail_sink, sink) = sink::create(file);
        let write_options = mcap::WriteOptions::new()
            .profile("ros2")
            // The name from before the bag crate existed: bags stay byte for byte what they were.
            .library(concat!("magscan recorder_node ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(options.zstd_level)
            .compression_threads(0)
            .chunk_size(Some(options.chunk_size));
        let mcap = write_options.create(tail_sink).map_err(|e| BagError::mcap(&path, e))?;
        let mut writer = BagWriter {
            dir: dir.to_path_buf(),
            file_name,
            mcap,
            sink,
            schemas: HashMap::new(),
            topics: BTreeMap::new(),
            sequence: 0,
            start_ns: None,
            end_ns: None,
            message_count: 0,
            options,
            last_flush: Instant::now(),
            dirty: true,
            flushed_messages: 0,
        };
        writer.flush()?;
        Ok(writer)
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Messages that are on disk in readable form (as of the last flush).
    pub fn flushed_messages(&self) -> u64 {
        self.flushed_messages
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.message_count
    }

    /// Whether `topic` has been added.
    pub fn has_topic(&self, topic: &str) -> bool {
        self.topics.contains_key(topic)
    }

    /// Add a topic of type `type_name` (`pkg/msg/Type`) with its full `ros2msg` definition and the
    /// QoS its publishers offer. Adding the same topic again with the same type is a no-op.
    pub fn add_topic(&mut self, topic: &str, type_name: &str, definition: &str, qos: &[QosProfile]) -> Result<(), BagError> {
        if let Some(existing) = self.topics.get(topic) {
            if existing.type_name == type_name {
                return Ok(());
            }
            return Err(BagError::TypeConflict { topic: topic.into(), existing: existing.type_name.clone(), new: type_name.into() });
        }
        let path = self.dir.join(&self.file_name);
        let schema_id = match self.schemas.get(type_name) {
            Some(&id) => id,
            None => {
                let id = self.mcap.add_schema(type_name, "ros2msg", definition.as_bytes()).map_err(|e| BagError::mcap(&path, e))?;
                self.schemas.insert(type_name.to_string(), id);
                id
            }
        };
        let qos_yaml = offered_qos_profiles_yaml(qos);
        let metadata = BTreeMap::from([("offered_qos_profiles".to_string(), qos_yaml.clone())]);
        let channel_id = self.mcap.add_channel(schema_id, topic, "cdr", &metadata).map_err(|e| BagError::mcap(&path, e))?;
        self.topics.insert(topic.to_string(), Topic { channel_id, type_name: type_name.into(), qos_yaml, message_count: 0 });
        self.dirty = true;
        Ok(())
    }

    /// Write one message: `cdr` with its encapsulation header, `log_time_ns` = when the recorder
    /// received it, `publish_time_ns` = the source's stamp (ns since the epoch of the clock used).
    /// Flushes when the flush interval has passed.
    pub fn write(&mut self, topic: &str, log_time_ns: u64, publish_time_ns: u64, cdr: &[u8]) -> Result<(), BagError> {
        let channel_id = self.topics.get(topic).ok_or_else(|| BagError::UnknownTopic(topic.into()))?.channel_id;
        let header = mcap::records::MessageHeader { channel_id, sequence: self.sequence, log_time: log_time_ns, publish_time: publish_time_ns };
        let path = self.dir.join(&self.file_name);
        self.mcap.write_to_known_channel(&header, cdr).map_err(|e| BagError::mcap(&path, e))?;
        self.sequence = self.sequence.wrapping_add(1);
        self.topics.get_mut(topic).expect("checked above").message_count += 1;
        self.message_count += 1;
        self.start_ns = Some(self.start_ns.map_or(log_time_ns, |s| s.min(log_time_ns)));
        self.end_ns = Some(self.end_ns.map_or(log_time_ns, |e| e.max(log_time_ns)));
        self.dirty = true;
        self.flush_if_due()
    }

    /// Flush if the flush interval has passed since the last flush (call this periodically
    /// while idle too).
    pub fn flush_if_due(&mut self) -> Result<(), BagError> {
        if self.dirty && self.last_flush.elapsed() >= self.options.flush_interval {
            self.flush()?;
        }
        Ok(())
    }

    /// Finish the current chunk, put it on disk with a provisional end, and rewrite metadata.yaml.
    pub fn flush(&mut self) -> Result<(), BagError> {
        let path = self.dir.join(&self.file_name);
        self.mcap.flush().map_err(|e| BagError::mcap(&path, e))?;
        self.sink.persist(false).map_err(|e| BagError::io(&path, e))?;
        self.write_metadata()?;
        self.last_flush = Instant::now();
        self.dirty = false;
        self.flushed_messages = self.message_count;
        Ok(())
    }

    /// Write the summary (statistics, indexes) and footer, sync, and write the final metadata.yaml.
    pub fn close(mut self) -> Result<BagSummary, BagError> {
        let path = self.dir.join(&self.file_name);
        self.mcap.finish().map_err(|e| BagError::mcap(&path, e))?;
        self.sink.persist(true).map_err(|e| BagError::io(&path, e))?;
        self.write_metadata()?;
        Ok(BagSummary {
            dir: self.dir.clone(),
            message_count: self.message_count,
            file_bytes: self.sink.persisted_len(),
            start_ns: self.start_ns,
            end_ns: self.end_ns,
        })
    }

    fn write_metadata(&self) -> Result<(), BagError> {
        let start = self.start_ns.unwrap_or(0);
        let duration = self.end_ns.map_or(0, |end| end - start);
        let info = BagInfo {
            version: METADATA_VERSION,
            storage_identifier: "mcap".into(),
            duration: Nanoseconds { nanoseconds: duration },
            starting_time: NanosecondsSinceEpoch { nanoseconds_since_epoch: start },
            message_count: self.message_count,
            topics_with_message_count: self
                .topics
                .iter()
                .map(|(name, t)| TopicWithMessageCount {
                    topic_metadata: TopicMetadata {
                        name: name.clone(),
                        type_name: t.type_name.clone(),
                        serialization_format: "cdr".into(),
                        offered_qos_profiles: t.qos_yaml.clone(),
                    },
                    message_count: t.message_count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![self.file_name.clone()],
            files: vec![FileInfo {
                path: self.file_name.clone(),
                starting_time: NanosecondsSinceEpoch { nanoseconds_since_epoch: start },
                duration: Nanoseconds { nanoseconds: duration },
                message_count: self.message_count,
            }],
        };
        let yaml = serde_norway::to_string(&MetadataFile { rosbag2_bagfile_information: info }).expect("metadata serializes");
        // Atomic replace, so a kill never leaves a half-written metadata.yaml.
        let tmp = self.dir.join(".metadata.yaml.tmp");
        let path = self.dir.join("metadata.yaml");
        fs::write(&tmp, yaml).map_err(|e| BagError::io(&tmp, e))?;
        fs::rename(&tmp, &path).map_err(|e| BagError::io(&path, e))?;
        Ok(())
    }
}

