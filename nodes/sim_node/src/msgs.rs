//! The sim's messages, built from the world's state (pure functions, so tests check them without DDS).

use magscan_msgs::builtin_interfaces::Time;
use magscan_msgs::geometry_msgs::{Pose, PoseWithCovariance, Transform, TransformStamped, Twist, TwistWithCovariance};
use magscan_msgs::{Coverage, Episode};
use magscan_msgs::nav_msgs::Odometry;
use magscan_msgs::sensor_msgs::{PointCloud2, PointField};
use magscan_msgs::std_msgs::ColorRGBA;
use magscan_msgs::tf2_msgs::TFMessage;
use magscan_msgs::visualization_msgs::Marker;
use magscan_ros::convert;
use sim_core::env::RegionCounts;
use sim_core::mesh::TriMesh;
use sim_core::physics::CapsuleState;
use sim_core::{UnitQuaternion, Vec3};

/// World frame id.
pub const WORLD_FRAME: &str = "world";
/// Capsule body frame id (Odometry child frame).
pub const CAPSULE_FRAME: &str = "capsule";
/// Camera optical frame id (+z = optical axis, REP-103 optical convention).
pub const CAMERA_FRAME: &str = "capsule_camera_optical";

/// `/capsule/odom` at step `k`: pose in `world`, twist in the `capsule` body frame (ROS convention:
/// Odometry's twist is expressed in `child_frame_id`).
pub fn odometry(k: u64, s: &CapsuleState) -> Odometry {
    Odometry {
        header: convert::header(k, WORLD_FRAME),
        child_frame_id: CAPSULE_FRAME.to_string(),
        pose: PoseWithCovariance {
            pose: Pose { position: convert::point(&s.position), orientation: convert::quaternion(&s.orientation) },
            covariance: [0.0; 36],
        },
        twist: TwistWithCovariance {
            // The environment's own body-frame velocity, so the policy node's observation is exact.
            twist: Twist {
                linear: convert::vector(&sim_core::env::body_velocity(s)),
                angular: convert::vector(&s.orientation.inverse_transform_vector(&s.angvel)),
            },
            covariance: [0.0; 36],
        },
    }
}

/// World-frame (linear, angular) velocity back from an Odometry's body-frame twist.
pub fn world_velocities(o: &Odometry) -> (Vec3, Vec3) {
    let q = convert::from_quaternion(&o.pose.pose.orientation);
    (q * convert::from_vector(&o.twist.twist.linear), q * convert::from_vector(&o.twist.twist.angular))
}

/// `/coverage` at step `k`.
pub fn coverage(k: u64, seen: usize, total: usize, gain_pct: f64) -> Coverage {
    Coverage {
        header: convert::header(k, WORLD_FRAME),
        ratio: if total == 0 { 0.0 } else { seen as f64 / total as f64 },
        seen: seen as u32,
        total: total as u32,
        step_gain: gain_pct / 100.0,
    }
}

/// `/tf` at step `k`: world → capsule.
pub fn tf(k: u64, s: &CapsuleState) -> TFMessage {
    TFMessage {
        transforms: vec![TransformStamped {
            header: convert::header(k, WORLD_FRAME),
            child_frame_id: CAPSULE_FRAME.to_string(),
            transform: Transform { translation: convert::vector(&s.position), rotation: convert::quaternion(&s.orientation) },
        }],
    }
}

/// `/tf_static`: capsule → camera optical frame (on the long axis at the dome apex; same orientation).
pub fn tf_static() -> TFMessage {
    TFMessage {
        transforms: vec![TransformStamped {
            header: convert::header(0, CAPSULE_FRAME),
            child_frame_id: CAMERA_FRAME.to_string(),
            transform: Transform {
                translation: convert::vector(&Vec3::new(0.0, 0.0, sim_core::camera::OPTICAL_CENTRE_OFFSET_M)),
                rotation: convert::quaternion(&UnitQuaternion::identity()),
            },
        }],
    }
}

/// `/episode`.
pub fn episode(k: u64, index: u32, seed: u64, start: Time, end: Time, reason: &str) -> Episode {
    Episode { header: convert::header(k, WORLD_FRAME), index, seed, start, end, reason: reason.to_string() }
}

/// `/stomach/mesh`: the mesh as a TRIANGLE_LIST (three points per triangle), pinkish.
pub fn mesh_marker(mesh: &TriMesh) -> Marker {
    let points = mesh
        .triangles
        .iter()
        .flat_map(|t| t.iter().map(|&i| convert::point(&mesh.vertices[i as usize])))
        .collect();
    Marker {
        header: convert::header(0, WORLD_FRAME),
        ns: "stomach".to_string(),
        id: 0,
        r#type: Marker::TRIANGLE_LIST,
        action: Marker::ADD,
        pose: Pose::default(),
        scale: convert::vector(&Vec3::new(1.0, 1.0, 1.0)),
        color: ColorRGBA { r: 0.9, g: 0.6, b: 0.6, a: 0.5 },
        points,
        ..Default::default()
    }
}

/// `/coverage/map`: every vertex as xyz (float32) + rgb (float32 holding packed 0x00RRGGBB, the
/// PCL/RViz convention); red = unseen, blue = seen.
pub fn coverage_map(k: u64, mesh: &TriMesh, seen: &[bool]) -> PointCloud2 {
    const RED: u32 = 0x00ff_0000;
    const BLUE: u32 = 0x0000_00ff;
    let field = |name: &str, offset: u32| PointField { name: name.to_string(), offset, datatype: PointField::FLOAT32, count: 1 };
    let mut data = Vec::with_capacity(mesh.vertices.len() * 16);
    for (v, s) in mesh.vertices.iter().zip(seen) {
        for c in [v.x as f32, v.y as f32, v.z as f32] {
            data.extend_from_slice(&c.to_le_bytes());
        }
        data.extend_from_slice(&(if *s { BLUE } else { RED }).to_le_bytes());
    }
    PointCloud2 {
        header: convert::header(k, WORLD_FRAME),
        height: 1,
        width: mesh.vertices.len() as u32,
        fields: vec![field("x", 0), field("y", 4), field("z", 8), field("rgb", 12)],
        is_bigendian: false,
        point_step: 16,
        row_step: 16 * mesh.vertices.len() as u32,
        data,
        is_dense: true,
    }
}

