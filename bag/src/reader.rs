//! Reads rosbag2 MCAP bags: a bag directory (`metadata.yaml` + storage files) or a single `.mcap`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::metadata::MetadataFile;
use crate::BagError;

/// One recorded message.
#[derive(Debug, Clone)]
pub struct BagMessage {
    /// Topic name.
    pub topic: String,
    /// `pkg/msg/Type` (the channel's schema name).
    pub type_name: String,
    /// When the recorder received it (ns).
    pub log_time: u64,
    /// The source's stamp (ns).
    pub publish_time: u64,
    /// CDR with encapsulation header.
    pub data: Vec<u8>,
}

/// A topic of the bag.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    /// `pkg/msg/Type`.
    pub type_name: String,
    /// Messages on it.
    pub message_count: u64,
    /// `offered_qos_profiles` YAML, if recorded.
    pub offered_qos_profiles: String,
    /// The `ros2msg` schema text.
    pub definition: String,
}

/// An opened bag.
pub struct BagReader {
    path: PathBuf,
    files: Vec<(PathBuf, Vec<u8>)>,
    metadata: Option<MetadataFile>,
}

impl BagReader {
    /// Open a bag directory or a single `.mcap` file.
    pub fn open(path: &Path) -> Result<BagReader, BagError> {
        let io = |p: &Path, e| BagError::Io { path: p.to_path_buf(), source: e };
        if path.is_file() {
            let bytes = std::fs::read(path).map_err(|e| io(path, e))?;
            return Ok(BagReader { path: path.to_path_buf(), files: vec![(path.to_path_buf(), bytes)], metadata: None });
        }
        if !path.is_dir() {
            return Err(io(path, std::io::Error::new(std::io::ErrorKind::NotFound, "no such bag directory or file")));
        }
        let metadata_path = path.join("metadata.yaml");
        let metadata: Option<MetadataFile> = if metadata_path.exists() {
            let text = std::fs::read_to_string(&metadata_path).map_err(|e| io(&metadata_path, e))?;
            Some(serde_norway::from_str(&text).map_err(|e| BagError::Metadata { path: metadata_path.clone(), message: format!("not rosbag2 metadata: {e}") })?)
        } else {
            None
        };
        let file_paths: Vec<PathBuf> = match &metadata {
            Some(m) => {
                let info = &m.rosbag2_bagfile_information;
                if info.storage_identifier != "mcap" {
                    return Err(BagError::Metadata { path: metadata_path, message: format!("storage {:?} is not mcap", info.storage_identifier) });
                }
                info.relative_file_paths.iter().map(|p| path.join(p)).collect()
            }
            None => {
                // No metadata.yaml (e.g. a rosbag2 recording that was killed): every .mcap in the directory.
                let mut found: Vec<PathBuf> = std::fs::read_dir(path)
                    .map_err(|e| io(path, e))?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
                    .collect();
                found.sort();
                found
            }
        };
        if file_paths.is_empty() {
            return Err(BagError::Metadata { path: path.to_path_buf(), message: "no .mcap storage file".into() });
        }
        let mut files = Vec::new();
        for p in file_paths {
            let bytes = std::fs::read(&p).map_err(|e| io(&p, e))?;
            files.push((p, bytes));
        }
        Ok(BagReader { path: path.to_path_buf(), files, metadata })
    }

    /// The bag's name: its directory name (or the file stem).
    pub fn name(&self) -> String {
        let name = if self.path.is_file() { self.path.file_stem() } else { self.path.file_name() };
        name.map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| self.path.display().to_string())
    }

    /// The parsed metadata.yaml, if the bag has one.
    pub fn metadata(&self) -> Option<&MetadataFile> {
        self.metadata.as_ref()
    }

    /// Every topic with its type, count, QoS and schema, from the MCAP channels.
    pub fn topics(&self) -> Result<BTreeMap<String, TopicInfo>, BagError> {
        let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
        self.for_each_raw(&mut |channel: &mcap::Channel, _message| {
            topics.entry(channel.topic.clone()).or_insert_with(|| channel_info(channel)).message_count += 1;
        })?;
        Ok(topics)
    }

    /// Call `f` for every message (in file order, which is receive order for our bags),
    /// optionally only for the `topics` listed.
    pub fn for_each_message(&self, topics: Option<&[&str]>, mut f: impl FnMut(BagMessage)) -> Result<(), BagError> {
        self.for_each_raw(
            &mut |channel, message| {
                if topics.is_none_or(|t| t.contains(&channel.topic.as_str())) {
                    f(BagMessage {
                        topic: channel.topic.clone(),
                        type_name: channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
                        log_time: message.log_time,
                        publish_time: message.publish_time,
                        data: message.data.to_vec(),
                    })
                }
            },
        )
    }

    /// Every message, optionally of the listed topics only.
    pub fn messages(&self, topics: Option<&[&str]>) -> Result<Vec<BagMessage>, BagError> {
        let mut out = Vec::new();
        self.for_each_message(topics, |m| out.push(m))?;
        Ok(out)
    }

    fn for_each_raw(&self, f: &mut dyn FnMut(&mcap::Channel, &mcap::Message)) -> Result<(), BagError> {
        for (path, bytes) in &self.files {
            let stream = mcap::MessageStream::new(bytes).map_err(|e| BagError::Mcap { path: path.clone(), source: e })?;
            for message in stream {
                let message = message.map_err(|e| BagError::Mcap { path: path.clone(), source: e })?;
                f(&message.channel, &message);
            }
        }
        Ok(())
    }
}

fn channel_info(channel: &mcap::Channel) -> TopicInfo {
    TopicInfo {
        type_name: channel.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
        message_count: 0,
        offered_qos_profiles: channel.metadata.get("offered_qos_profiles").cloned().unwrap_or_default(),
        definition: channel.schema.as_ref().map(|s| String::from_utf8_lossy(&s.data).into_owned()).unwrap_or_default(),
    }
}
