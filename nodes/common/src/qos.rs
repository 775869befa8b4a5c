//! The QoS of every endpoint, exactly as docs/ARCHITECTURE.md's node-graph table says. ros2-client's defaults
//! (best-effort depth-1 subscriptions) are not ROS's, so every endpoint names its profile here.

use ros2_client::{
    qos::{Durability, History, Reliability, WhenFull},
    QosProfile,
};
use std::time::Duration;

/// How long a reliable `publish` may block on a full send window.
const RELIABLE_BLOCK: WhenFull = WhenFull::Wait(Duration::from_millis(100));

/// Reliable, volatile, keep-last `depth` (ROS's `rmw_qos_profile_default` is depth 10).
pub const fn reliable(depth: usize) -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::Reliable { when_full: RELIABLE_BLOCK })
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Best effort, volatile, keep-last `depth`.
pub const fn best_effort(depth: usize) -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

/// Reliable, transient local ("latched"), keep-last `depth`.
pub const fn latched(depth: usize) -> QosProfile {
    reliable(depth).durability(Durability::TransientLocal)
}

/// /clock: best effort, depth 1.
pub const CLOCK: QosProfile = best_effort(1);
/// /capsule/odom: reliable, 10.
pub const ODOM: QosProfile = reliable(10);
/// /capsule/camera/pose: reliable, 10.
pub const CAMERA_POSE: QosProfile = reliable(10);
/// /coverage: reliable, 10.
pub const COVERAGE: QosProfile = reliable(10);
/// /coverage/regions (per-region seen fractions, every step; the extended observation needs each
/// step's): reliable, 10, as /coverage.
pub const COVERAGE_REGIONS: QosProfile = reliable(10);
/// /coverage/map: best effort, low rate (depth 1).
pub const COVERAGE_MAP: QosProfile = best_effort(1);
/// /stomach/mesh: reliable, transient local.
pub const STOMACH_MESH: QosProfile = latched(1);
/// /magnet/cmd_vel: reliable, 10.
pub const CMD_VEL: QosProfile = reliable(10);
/// /magnet/pose: reliable, 10.
pub const MAGNET_POSE: QosProfile = reliable(10);
/// /tf: ROS defaults (reliable, volatile, 100 as tf2_ros's broadcaster uses).
pub const TF: QosProfile = reliable(100);
/// /tf_static: ROS defaults for static transforms (reliable, transient local, depth 1 as tf2_ros).
pub const TF_STATIC: QosProfile = latched(1);
/// /episode: reliable, transient local.
pub const EPISODE: QosProfile = latched(10);
/// /training/policy_weights: reliable, transient local, depth 1 (a late worker gets the newest policy).
pub const POLICY_WEIGHTS: QosProfile = latched(1);
/// /training/rollouts: reliable, volatile, keep-all. Keep-last would let a busy learner's reader drop
/// batches silently (its depth counts every worker's samples of the keyless topic together); keep-all
/// keeps each until the learner takes it, and the workers' own pacing bounds how many wait.
pub const ROLLOUTS: QosProfile = QosProfile::subscription_default()
    .reliability(Reliability::Reliable { when_full: RELIABLE_BLOCK })
    .durability(Durability::Volatile)
    .history(History::KeepAll);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_matches_design() {
        assert_eq!(CLOCK.reliability, Reliability::BestEffort);
        assert_eq!(CLOCK.history, History::KeepLast { depth: 1 });
        for q in [ODOM, CAMERA_POSE, COVERAGE, COVERAGE_REGIONS, CMD_VEL, MAGNET_POSE] {
            assert!(matches!(q.reliability, Reliability::Reliable { .. }));
            assert_eq!(q.durability, Durability::Volatile);
            assert_eq!(q.history, History::KeepLast { depth: 10 });
        }
        for q in [STOMACH_MESH, EPISODE, TF_STATIC, POLICY_WEIGHTS] {
            assert!(matches!(q.reliability, Reliability::Reliable { .. }));
            assert_eq!(q.durability, Durability::TransientLocal);
        }
        assert_eq!(COVERAGE_MAP.reliability, Reliability::BestEffort);
    }
}
