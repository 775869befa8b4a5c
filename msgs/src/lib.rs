//! ROS 2 message types used by magscan, as plain serde structs with CDR (de)serialization.
//!
//! Every type implements [`RosMessage`]: its ROS type name (`geometry_msgs/msg/Twist`), its full
//! `.msg` definition as rosbag2 writes it into an MCAP schema (encoding `ros2msg`, the type's own
//! text followed by its dependencies, each after a line of 80 `=` and a `MSG: pkg/Type` line), and
//! CDR encoding with the 4-byte encapsulation header that DDS and rosbag2 put in front of the
//! payload. Field order and types follow the upstream `.msg` files exactly (CDR is positional);
//! the field names are the ROS names.
//!
//! The standard definitions live in `ros_definitions/<pkg>/msg/`, magscan's own in `msg/` (the
//! same files the ROS 2 interface package in this folder builds with `rosidl`); `build.rs` turns
//! them into the full definitions.
#![warn(missing_docs)]

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The generated full definitions, one `const` per type (`GEOMETRY_MSGS__TWIST`, ...).
pub mod definitions {
    include!(concat!(env!("OUT_DIR"), "/definitions.rs"));
}

/// Encapsulation header of a little-endian plain-CDR payload (`CDR_LE`, options 0), as ROS 2
/// publishers and rosbag2 write it.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// Encapsulation identifier of big-endian plain CDR (`CDR_BE`); accepted when decoding.
const CDR_BE_ID: [u8; 2] = [0x00, 0x00];
/// Encapsulation identifier of little-endian plain CDR (`CDR_LE`).
const CDR_LE_ID: [u8; 2] = [0x00, 0x01];

/// Why a CDR buffer could not be encoded or decoded.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// The buffer is shorter than the 4-byte encapsulation header.
    #[error("CDR buffer of {0} bytes is shorter than the 4-byte encapsulation header")]
    TooShort(usize),
    /// The encapsulation is not plain CDR (e.g. XCDR2 or parameter lists).
    #[error("unsupported CDR encapsulation {0:#04x} {1:#04x} (only CDR_LE and CDR_BE)")]
    Encapsulation(u8, u8),
    /// The payload does not match the type.
    #[error("CDR payload does not decode as {type_name}: {source}")]
    Payload {
        /// ROS type name that was expected.
        type_name: &'static str,
        /// The decoder's error.
        source: cdr_encoding::Error,
    },
}

/// A ROS 2 message type: its name, its definition and its CDR form.
pub trait RosMessage: Serialize + DeserializeOwned {
    /// ROS 2 type name, `pkg/msg/Type`.
    const TYPE_NAME: &'static str;
    /// Full `ros2msg` definition with dependencies, as rosbag2 writes it into MCAP schemas.
    const DEFINITION: &'static str;

    /// CDR with encapsulation header (what goes on the wire and into a bag).
    fn to_cdr(&self) -> Vec<u8> {
        encode_cdr(self)
    }

    /// Decode CDR with its encapsulation header (little or big endian).
    fn from_cdr(bytes: &[u8]) -> Result<Self, CdrError> {
        decode_cdr::<Self>(bytes, Self::TYPE_NAME)
    }
}

/// CDR payload of `value` (little endian) with the 4-byte `CDR_LE` encapsulation header in front.
pub fn encode_cdr<T: Serialize>(value: &T) -> Vec<u8> {
    let mut out = CDR_LE_HEADER.to_vec();
    // CDR alignment counts from the start of the payload (after the header); the serializer
    // counts its own bytes from zero, so writing after the header is correct. Serializing plain
    // message structs into memory cannot fail.
    cdr_encoding::to_writer::<T, byteorder::LittleEndian, _>(&mut out, value)
        .expect("CDR serialization of a message struct into memory cannot fail");
    out
}

/// Decode a CDR buffer that starts with its encapsulation header.
pub fn decode_cdr<T: DeserializeOwned>(bytes: &[u8], type_name: &'static str) -> Result<T, CdrError> {
    if bytes.len() < 4 {
        return Err(CdrError::TooShort(bytes.len()));
    }
    let payload = &bytes[4..];
    let result = match [bytes[0], bytes[1]] {
        CDR_LE_ID => cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(payload),
        CDR_BE_ID => cdr_encoding::from_bytes::<T, byteorder::BigEndian>(payload),
        _ => return Err(CdrError::Encapsulation(bytes[0], bytes[1])),
    };
    result.map(|(value, _consumed)| value).map_err(|source| CdrError::Payload { type_name, source })
}

