//! Conversions between nalgebra (f64, SI) and the ROS messages. Everything stays f64 (CDR float64)
//! so values cross DDS exactly.

use magscan_msgs::builtin_interfaces::Time;
use magscan_msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion, Vector3};
use magscan_msgs::std_msgs::Header;
use nalgebra::{UnitQuaternion, Vector3 as V3};

use crate::stamp;

/// The stamp of control step `k`.
pub fn step_time(k: u64) -> Time {
    let (sec, nanosec) = stamp::step_stamp(k);
    Time { sec, nanosec }
}

/// The control step of a stamp.
pub fn time_step(t: &Time) -> u64 {
    stamp::stamp_to_step(t.sec, t.nanosec)
}

/// A header at control step `k` in `frame`.
pub fn header(k: u64, frame: &str) -> Header {
    Header { stamp: step_time(k), frame_id: frame.to_string() }
}

/// nalgebra → Point.
pub fn point(v: &V3<f64>) -> Point {
    Point { x: v.x, y: v.y, z: v.z }
}

/// Point → nalgebra.
pub fn from_point(p: &Point) -> V3<f64> {
    V3::new(p.x, p.y, p.z)
}

/// nalgebra → Vector3.
pub fn vector(v: &V3<f64>) -> Vector3 {
    Vector3 { x: v.x, y: v.y, z: v.z }
}

/// Vector3 → nalgebra.
pub fn from_vector(v: &Vector3) -> V3<f64> {
    V3::new(v.x, v.y, v.z)
}

/// Unit quaternion → message (x, y, z, w).
pub fn quaternion(q: &UnitQuaternion<f64>) -> Quaternion {
    let q = q.quaternion();
    Quaternion { x: q.i, y: q.j, z: q.k, w: q.w }
}

/// Message → unit quaternion, exactly (no renormalisation, so values round-trip bit for bit).
pub fn from_quaternion(q: &Quaternion) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
}

/// A stamped pose at control step `k`.
pub fn pose_stamped(k: u64, frame: &str, position: &V3<f64>, orientation: &UnitQuaternion<f64>) -> PoseStamped {
    PoseStamped { header: header(k, frame), pose: Pose { position: point(position), orientation: quaternion(orientation) } }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_exactly() {
        let q = UnitQuaternion::from_euler_angles(0.1, -0.7, 2.3);
        let p = V3::new(0.1 + 0.2, -1e-17, 3.0f64.sqrt());
        let m = pose_stamped(1234, "world", &p, &q);
        assert_eq!(from_point(&m.pose.position), p);
        assert_eq!(from_quaternion(&m.pose.orientation), q);
        assert_eq!(time_step(&m.header.stamp), 1234);
    }
}
