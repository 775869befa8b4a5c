//! CDR conformance and definition format of every message type.
//!
//! `rosbags_cdr.json` holds the CDR that Python `rosbags` produces for the same sample values
//! (written, and checked to be current, by tests/python/test_msgs_cdr.py).

use magscan_msgs::samples;
use magscan_msgs::*;

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn cdr_equals_rosbags_reference_for_every_type() {
    let reference: std::collections::BTreeMap<String, String> =
        serde_json::from_str(include_str!("rosbags_cdr.json")).unwrap();
    let samples = samples::all();
    assert_eq!(samples.len(), ALL_TYPES.len());
    assert_eq!(reference.len(), ALL_TYPES.len());
    for sample in samples {
        assert_eq!(hex(&sample.cdr), reference[sample.type_name], "{}", sample.type_name);
    }
}

#[test]
fn every_type_round_trips_through_cdr() {
    use geometry_msgs::*;
    fn round_trip<M: RosMessage + PartialEq + std::fmt::Debug>(m: M) {
        assert_eq!(M::from_cdr(&m.to_cdr()).unwrap(), m);
    }
    round_trip(samples::header());
    round_trip(samples::pose());
    round_trip(samples::twist());
    round_trip(samples::transform_stamped());
    round_trip(PoseWithCovariance { pose: samples::pose(), covariance: std::array::from_fn(|i| i as f64) });
    round_trip(Coverage { header: samples::header(), ratio: 0.5, seen: 1, total: 2, step_gain: 0.25 });
    round_trip(sensor_msgs::PointCloud2 { data: vec![1, 2, 3], ..Default::default() });
    round_trip(visualization_msgs::Marker { points: vec![Point::default(); 3], text: "abc".into(), ..Default::default() });
}

#[test]
fn big_endian_payloads_decode() {
    let time = builtin_interfaces::Time { sec: -2, nanosec: 7 };
    let mut be = vec![0x00, 0x00, 0x00, 0x00];
    be.extend_from_slice(&(-2i32).to_be_bytes());
    be.extend_from_slice(&7u32.to_be_bytes());
    assert_eq!(builtin_interfaces::Time::from_cdr(&be).unwrap(), time);
}

#[test]
fn bad_buffers_are_errors_not_panics() {
    assert!(matches!(nav_msgs::Odometry::from_cdr(&[0, 1]), Err(CdrError::TooShort(2))));
    assert!(matches!(nav_msgs::Odometry::from_cdr(&[0, 7, 0, 0, 1]), Err(CdrError::Encapsulation(0, 7))));
    let truncated = &samples::of_type("nav_msgs/msg/Odometry").cdr[..40];
    let err = nav_msgs::Odometry::from_cdr(truncated).unwrap_err();
    assert!(err.to_string().contains("nav_msgs/msg/Odometry"), "{err}");
}

#[test]
fn definitions_follow_rosbag2_layout() {
    let delimiter = format!("\n{}\nMSG: ", "=".repeat(80));
    // Odometry's dependencies, depth first in sorted order, each once.
    let sections: Vec<&str> = nav_msgs::Odometry::DEFINITION
        .split(&delimiter)
        .skip(1)
        .map(|s| s.lines().next().unwrap())
        .collect();
    assert_eq!(
        sections,
        [
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
            "std_msgs/Header",
            "builtin_interfaces/Time",
        ]
    );
    assert!(nav_msgs::Odometry::DEFINITION.starts_with(include_str!("../ros_definitions/nav_msgs/msg/Odometry.msg")));
    assert_eq!(builtin_interfaces::Time::DEFINITION, include_str!("../ros_definitions/builtin_interfaces/msg/Time.msg"));
    assert!(Coverage::DEFINITION.starts_with(include_str!("../msg/Coverage.msg")));
    // Every type's own definition is the text of its .msg file (no delimiter before it).
    for (name, definition) in ALL_TYPES {
        assert!(!definition.starts_with("====="), "{name}");
        assert!(definition.ends_with('\n'), "{name}");
    }
}

#[test]
fn definition_lookup_accepts_both_name_forms() {
    assert_eq!(definition("geometry_msgs/msg/Twist"), Some(geometry_msgs::Twist::DEFINITION));
    assert_eq!(definition("geometry_msgs/Twist"), Some(geometry_msgs::Twist::DEFINITION));
    assert_eq!(definition("geometry_msgs/msg/Wrench"), None);
}

#[test]
fn time_conversions_are_exact() {
    use builtin_interfaces::Time;
    assert_eq!(Time::from_nanos(-1_700_000_000), Time { sec: -2, nanosec: 300_000_000 });
    assert_eq!(Time::from_secs_f64(60.02).to_nanos(), 60_020_000_000);
    assert_eq!(Time { sec: 150, nanosec: 370_000_000 }.to_secs_f64(), 150.37);
}