/// Every type of this crate as (`pkg/msg/Type`, full definition).
pub const ALL_TYPES: &[(&str, &str)] = &[
    (builtin_interfaces::Time::TYPE_NAME, builtin_interfaces::Time::DEFINITION),
    (builtin_interfaces::Duration::TYPE_NAME, builtin_interfaces::Duration::DEFINITION),
    (std_msgs::Header::TYPE_NAME, std_msgs::Header::DEFINITION),
    (std_msgs::ColorRGBA::TYPE_NAME, std_msgs::ColorRGBA::DEFINITION),
    (geometry_msgs::Point::TYPE_NAME, geometry_msgs::Point::DEFINITION),
    (geometry_msgs::Quaternion::TYPE_NAME, geometry_msgs::Quaternion::DEFINITION),
    (geometry_msgs::Pose::TYPE_NAME, geometry_msgs::Pose::DEFINITION),
    (geometry_msgs::PoseStamped::TYPE_NAME, geometry_msgs::PoseStamped::DEFINITION),
    (geometry_msgs::Vector3::TYPE_NAME, geometry_msgs::Vector3::DEFINITION),
    (geometry_msgs::Twist::TYPE_NAME, geometry_msgs::Twist::DEFINITION),
    (geometry_msgs::TwistWithCovariance::TYPE_NAME, geometry_msgs::TwistWithCovariance::DEFINITION),
    (geometry_msgs::PoseWithCovariance::TYPE_NAME, geometry_msgs::PoseWithCovariance::DEFINITION),
    (geometry_msgs::Transform::TYPE_NAME, geometry_msgs::Transform::DEFINITION),
    (geometry_msgs::TransformStamped::TYPE_NAME, geometry_msgs::TransformStamped::DEFINITION),
    (nav_msgs::Odometry::TYPE_NAME, nav_msgs::Odometry::DEFINITION),
    (sensor_msgs::PointField::TYPE_NAME, sensor_msgs::PointField::DEFINITION),
    (sensor_msgs::PointCloud2::TYPE_NAME, sensor_msgs::PointCloud2::DEFINITION),
    (sensor_msgs::CompressedImage::TYPE_NAME, sensor_msgs::CompressedImage::DEFINITION),
    (visualization_msgs::UVCoordinate::TYPE_NAME, visualization_msgs::UVCoordinate::DEFINITION),
    (visualization_msgs::MeshFile::TYPE_NAME, visualization_msgs::MeshFile::DEFINITION),
    (visualization_msgs::Marker::TYPE_NAME, visualization_msgs::Marker::DEFINITION),
    (tf2_msgs::TFMessage::TYPE_NAME, tf2_msgs::TFMessage::DEFINITION),
    (rosgraph_msgs::Clock::TYPE_NAME, rosgraph_msgs::Clock::DEFINITION),
    (magscan::Coverage::TYPE_NAME, magscan::Coverage::DEFINITION),
    (magscan::Episode::TYPE_NAME, magscan::Episode::DEFINITION),
    (magscan::PolicyWeights::TYPE_NAME, magscan::PolicyWeights::DEFINITION),
    (magscan::RolloutBatch::TYPE_NAME, magscan::RolloutBatch::DEFINITION),
];

/// The full definition of a type named `pkg/msg/Type` (or `pkg/Type`), if this crate has it.
pub fn definition(type_name: &str) -> Option<&'static str> {
    let normalized = match type_name.split('/').collect::<Vec<_>>().as_slice() {
        [package, name] => format!("{package}/msg/{name}"),
        _ => type_name.to_string(),
    };
    ALL_TYPES.iter().find(|(name, _)| *name == normalized).map(|(_, definition)| *definition)
}

/// Implements [`RosMessage`] for a struct.
macro_rules! ros_message {
    ($type:ty, $name:literal, $definition:ident) => {
        impl $crate::RosMessage for $type {
            const TYPE_NAME: &'static str = $name;
            const DEFINITION: &'static str = $crate::definitions::$definition;
        }
    };
}

/// Serde for fixed-size arrays longer than 32 (serde's own impls stop there): CDR arrays have no
/// length prefix, which is serde's tuple form.
mod fixed_array {
    use serde::de::{Deserializer, Error, SeqAccess, Visitor};
    use serde::ser::{SerializeTuple, Serializer};
    use std::marker::PhantomData;

