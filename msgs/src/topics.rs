//! The topic table: every topic magscan's nodes declare, with its message type and QoS, declared
//! once (docs/ARCHITECTURE.md's node-graph and training tables say the same; a test checks it).
//!
//! Plain data, no DDS: `magscan_ros` turns a [`Qos`] into ros2-client's profile and makes
//! endpoints from a [`Topic`] (`node.publisher_on(&topics::ODOM)`), `magscan_bag` turns it into
//! rosbag2's `offered_qos_profiles`. Names are relative (`capsule/odom`): each node resolves them
//! in its namespace, so in the default namespace they are `/capsule/odom` and `-r __ns:=/NS`
//! moves a whole graph. A [`Topic`] carries its message type, so publishing the wrong type on it
//! does not compile. ROS's own topics that ros2-client makes itself (/rosout, /parameter_events,
//! the parameter services) are not here.

use std::fmt;
use std::marker::PhantomData;

use crate::geometry_msgs::{PoseStamped, Twist};
use crate::nav_msgs::Odometry;
use crate::rosgraph_msgs::Clock;
use crate::sensor_msgs::PointCloud2;
use crate::tf2_msgs::TFMessage;
use crate::visualization_msgs::Marker;
use crate::{Coverage, Episode, PolicyWeights, RolloutBatch, RosMessage};

/// Whether lost samples are resent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reliability {
    /// Lost samples are resent.
    Reliable,
    /// Lost samples stay lost (publishers never wait).
    BestEffort,
}

/// Whether a subscriber that joins late gets samples published before it joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Durability {
    /// Only samples published while the subscriber exists.
    Volatile,
    /// The last samples of the history too ("latched").
    TransientLocal,
}

/// How many samples an endpoint keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum History {
    /// The last `depth` samples.
    KeepLast(u32),
    /// Every sample until it is taken (or acknowledged).
    KeepAll,
}

/// A topic's QoS as plain data (deadline, lifespan and liveliness are always ROS's defaults).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Qos {
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
    /// History.
    pub history: History,
}

impl Qos {
    /// Reliable, volatile, keep last `depth` (ROS's `rmw_qos_profile_default` is depth 10).
    pub const fn reliable(depth: u32) -> Qos {
        Qos { reliability: Reliability::Reliable, durability: Durability::Volatile, history: History::KeepLast(depth) }
    }

    /// Best effort, volatile, keep last `depth`.
    pub const fn best_effort(depth: u32) -> Qos {
        Qos { reliability: Reliability::BestEffort, ..Qos::reliable(depth) }
    }

    /// Reliable, transient local ("latched"), keep last `depth`.
    pub const fn latched(depth: u32) -> Qos {
        Qos { durability: Durability::TransientLocal, ..Qos::reliable(depth) }
    }

    /// The same with keep-all history.
    pub const fn keep_all(self) -> Qos {
        Qos { history: History::KeepAll, ..self }
    }
}

/// A topic whose messages are `M`: its relative name and QoS. `M`'s ROS type name is
/// `M::TYPE_NAME`.
pub struct Topic<M> {
    name: &'static str,
    qos: Qos,
    // fn() -> M: a marker only (Topic is Copy, Send and Sync whatever M is).
    message: PhantomData<fn() -> M>,
}

impl<M: RosMessage> Topic<M> {
    /// The topic `name` (relative) of `M` with `qos`.
    pub const fn new(name: &'static str, qos: Qos) -> Topic<M> {
        Topic { name, qos, message: PhantomData }
    }

    /// The relative name (`capsule/odom`), resolved in each node's namespace.
    pub const fn name(&self) -> &'static str {
        self.name
    }

    /// The QoS every endpoint on the topic uses.
    pub const fn qos(&self) -> Qos {
        self.qos
    }

    /// The message type name, `pkg/msg/Type`.
    pub const fn type_name(&self) -> &'static str {
        M::TYPE_NAME
    }

    /// The entry without its Rust type, for lists of topics of different types.
    pub const fn info(&self) -> TopicInfo {
        TopicInfo { name: self.name, type_name: M::TYPE_NAME, qos: self.qos }
    }
}

impl<M> Clone for Topic<M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for Topic<M> {}

impl<M> fmt::Debug for Topic<M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Topic").field("name", &self.name).field("type", &std::any::type_name::<M>()).field("qos", &self.qos).finish()
    }
}

