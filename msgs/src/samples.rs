//! One sample value of every message type, with values chosen to exercise CDR alignment (odd
//! string lengths, empty and non-empty sequences, negative numbers, every byte of a covariance).
//! Used by the CDR conformance tests (compared with Python `rosbags`) and by the bag tests,
//! which write every sample into a bag and read it back with external readers.

use crate::builtin_interfaces::{Duration, Time};
use crate::geometry_msgs::*;
use crate::magscan::{Coverage, Episode, PolicyWeights, RolloutBatch};
use crate::nav_msgs::Odometry;
use crate::rosgraph_msgs::Clock;
use crate::sensor_msgs::{CompressedImage, PointCloud2, PointField};
use crate::std_msgs::{ColorRGBA, Header};
use crate::tf2_msgs::TFMessage;
use crate::visualization_msgs::{Marker, MeshFile, UVCoordinate};
use crate::RosMessage;

/// One sample: the type name, the value as JSON (serde field names = ROS field names) and its CDR.
#[derive(Debug, Clone)]
pub struct Sample {
    /// `pkg/msg/Type`.
    pub type_name: &'static str,
    /// Full definition of the type.
    pub definition: &'static str,
    /// The value as JSON.
    pub json: serde_json::Value,
    /// CDR bytes with the encapsulation header.
    pub cdr: Vec<u8>,
}

fn sample<M: RosMessage>(value: &M) -> Sample {
    Sample {
        type_name: M::TYPE_NAME,
        definition: M::DEFINITION,
        json: serde_json::to_value(value).expect("message structs serialize to JSON"),
        cdr: value.to_cdr(),
    }
}

fn covariance(offset: f64) -> [f64; 36] {
    std::array::from_fn(|i| offset + i as f64 * 0.125 - 2.0)
}

/// A header with an odd-length frame so the next field needs padding.
pub fn header() -> Header {
    Header::new(Time { sec: 1_700_000_123, nanosec: 456_789_012 }, "world")
}

/// A pose that is not the identity.
pub fn pose() -> Pose {
    Pose {
        position: Point { x: 0.0125, y: -0.034, z: 0.1 },
        orientation: Quaternion { x: 0.1, y: -0.2, z: 0.3, w: 0.9273618495495703 },
    }
}

/// A twist with every component set.
pub fn twist() -> Twist {
    Twist { linear: Vector3 { x: 0.01, y: -0.02, z: 0.0 }, angular: Vector3 { x: -1.5, y: 2.25, z: 1e-9 } }
}

/// A transform stamped from `world` to `capsule`.
pub fn transform_stamped() -> TransformStamped {
    TransformStamped {
        header: header(),
        child_frame_id: "capsule".into(),
        transform: Transform {
            translation: Vector3 { x: 0.5, y: -0.25, z: 0.125 },
            rotation: Quaternion { x: 0.0, y: 0.0, z: 0.7071067811865476, w: 0.7071067811865476 },
        },
    }
}

/// The sample of one type, by its `pkg/msg/Type` name (tests pick fixtures by name, not by position in
/// [`all`]). Panics when there is none: a missing fixture is a bug in the test.
pub fn of_type(type_name: &str) -> Sample {
    all().into_iter().find(|s| s.type_name == type_name).unwrap_or_else(|| panic!("no sample of type {type_name}"))
}