    pub fn serialize<S: Serializer, const N: usize>(value: &[f64; N], s: S) -> Result<S::Ok, S::Error> {
        let mut tuple = s.serialize_tuple(N)?;
        for element in value {
            tuple.serialize_element(element)?;
        }
        tuple.end()
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        struct ArrayVisitor<const N: usize>(PhantomData<[f64; N]>);
        impl<'de, const N: usize> Visitor<'de> for ArrayVisitor<N> {
            type Value = [f64; N];
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an array of {N} float64")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; N], A::Error> {
                let mut out = [0.0; N];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq.next_element()?.ok_or_else(|| A::Error::invalid_length(i, &self))?;
                }
                Ok(out)
            }
        }
        d.deserialize_tuple(N, ArrayVisitor::<N>(PhantomData))
    }
}

/// Serde for `uint8[]` as one block of bytes (same CDR as a sequence of u8, much faster).
mod byte_sequence {
    use serde::de::{Deserializer, SeqAccess, Visitor};
    use serde::Serializer;

    pub fn serialize<S: Serializer>(value: &[u8], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(value)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u8>, D::Error> {
        struct BytesVisitor;
        impl<'de> Visitor<'de> for BytesVisitor {
            type Value = Vec<u8>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a sequence of uint8")
            }
            fn visit_bytes<E>(self, v: &[u8]) -> Result<Vec<u8>, E> {
                Ok(v.to_vec())
            }
            fn visit_byte_buf<E>(self, v: Vec<u8>) -> Result<Vec<u8>, E> {
                Ok(v)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<u8>, A::Error> {
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0));
                while let Some(byte) = seq.next_element()? {
                    out.push(byte);
                }
                Ok(out)
            }
        }
        d.deserialize_byte_buf(BytesVisitor)
    }
}

/// `builtin_interfaces` (rcl_interfaces repository).
pub mod builtin_interfaces {
    use super::*;

    /// A point in time, seconds + nanoseconds.
    /// Upstream: <https://github.com/ros2/rcl_interfaces/blob/humble/builtin_interfaces/msg/Time.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
    pub struct Time {
        /// Seconds (s).
        pub sec: i32,
        /// Nanoseconds in [0, 1e9) (ns).
        pub nanosec: u32,
    }
    ros_message!(Time, "builtin_interfaces/msg/Time", BUILTIN_INTERFACES__TIME);

    impl Time {
        /// The time `nanos` nanoseconds after the epoch (negative allowed).
        pub fn from_nanos(nanos: i64) -> Time {
            Time { sec: nanos.div_euclid(1_000_000_000) as i32, nanosec: nanos.rem_euclid(1_000_000_000) as u32 }
        }
        /// Nanoseconds since the epoch.
        pub fn to_nanos(self) -> i64 {
            self.sec as i64 * 1_000_000_000 + self.nanosec as i64
        }
        /// The time `seconds` after the epoch, rounded to the nearest nanosecond.
        pub fn from_secs_f64(seconds: f64) -> Time {
            Time::from_nanos((seconds * 1e9).round() as i64)
        }
        /// Seconds since the epoch (s).
        pub fn to_secs_f64(self) -> f64 {
            self.sec as f64 + self.nanosec as f64 * 1e-9
        }
    }

    /// A span of time, seconds + nanoseconds.
    /// Upstream: <https://github.com/ros2/rcl_interfaces/blob/humble/builtin_interfaces/msg/Duration.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
    pub struct Duration {
        /// Seconds (s).
        pub sec: i32,
        /// Nanoseconds in [0, 1e9) (ns).
        pub nanosec: u32,
    }
    ros_message!(Duration, "builtin_interfaces/msg/Duration", BUILTIN_INTERFACES__DURATION);
}

/// `std_msgs`.
pub mod std_msgs {
    use super::*;

    /// Stamp and frame of stamped data.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/std_msgs/msg/Header.msg>
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct Header {
        /// Time of the data.
        pub stamp: builtin_interfaces::Time,
        /// Coordinate frame of the data.
        pub frame_id: String,
    }
    ros_message!(Header, "std_msgs/msg/Header", STD_MSGS__HEADER);

    impl Header {
        /// A header with this stamp and frame.
        pub fn new(stamp: builtin_interfaces::Time, frame_id: &str) -> Header {
            Header { stamp, frame_id: frame_id.to_string() }
        }
    }