/// A table entry with its message type as a name: what a recorder or a bag needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicInfo {
    /// Relative name.
    pub name: &'static str,
    /// `pkg/msg/Type`.
    pub type_name: &'static str,
    /// QoS.
    pub qos: Qos,
}

/// Simulation time (sim → all).
pub const CLOCK: Topic<Clock> = Topic::new("clock", Qos::best_effort(1));
/// Capsule odometry, frame world, child capsule, twist in the capsule frame (sim → actuator, policy).
pub const ODOM: Topic<Odometry> = Topic::new("capsule/odom", Qos::reliable(10));
/// The camera's optical centre, REP-103 optical frame (sim → recorder).
pub const CAMERA_POSE: Topic<PoseStamped> = Topic::new("capsule/camera/pose", Qos::reliable(10));
/// Coverage after each control step (sim → all).
pub const COVERAGE: Topic<Coverage> = Topic::new("coverage", Qos::reliable(10));
/// The coverage point cloud, low rate (sim → viewers).
pub const COVERAGE_MAP: Topic<PointCloud2> = Topic::new("coverage/map", Qos::best_effort(1));
/// Seen fraction per coarse region, every step: the extended observation needs each step's, so
/// reliable as /coverage (sim → policy).
pub const COVERAGE_REGIONS: Topic<PointCloud2> = Topic::new("coverage/regions", Qos::reliable(10));
/// The stomach mesh marker, published once (sim → viewers).
pub const STOMACH_MESH: Topic<Marker> = Topic::new("stomach/mesh", Qos::latched(1));
/// Magnet velocity commands (policy or teleop → actuator).
pub const CMD_VEL: Topic<Twist> = Topic::new("magnet/cmd_vel", Qos::reliable(10));
/// The magnet's pose after each step (actuator → sim, policy).
pub const MAGNET_POSE: Topic<PoseStamped> = Topic::new("magnet/pose", Qos::reliable(10));
/// Where the world put the magnet at an episode's start (sim → actuator).
pub const INITIAL_POSE: Topic<PoseStamped> = Topic::new("magnet/initial_pose", Qos::latched(10));
/// Transforms, depth 100 as tf2_ros's broadcaster (sim, actuator).
pub const TF: Topic<TFMessage> = Topic::new("tf", Qos::reliable(100));
/// Static transforms, depth 1 as tf2_ros's static broadcaster (sim).
pub const TF_STATIC: Topic<TFMessage> = Topic::new("tf_static", Qos::latched(1));
/// Episode start and end (sim → all).
pub const EPISODE: Topic<Episode> = Topic::new("episode", Qos::latched(10));
/// The learner's newest policy; depth 1, so a late worker gets the newest (learner → workers).
pub const POLICY_WEIGHTS: Topic<PolicyWeights> = Topic::new("training/policy_weights", Qos::latched(1));
/// The workers' experience (workers → learner). Keep-last would let a busy learner's reader drop
/// batches silently (its depth counts every worker's samples of the keyless topic together);
/// keep-all keeps each until the learner takes it, and the workers' own pacing bounds how many wait.
pub const ROLLOUTS: Topic<RolloutBatch> = Topic::new("training/rollouts", Qos::reliable(10).keep_all());

/// Every topic of the table: the node graph's in docs/ARCHITECTURE.md's order ([`NODE_GRAPH`]), then the
/// distributed-training ones ([`TRAINING`]).
pub const ALL: &[TopicInfo] = &[
    CLOCK.info(),
    ODOM.info(),
    CAMERA_POSE.info(),
    COVERAGE.info(),
    COVERAGE_MAP.info(),
    COVERAGE_REGIONS.info(),
    STOMACH_MESH.info(),
    CMD_VEL.info(),
    MAGNET_POSE.info(),
    INITIAL_POSE.info(),
    TF.info(),
    TF_STATIC.info(),
    EPISODE.info(),
    POLICY_WEIGHTS.info(),
    ROLLOUTS.info(),
];

/// How many of [`ALL`]'s topics are the node graph's (the rest are training's).
const NODE_GRAPH_LEN: usize = 13;

/// The node graph's topics, in docs/ARCHITECTURE.md's order.
pub const NODE_GRAPH: &[TopicInfo] = ALL.split_at(NODE_GRAPH_LEN).0;