/// The mesh's coarse regions (the extended observation's map), their cells' centres, and the running count
/// of seen vertices per region (kept from each step's newly seen vertices, as the environment keeps it, so a
/// step does not recount 24,822 vertices).
#[derive(Clone, Debug)]
pub struct Regions {
    /// Region of each vertex (`sim_core::env::coarse_regions`).
    pub of_vertex: Vec<u8>,
    /// Centre of each region's cell, m.
    pub centres: Vec<[f64; 3]>,
    counts: RegionCounts,
}

impl Regions {
    /// The regions of `mesh`, nothing seen yet.
    pub fn of(mesh: &TriMesh) -> Regions {
        let of_vertex = sim_core::env::coarse_regions(mesh);
        let counts = RegionCounts::new(&of_vertex, &vec![false; of_vertex.len()]);
        Regions { of_vertex, centres: sim_core::env::coarse_cell_centres(mesh), counts }
    }

    /// Counts `seen` afresh (at an episode's start).
    pub fn recount(&mut self, seen: &[bool]) {
        self.counts = RegionCounts::new(&self.of_vertex, seen);
    }

    /// Adds the vertices a step has just seen (`Coverage::newly_seen`).
    pub fn add_seen(&mut self, newly_seen: &[u32]) {
        self.counts.add_seen(&self.of_vertex, newly_seen);
    }

    /// `/coverage/regions` at step `k`: the environment's `coarse_map` of what is seen.
    pub fn cloud(&self, k: u64) -> PointCloud2 {
        magscan_ros::regions::regions_cloud(k, WORLD_FRAME, &self.centres, &self.counts.fractions())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn region_centres_are_the_cells_of_the_environments_coarse_map() {
        let world = sim_core::world::World::new(&sim_core::world::WorldConfig::default()).unwrap();
        let mesh = world.mesh();
        let r = Regions::of(mesh);
        let (lo, hi) = mesh.bounds();
        for (v, &i) in mesh.vertices.iter().zip(&r.of_vertex) {
            let c = r.centres[i as usize];
            for a in 0..3 {
                let half = (hi[a] - lo[a]) / sim_core::env::COARSE_GRID[a] as f64 / 2.0;
                assert!((v[a] - c[a]).abs() <= half * (1.0 + 1e-9), "vertex {v:?} of region {i} is outside its cell around {c:?}");
            }
        }
        let seen: Vec<bool> = (0..mesh.vertices.len()).map(|i| i % 3 == 0).collect();
        let mut r = r;
        r.recount(&seen);
        let got = magscan_ros::regions::fractions_from_cloud(&r.cloud(4), sim_core::env::COARSE_MAP_CELLS).unwrap();
        assert_eq!(got, sim_core::env::coarse_map(&r.of_vertex, &seen));
    }

    #[test]
    fn a_step_s_newly_seen_vertices_update_the_cloud_as_a_full_recount_would() {
        let world = sim_core::world::World::new(&sim_core::world::WorldConfig::default()).unwrap();
        let mut r = Regions::of(world.mesh());
        let n = world.mesh().vertices.len();
        let mut seen: Vec<bool> = (0..n).map(|i| i % 5 == 0).collect();
        r.recount(&seen);
        let newly: Vec<u32> = (0..n as u32).filter(|i| i % 7 == 1 && !seen[*i as usize]).collect();
        newly.iter().for_each(|&v| seen[v as usize] = true);
        r.add_seen(&newly);
        let got = magscan_ros::regions::fractions_from_cloud(&r.cloud(9), sim_core::env::COARSE_MAP_CELLS).unwrap();
        assert_eq!(got, sim_core::env::coarse_map(&r.of_vertex, &seen));
    }

    #[test]
    fn odometry_twist_is_body_frame_and_converts_back() {
        let s = CapsuleState {
            position: Vec3::new(0.01, 0.02, 0.03),
            orientation: UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0),
            linvel: Vec3::new(0.001, -0.002, 0.0005),
            angvel: Vec3::new(0.1, 0.2, -0.3),
        };
        let o = odometry(7, &s);
        assert_eq!(o.header.frame_id, "world");
        assert_eq!(o.child_frame_id, "capsule");
        assert_eq!(convert::time_step(&o.header.stamp), 7);
        let (v, w) = world_velocities(&o);
        assert!((v - s.linvel).norm() < 1e-18 && (w - s.angvel).norm() < 1e-15);
    }

    #[test]
    fn coverage_map_colours_and_layout() {
        let mesh = TriMesh { vertices: vec![Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 0.0, 0.0)], triangles: vec![] };
        let pc = coverage_map(3, &mesh, &[true, false]);
        assert_eq!((pc.width, pc.point_step, pc.data.len()), (2, 16, 32));
        assert_eq!(f32::from_le_bytes(pc.data[4..8].try_into().unwrap()), 2.0);
        assert_eq!(u32::from_le_bytes(pc.data[12..16].try_into().unwrap()), 0xff);
        assert_eq!(u32::from_le_bytes(pc.data[28..32].try_into().unwrap()), 0xff0000);
        let c = coverage(3, 1, 4, 5.0);
        assert_eq!((c.ratio, c.step_gain), (0.25, 0.05));
    }
}