    /// A colour, channels in [0, 1].
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/std_msgs/msg/ColorRGBA.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct ColorRGBA {
        /// Red.
        pub r: f32,
        /// Green.
        pub g: f32,
        /// Blue.
        pub b: f32,
        /// Alpha (opacity).
        pub a: f32,
    }
    ros_message!(ColorRGBA, "std_msgs/msg/ColorRGBA", STD_MSGS__COLORRGBA);
}

/// `geometry_msgs`.
pub mod geometry_msgs {
    use super::*;

    /// A position (m).
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/geometry_msgs/msg/Point.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Point {
        /// x (m).
        pub x: f64,
        /// y (m).
        pub y: f64,
        /// z (m).
        pub z: f64,
    }
    ros_message!(Point, "geometry_msgs/msg/Point", GEOMETRY_MSGS__POINT);

    /// An orientation as a unit quaternion; the default is the identity (w = 1, as in the `.msg`).
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/geometry_msgs/msg/Quaternion.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct Quaternion {
        /// x.
        pub x: f64,
        /// y.
        pub y: f64,
        /// z.
        pub z: f64,
        /// w (scalar part).
        pub w: f64,
    }
    ros_message!(Quaternion, "geometry_msgs/msg/Quaternion", GEOMETRY_MSGS__QUATERNION);

    impl Default for Quaternion {
        fn default() -> Quaternion {
            Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
        }
    }

    /// Position and orientation.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/geometry_msgs/msg/Pose.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Pose {
        /// Position (m).
        pub position: Point,
        /// Orientation.
        pub orientation: Quaternion,
    }
    ros_message!(Pose, "geometry_msgs/msg/Pose", GEOMETRY_MSGS__POSE);

    /// A pose with stamp and frame.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/geometry_msgs/msg/PoseStamped.msg>
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct PoseStamped {
        /// Stamp and frame.
        pub header: std_msgs::Header,
        /// The pose in `header.frame_id`.
        pub pose: Pose,
    }
    ros_message!(PoseStamped, "geometry_msgs/msg/PoseStamped", GEOMETRY_MSGS__POSESTAMPED);

    /// A free vector (units set by the field holding it).
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/geometry_msgs/msg/Vector3.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Vector3 {
        /// x.
        pub x: f64,
        /// y.
        pub y: f64,
        /// z.
        pub z: f64,
    }
    ros_message!(Vector3, "geometry_msgs/msg/Vector3", GEOMETRY_MSGS__VECTOR3);

    /// Linear (m/s) and angular (rad/s) velocity.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/geometry_msgs/msg/Twist.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Twist {
        /// Linear velocity (m/s).
        pub linear: Vector3,
        /// Angular velocity (rad/s).
        pub angular: Vector3,
    }
    ros_message!(Twist, "geometry_msgs/msg/Twist", GEOMETRY_MSGS__TWIST);

    /// A twist with its 6×6 row-major covariance.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/geometry_msgs/msg/TwistWithCovariance.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct TwistWithCovariance {
        /// The twist.
        pub twist: Twist,
        /// Row-major 6×6 covariance over (x, y, z, rot x, rot y, rot z).
        #[serde(with = "fixed_array")]
        pub covariance: [f64; 36],
    }
    ros_message!(TwistWithCovariance, "geometry_msgs/msg/TwistWithCovariance", GEOMETRY_MSGS__TWISTWITHCOVARIANCE);

    impl Default for TwistWithCovariance {
        fn default() -> Self {
            TwistWithCovariance { twist: Twist::default(), covariance: [0.0; 36] }
        }
    }

    /// A pose with its 6×6 row-major covariance.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/geometry_msgs/msg/PoseWithCovariance.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct PoseWithCovariance {
        /// The pose.
        pub pose: Pose,
        /// Row-major 6×6 covariance over (x, y, z, rot x, rot y, rot z).
        #[serde(with = "fixed_array")]
        pub covariance: [f64; 36],
    }
    ros_message!(PoseWithCovariance, "geometry_msgs/msg/PoseWithCovariance", GEOMETRY_MSGS__POSEWITHCOVARIANCE);

    impl Default for PoseWithCovariance {
        fn default() -> Self {
            PoseWithCovariance { pose: Pose::default(), covariance: [0.0; 36] }
        }
    }

    /// A rigid transform.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/geometry_msgs/msg/Transform.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Transform {
        /// Translation (m).
        pub translation: Vector3,
        /// Rotation.
        pub rotation: Quaternion,
    }
    ros_message!(Transform, "geometry_msgs/msg/Transform", GEOMETRY_MSGS__TRANSFORM);

    /// The transform from `header.frame_id` to `child_frame_id`.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/geometry_msgs/msg/TransformStamped.msg>
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct TransformStamped {
        /// Stamp and parent frame.
        pub header: std_msgs::Header,
        /// Child frame.
        pub child_frame_id: String,
        /// The transform.
        pub transform: Transform,
    }
    ros_message!(TransformStamped, "geometry_msgs/msg/TransformStamped", GEOMETRY_MSGS__TRANSFORMSTAMPED);
}

