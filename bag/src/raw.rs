//! Raw CDR passthrough for DDS endpoints: the recorder stores exactly the bytes a publisher sent
//! and `magscan play` sends exactly the bytes a bag holds, without decoding either.
//!
//! ros2-client (de)serializes every sample with `cdr_encoding` after (before) the 4-byte
//! encapsulation header. [`RawCdr`] holds the payload after that header and serializes as a
//! fixed-length tuple of octets (CDR writes those with no length prefix and no padding), and
//! deserializes by taking every remaining octet. Payloads are assumed little endian (`CDR_LE`),
//! which is what ROS 2 peers on little-endian machines send.

use serde::de::{Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeTuple, Serializer};
use serde::{Deserialize, Serialize};

/// A CDR payload without its encapsulation header.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RawCdr(pub Vec<u8>);

impl RawCdr {
    /// From a bag message (CDR with encapsulation header); `None` unless it is `CDR_LE`.
    pub fn from_bag_bytes(cdr: &[u8]) -> Option<RawCdr> {
        (cdr.len() >= 4 && cdr[..2] == magscan_msgs::CDR_LE_HEADER[..2]).then(|| RawCdr(cdr[4..].to_vec()))
    }

    /// As a bag message: `CDR_LE` header + payload.
    pub fn to_bag_bytes(&self) -> Vec<u8> {
        let mut out = magscan_msgs::CDR_LE_HEADER.to_vec();
        out.extend_from_slice(&self.0);
        out
    }
}

impl Serialize for RawCdr {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut tuple = s.serialize_tuple(self.0.len())?;
        for byte in &self.0 {
            tuple.serialize_element(byte)?;
        }
        tuple.end()
    }
}

impl<'de> Deserialize<'de> for RawCdr {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<RawCdr, D::Error> {
        struct Rest;
        impl<'de> Visitor<'de> for Rest {
            type Value = RawCdr;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("any CDR payload")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawCdr, A::Error> {
                let mut bytes = Vec::new();
                // The CDR decoder reports the end of the payload as an error: that is the end.
                while let Ok(Some(byte)) = seq.next_element::<u8>() {
                    bytes.push(byte);
                }
                Ok(RawCdr(bytes))
            }
        }
        d.deserialize_tuple(usize::MAX, Rest)
    }
}

/// `pkg/msg/Type` from a DDS type name `pkg::msg::dds_::Type_`.
pub fn ros_type_from_dds(dds: &str) -> Option<String> {
    let parts: Vec<&str> = dds.split("::").collect();
    match parts.as_slice() {
        [pkg, kind, "dds_", ty] => Some(format!("{pkg}/{kind}/{}", ty.strip_suffix('_')?)),
        _ => None,
    }
}

/// ROS topic name from a DDS topic name (`rt/coverage` → `/coverage`); `None` for services,
/// actions' internals and other non-topic DDS topics.
pub fn ros_topic_from_dds(dds: &str) -> Option<String> {
    dds.strip_prefix("rt/").map(|t| format!("/{t}"))
}

/// `(package, Type)` of `pkg/msg/Type`.
pub fn split_type_name(type_name: &str) -> Option<(String, String)> {
    let parts: Vec<&str> = type_name.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", ty] | [pkg, ty] => Some((pkg.to_string(), ty.to_string())),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use magscan_msgs::RosMessage;

    #[test]
    fn raw_bytes_pass_through_cdr_unchanged() {
        for sample in magscan_msgs::samples::all() {
            let raw = RawCdr::from_bag_bytes(&sample.cdr).unwrap();
            // What ros2-client would put on the wire after its own header...
            let wire = magscan_msgs::encode_cdr(&raw);
            assert_eq!(wire, sample.cdr, "{}", sample.type_name);
            // ...and what a subscription hands back.
            let back: RawCdr = magscan_msgs::decode_cdr(&wire, "raw").unwrap();
            assert_eq!(back.to_bag_bytes(), sample.cdr, "{}", sample.type_name);
        }
        let empty: RawCdr = magscan_msgs::decode_cdr(&magscan_msgs::CDR_LE_HEADER, "raw").unwrap();
        assert!(empty.0.is_empty());
        assert_eq!(magscan_msgs::Coverage::from_cdr(&RawCdr(magscan_msgs::samples::of_type("magscan_msgs/msg/Coverage").cdr[4..].to_vec()).to_bag_bytes()).unwrap().seen, 18088);
    }

    #[test]
    fn dds_names_map_to_ros_names() {
        assert_eq!(ros_type_from_dds("geometry_msgs::msg::dds_::Twist_").as_deref(), Some("geometry_msgs/msg/Twist"));
        assert_eq!(ros_type_from_dds("Twist"), None);
        assert_eq!(ros_topic_from_dds("rt/capsule/odom").as_deref(), Some("/capsule/odom"));
        assert_eq!(ros_topic_from_dds("rq/x/get_parametersRequest"), None);
        assert_eq!(split_type_name("nav_msgs/msg/Odometry"), Some(("nav_msgs".into(), "Odometry".into())));
    }
}