/// The distributed-training topics (learner_node, rollout_node).
pub const TRAINING: &[TopicInfo] = ALL.split_at(NODE_GRAPH_LEN).1;

/// The entry of `name` (relative, or absolute in the root namespace: `/clock` is `clock`).
pub fn find(name: &str) -> Option<&'static TopicInfo> {
    let name = name.strip_prefix('/').unwrap_or(name);
    ALL.iter().find(|t| t.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_is_the_node_graph_then_training_with_unique_names() {
        assert_eq!(TRAINING, [POLICY_WEIGHTS.info(), ROLLOUTS.info()]);
        assert_eq!((NODE_GRAPH.first(), NODE_GRAPH.last()), (Some(&CLOCK.info()), Some(&EPISODE.info())));
        for (i, t) in ALL.iter().enumerate() {
            assert!(!t.name.starts_with('/') && !t.name.ends_with('/'), "{} is not relative", t.name);
            assert!(ALL[..i].iter().all(|u| u.name != t.name), "{} twice", t.name);
            assert!(crate::definition(t.type_name).is_some(), "{}: no definition of {}", t.name, t.type_name);
        }
        assert_eq!(find("/coverage/map"), Some(&COVERAGE_MAP.info()));
        assert_eq!(find("episode").map(|t| t.type_name), Some("magscan_msgs/msg/Episode"));
        assert_eq!(find("/rosout"), None);
    }

    /// docs/ARCHITECTURE.md's topic tables (`| /topic | pkg/Type ... | from → to | QoS |`) say
    /// what this table declares: every row is a topic here with that type, and the QoS words
    /// (reliable / best effort, transient local, a depth, keep-all) match; every topic is in a row.
    #[test]
    fn table_matches_the_architecture_doc() {
        let doc = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/ARCHITECTURE.md"));
        let mut documented = Vec::new();
        for row in doc.lines().filter(|l| l.starts_with("| /")) {
            let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
            let [names, ty, _from_to, qos] = cells[..] else { panic!("not a topic row: {row}") };
            let ty = ty.split_whitespace().next().unwrap();
            let names: Vec<&str> = names.split(", ").collect();
            // "/tf, /tf_static | ... | reliable 100 / transient local": one QoS per name.
            let parts: Vec<&str> = if names.len() > 1 { qos.split(" / ").collect() } else { vec![qos] };
            assert_eq!(names.len(), parts.len(), "{row}");
            for (name, words) in names.iter().zip(&parts) {
                let t = find(name).unwrap_or_else(|| panic!("{name} is documented but not in the table"));
                assert_eq!(t.type_name.replace("/msg/", "/"), ty, "{name}");
                check_words(name, words, qos, t.qos);
                documented.push(t.name);
            }
        }
        for t in ALL {
            assert!(documented.contains(&t.name), "/{} is not in docs/ARCHITECTURE.md's tables", t.name);
        }
    }

    /// `words` (one topic's part of the QoS cell `cell`) describe `qos`; a part without a
    /// reliability takes the cell's ("reliable 100 / transient local").
    fn check_words(name: &str, words: &str, cell: &str, qos: Qos) {
        let reliability_in = |w: &str| {
            if w.contains("best effort") {
                Some(Reliability::BestEffort)
            } else if w.contains("reliable") {
                Some(Reliability::Reliable)
            } else {
                None
            }
        };
        let reliability = reliability_in(words).or(reliability_in(cell)).unwrap_or_else(|| panic!("{name}: no reliability in {cell:?}"));
        assert_eq!(qos.reliability, reliability, "{name}: {words}");
        let durability = if words.contains("transient local") { Durability::TransientLocal } else { Durability::Volatile };
        assert_eq!(qos.durability, durability, "{name}: {words}");
        let depth: Option<u32> = words.split(|c: char| !c.is_ascii_digit()).find(|w| !w.is_empty()).map(|w| w.parse().unwrap());
        match qos.history {
            History::KeepAll => assert!(words.contains("keep-all"), "{name}: {words}"),
            History::KeepLast(d) => {
                assert!(!words.contains("keep-all"), "{name}: {words}");
                // Latched rows may leave the depth out.
                if let Some(depth) = depth {
                    assert_eq!(d, depth, "{name}: {words}");
                }
            }
        }
    }
}