/// `nav_msgs`.
pub mod nav_msgs {
    use super::*;

    /// Pose in `header.frame_id`, twist in `child_frame_id`.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/nav_msgs/msg/Odometry.msg>
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct Odometry {
        /// Stamp and pose frame.
        pub header: std_msgs::Header,
        /// Twist frame.
        pub child_frame_id: String,
        /// Pose (m) with covariance.
        pub pose: geometry_msgs::PoseWithCovariance,
        /// Twist (m/s, rad/s) with covariance.
        pub twist: geometry_msgs::TwistWithCovariance,
    }
    ros_message!(Odometry, "nav_msgs/msg/Odometry", NAV_MSGS__ODOMETRY);
}

/// `sensor_msgs`.
pub mod sensor_msgs {
    use super::*;

    /// One field of a point in a [`PointCloud2`].
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/sensor_msgs/msg/PointField.msg>
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct PointField {
        /// Field name ("x", "rgb", ...).
        pub name: String,
        /// Byte offset in the point (bytes).
        pub offset: u32,
        /// One of the datatype constants.
        pub datatype: u8,
        /// Number of elements (count).
        pub count: u32,
    }
    ros_message!(PointField, "sensor_msgs/msg/PointField", SENSOR_MSGS__POINTFIELD);

    impl PointField {
        /// `int8`.
        pub const INT8: u8 = 1;
        /// `uint8`.
        pub const UINT8: u8 = 2;
        /// `int16`.
        pub const INT16: u8 = 3;
        /// `uint16`.
        pub const UINT16: u8 = 4;
        /// `int32`.
        pub const INT32: u8 = 5;
        /// `uint32`.
        pub const UINT32: u8 = 6;
        /// `float32`.
        pub const FLOAT32: u8 = 7;
        /// `float64`.
        pub const FLOAT64: u8 = 8;
    }

    /// A point cloud as a packed blob.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/sensor_msgs/msg/PointCloud2.msg>
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct PointCloud2 {
        /// Stamp and frame.
        pub header: std_msgs::Header,
        /// Rows (1 for unordered clouds).
        pub height: u32,
        /// Points per row.
        pub width: u32,
        /// Layout of one point.
        pub fields: Vec<PointField>,
        /// Byte order of `data`.
        pub is_bigendian: bool,
        /// Bytes per point.
        pub point_step: u32,
        /// Bytes per row.
        pub row_step: u32,
        /// The points.
        #[serde(with = "byte_sequence")]
        pub data: Vec<u8>,
        /// No invalid points.
        pub is_dense: bool,
    }
    ros_message!(PointCloud2, "sensor_msgs/msg/PointCloud2", SENSOR_MSGS__POINTCLOUD2);

    /// A compressed image (only as part of [`crate::visualization_msgs::Marker`] here).
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/sensor_msgs/msg/CompressedImage.msg>
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct CompressedImage {
        /// Stamp and frame.
        pub header: std_msgs::Header,
        /// Encoding ("png", "jpeg").
        pub format: String,
        /// The compressed bytes.
        #[serde(with = "byte_sequence")]
        pub data: Vec<u8>,
    }
    ros_message!(CompressedImage, "sensor_msgs/msg/CompressedImage", SENSOR_MSGS__COMPRESSEDIMAGE);
}

/// `visualization_msgs`.
pub mod visualization_msgs {
    use super::*;