/// Samples of all types, in the order of [`crate::ALL_TYPES`].
pub fn all() -> Vec<Sample> {
    let point_fields = vec![
        PointField { name: "x".into(), offset: 0, datatype: PointField::FLOAT32, count: 1 },
        PointField { name: "y".into(), offset: 4, datatype: PointField::FLOAT32, count: 1 },
        PointField { name: "z".into(), offset: 8, datatype: PointField::FLOAT32, count: 1 },
        PointField { name: "rgb".into(), offset: 12, datatype: PointField::FLOAT32, count: 1 },
    ];
    let cloud_data: Vec<u8> = (0..2 * 16).map(|i| (i * 37 % 256) as u8).collect();
    let image = CompressedImage { header: Header::new(Time { sec: 3, nanosec: 4 }, "cam"), format: "png".into(), data: vec![137, 80, 78, 71, 13] };
    vec![
        sample(&Time { sec: -2, nanosec: 300_000_000 }),
        sample(&Duration { sec: 150, nanosec: 370_000_001 }),
        sample(&header()),
        sample(&ColorRGBA { r: 1.0, g: 0.5, b: 0.25, a: 0.1 }),
        sample(&pose().position),
        sample(&pose().orientation),
        sample(&pose()),
        sample(&PoseStamped { header: header(), pose: pose() }),
        sample(&twist().angular),
        sample(&twist()),
        sample(&TwistWithCovariance { twist: twist(), covariance: covariance(1.0) }),
        sample(&PoseWithCovariance { pose: pose(), covariance: covariance(-3.0) }),
        sample(&transform_stamped().transform),
        sample(&transform_stamped()),
        sample(&Odometry {
            header: header(),
            child_frame_id: "capsule".into(),
            pose: PoseWithCovariance { pose: pose(), covariance: covariance(0.5) },
            twist: TwistWithCovariance { twist: twist(), covariance: covariance(7.0) },
        }),
        sample(&point_fields[3]),
        sample(&PointCloud2 {
            header: Header::new(Time { sec: 12, nanosec: 5 }, "world"),
            height: 1,
            width: 2,
            fields: point_fields.clone(),
            is_bigendian: false,
            point_step: 16,
            row_step: 32,
            data: cloud_data,
            is_dense: true,
        }),
        sample(&image),
        sample(&UVCoordinate { u: 0.25, v: 0.75 }),
        sample(&MeshFile { filename: "stomach.obj".into(), data: vec![1, 2, 3] }),
        sample(&Marker {
            header: header(),
            ns: "stomach".into(),
            id: 7,
            r#type: Marker::TRIANGLE_LIST,
            action: Marker::ADD,
            pose: pose(),
            scale: Vector3 { x: 1.0, y: 1.0, z: 1.0 },
            color: ColorRGBA { r: 0.8, g: 0.3, b: 0.3, a: 1.0 },
            lifetime: Duration { sec: 0, nanosec: 0 },
            frame_locked: true,
            points: vec![Point { x: 0.0, y: 0.0, z: 0.0 }, Point { x: 0.01, y: 0.0, z: 0.0 }, Point { x: 0.0, y: 0.01, z: -0.005 }],
            colors: vec![ColorRGBA { r: 1.0, g: 0.0, b: 0.0, a: 1.0 }],
            texture_resource: String::new(),
            texture: image.clone(),
            uv_coordinates: vec![UVCoordinate { u: 0.5, v: 0.125 }],
            text: "J".into(),
            mesh_resource: "package://magscan/stomach.obj".into(),
            mesh_file: MeshFile { filename: "m".into(), data: vec![] },
            mesh_use_embedded_materials: false,
        }),
        sample(&TFMessage { transforms: vec![transform_stamped(), TransformStamped { child_frame_id: "epm".into(), ..transform_stamped() }] }),
        sample(&Clock { clock: Time { sec: 60, nanosec: 20_000_000 } }),
        sample(&Coverage { header: header(), ratio: 0.7287, seen: 18088, total: 24822, step_gain: 0.00012 }),
        sample(&Episode {
            header: header(),
            index: 3,
            seed: 18_446_744_073_709_551_557,
            start: Time { sec: 0, nanosec: 0 },
            end: Time { sec: 150, nanosec: 0 },
            reason: "time_limit".into(),
        }),
        sample(&PolicyWeights { version: 7, step: 28_672, checkpoint: vec![0x4d, 0x53, 0x01] }),
        sample(&RolloutBatch {
            worker: "rollout_1".into(),
            policy_version: 7,
            first_env: 2,
            num_envs: 2,
            steps: 1,
            obs_dim: 1,
            action_dim: 1,
            episode_counts: vec![3, 4],
            observations: vec![0.5, -0.25],
            actions: vec![1.5, -0.75],
            rewards: vec![-0.125, 0.0],
            terminated: vec![false, true],
            truncated: vec![true, false],
            time_s: vec![150.0, 12.5],
            coverage_pct: vec![97.25, 40.0],
            log_probs: vec![-1.0, -2.0],
            values: vec![0.25, 0.5],
            final_index: vec![0, 1],
            final_observations: vec![0.75, 1.0],
            final_values: vec![0.375, 0.0],
            next_observations: vec![0.0, 0.125],
        }),
    ]
}
