//! `magscan_bag`: rosbag2 bag directories (MCAP storage) that rosbag2 (Humble, Jazzy), rosbags
//! and the mcap tools read, written and read without DDS. `recorder_node` and `magscan play` are
//! the DDS wiring over it; `magscan compare` uses it directly.
//!
//! - [`writer::BagWriter`]: the bag writer (crash-safe: readable after every flush).
//! - [`reader::BagReader`]: reads our bags (and rosbag2's MCAP bags).
//! - [`qos`]: `offered_qos_profiles` in the integer form Humble and Jazzy read.
//! - [`record`]: what the recorder node records and how samples become bag messages.
//! - [`raw`]: CDR payloads passed through untouched, and DDS ↔ ROS name mapping.
//! - [`compare`]: coverage curves from bags (`magscan compare`).
//! - [`play`]: replay timing and selection (`magscan play`), publishing behind [`play::Publish`].
//! - [`render`]: pictures of a scan, from a bag or any [`render::Scene`] (`magscan render`).
#![warn(missing_docs)]

pub mod compare;
pub mod metadata;
pub mod play;
pub mod qos;
pub mod raw;
pub mod reader;
pub mod record;
pub mod render;
mod sink;
pub mod writer;

use std::path::{Path, PathBuf};

pub use reader::{BagMessage, BagReader};
pub use writer::{BagOptions, BagSummary, BagWriter};

/// Everything that can go wrong with a bag, each naming the file or topic.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// Refusing to overwrite.
    #[error("{0} already exists; bags are never overwritten (choose another name)")]
    Exists(PathBuf),
    /// Not usable as a bag directory name.
    #[error("{0} is not a usable bag directory path")]
    BadPath(PathBuf),
    /// I/O failure.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// MCAP failure (corrupt or truncated file when reading).
    #[error("{path}: MCAP: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The error.
        source: mcap::McapError,
    },
    /// Bad metadata.yaml.
    #[error("{path}: {message}")]
    Metadata {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Writing to a topic that was not added.
    #[error("topic {0} was not added to the bag")]
    UnknownTopic(String),
    /// A topic seen with two types.
    #[error("topic {topic} has type {existing} in the bag, not {new}")]
    TypeConflict {
        /// Topic.
        topic: String,
        /// Type already recorded.
        existing: String,
        /// Type now offered.
        new: String,
    },
}

impl BagError {
    fn io(path: &Path, source: std::io::Error) -> BagError {
        BagError::Io { path: path.to_path_buf(), source }
    }
    fn mcap(path: &Path, source: mcap::McapError) -> BagError {
        BagError::Mcap { path: path.to_path_buf(), source }
    }
}