    /// A texture coordinate.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/visualization_msgs/msg/UVCoordinate.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct UVCoordinate {
        /// u.
        pub u: f32,
        /// v.
        pub v: f32,
    }
    ros_message!(UVCoordinate, "visualization_msgs/msg/UVCoordinate", VISUALIZATION_MSGS__UVCOORDINATE);

    /// A mesh file embedded in a marker.
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/visualization_msgs/msg/MeshFile.msg>
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct MeshFile {
        /// File name.
        pub filename: String,
        /// File contents.
        #[serde(with = "byte_sequence")]
        pub data: Vec<u8>,
    }
    ros_message!(MeshFile, "visualization_msgs/msg/MeshFile", VISUALIZATION_MSGS__MESHFILE);

    /// A visualisation marker (magscan: the stomach mesh as a `TRIANGLE_LIST`).
    /// Upstream: <https://github.com/ros2/common_interfaces/blob/humble/visualization_msgs/msg/Marker.msg>
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct Marker {
        /// Stamp and frame.
        pub header: std_msgs::Header,
        /// Namespace.
        pub ns: String,
        /// Id within the namespace.
        pub id: i32,
        /// One of the shape constants.
        pub r#type: i32,
        /// ADD/MODIFY, DELETE or DELETEALL.
        pub action: i32,
        /// Pose of the marker.
        pub pose: geometry_msgs::Pose,
        /// Scale (m); 1 for meshes and triangle lists.
        pub scale: geometry_msgs::Vector3,
        /// Colour when `colors` is empty.
        pub color: std_msgs::ColorRGBA,
        /// How long the marker lasts; zero = forever.
        pub lifetime: builtin_interfaces::Duration,
        /// Re-transform with the frame every update.
        pub frame_locked: bool,
        /// Points (m): three per triangle for `TRIANGLE_LIST`.
        pub points: Vec<geometry_msgs::Point>,
        /// Per-point colours (optional).
        pub colors: Vec<std_msgs::ColorRGBA>,
        /// Texture URI.
        pub texture_resource: String,
        /// Embedded texture.
        pub texture: sensor_msgs::CompressedImage,
        /// Texture coordinates.
        pub uv_coordinates: Vec<UVCoordinate>,
        /// Text for `TEXT_VIEW_FACING`.
        pub text: String,
        /// Mesh URI for `MESH_RESOURCE`.
        pub mesh_resource: String,
        /// Embedded mesh.
        pub mesh_file: MeshFile,
        /// Use the mesh's own materials.
        pub mesh_use_embedded_materials: bool,
    }
    ros_message!(Marker, "visualization_msgs/msg/Marker", VISUALIZATION_MSGS__MARKER);

    impl Marker {
        /// Shape: arrow.
        pub const ARROW: i32 = 0;
        /// Shape: cube.
        pub const CUBE: i32 = 1;
        /// Shape: sphere.
        pub const SPHERE: i32 = 2;
        /// Shape: cylinder.
        pub const CYLINDER: i32 = 3;
        /// Shape: line strip.
        pub const LINE_STRIP: i32 = 4;
        /// Shape: line list.
        pub const LINE_LIST: i32 = 5;
        /// Shape: cube list.
        pub const CUBE_LIST: i32 = 6;
        /// Shape: sphere list.
        pub const SPHERE_LIST: i32 = 7;
        /// Shape: points.
        pub const POINTS: i32 = 8;
        /// Shape: text facing the viewer.
        pub const TEXT_VIEW_FACING: i32 = 9;
        /// Shape: mesh resource.
        pub const MESH_RESOURCE: i32 = 10;
        /// Shape: triangle list.
        pub const TRIANGLE_LIST: i32 = 11;
        /// Action: add.
        pub const ADD: i32 = 0;
        /// Action: modify (same as add).
        pub const MODIFY: i32 = 0;
        /// Action: delete.
        pub const DELETE: i32 = 2;
        /// Action: delete all.
        pub const DELETEALL: i32 = 3;
    }
}

/// `tf2_msgs` (geometry2 repository).
pub mod tf2_msgs {
    use super::*;

    /// A batch of transforms for /tf and /tf_static.
    /// Upstream: <https://github.com/ros2/geometry2/blob/humble/tf2_msgs/msg/TFMessage.msg>
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct TFMessage {
        /// The transforms.
        pub transforms: Vec<geometry_msgs::TransformStamped>,
    }
    ros_message!(TFMessage, "tf2_msgs/msg/TFMessage", TF2_MSGS__TFMESSAGE);
}

/// `rosgraph_msgs` (rcl_interfaces repository).
pub mod rosgraph_msgs {
    use super::*;

