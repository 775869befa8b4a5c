//! `recorder_node`: the DDS side of recording and replaying bags. The bags themselves (writer,
//! reader, QoS profiles, which topics to record, replay timing) are `magscan_bag`'s; this crate
//! only subscribes and publishes.
#![warn(missing_docs)]

pub mod dds;