    /// Simulation time on /clock.
    /// Upstream: <https://github.com/ros2/rcl_interfaces/blob/humble/rosgraph_msgs/msg/Clock.msg>
    #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
    pub struct Clock {
        /// The current time.
        pub clock: builtin_interfaces::Time,
    }
    ros_message!(Clock, "rosgraph_msgs/msg/Clock", ROSGRAPH_MSGS__CLOCK);
}

/// magscan's own messages (the ROS 2 interface package in this folder: `msg/*.msg`).
pub mod magscan {
    use super::*;

    /// Camera coverage of the stomach wall after one control step. Definition: `msgs/msg/Coverage.msg`.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct Coverage {
        /// Stamp: simulation time at the end of the control step; frame: world.
        pub header: std_msgs::Header,
        /// seen / total, dimensionless in [0, 1] (coverage % = 100 · ratio).
        pub ratio: f64,
        /// Vertices seen so far this episode (count).
        pub seen: u32,
        /// Vertices of the mesh (count).
        pub total: u32,
        /// Increase of `ratio` during this control step (dimensionless fraction).
        pub step_gain: f64,
    }
    ros_message!(Coverage, "magscan_msgs/msg/Coverage", MAGSCAN_MSGS__COVERAGE);

    /// Start and end of an episode. Definition: `msgs/msg/Episode.msg`.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct Episode {
        /// Stamp: simulation time of publication.
        pub header: std_msgs::Header,
        /// Episode number since the simulator started (count).
        pub index: u32,
        /// Seed of the world reset.
        pub seed: u64,
        /// Simulation time the episode started.
        pub start: builtin_interfaces::Time,
        /// Simulation time it ended; zero while running.
        pub end: builtin_interfaces::Time,
        /// "" while running; "time_limit", "capsule_speed", "capsule_bounds", "magnet_bounds", "shutdown".
        pub reason: String,
    }
    ros_message!(Episode, "magscan_msgs/msg/Episode", MAGSCAN_MSGS__EPISODE);

    /// The learner's policy for its rollout workers. Definition: `msgs/msg/PolicyWeights.msg`.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct PolicyWeights {
        /// Updates made by the learner when it published this policy.
        pub version: u64,
        /// Environment steps consumed by then.
        pub step: u64,
        /// A magscan checkpoint (safetensors bytes).
        pub checkpoint: Vec<u8>,
    }
    ros_message!(PolicyWeights, "magscan_msgs/msg/PolicyWeights", MAGSCAN_MSGS__POLICYWEIGHTS);

    /// Experience from one rollout worker. Definition (with every array's layout):
    /// `msgs/msg/RolloutBatch.msg`.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    pub struct RolloutBatch {
        /// The worker's node name.
        pub worker: String,
        /// Version of the policy the actions came from.
        pub policy_version: u64,
        /// Global index of the first environment.
        pub first_env: u32,
        /// Environments in the batch.
        pub num_envs: u32,
        /// Time steps per environment.
        pub steps: u32,
        /// Observation length.
        pub obs_dim: u32,
        /// Action length.
        pub action_dim: u32,
        /// Finished episodes of each environment after the batch.
        pub episode_counts: Vec<u64>,
        /// Raw observation before each action.
        pub observations: Vec<f32>,
        /// Each action as sampled.
        pub actions: Vec<f32>,
        /// Unscaled reward of each step.
        pub rewards: Vec<f32>,
        /// The step ended its episode by a terminal condition.
        pub terminated: Vec<bool>,
        /// The step ended its episode by the time limit.
        pub truncated: Vec<bool>,
        /// Simulated time since reset, s.
        pub time_s: Vec<f64>,
        /// Coverage so far, percent.
        pub coverage_pct: Vec<f64>,
        /// PPO: log-probability of each action.
        pub log_probs: Vec<f32>,
        /// PPO: the critic's value of each observation.
        pub values: Vec<f32>,
        /// Steps that ended an episode.
        pub final_index: Vec<u32>,
        /// The last observation of each ended episode.
        pub final_observations: Vec<f32>,
        /// PPO: the critic's value of each last observation (truncated episodes; 0 otherwise).
        pub final_values: Vec<f32>,
        /// Observation of each environment after the last step.
        pub next_observations: Vec<f32>,
    }
    ros_message!(RolloutBatch, "magscan_msgs/msg/RolloutBatch", MAGSCAN_MSGS__ROLLOUTBATCH);
}

pub use magscan::{Coverage, Episode, PolicyWeights, RolloutBatch};

pub mod samples;
pub mod topics;
