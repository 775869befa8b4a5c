//! ros2-client QoS profiles from the topic table's plain QoS (`magscan_msgs::topics`), so every
//! endpoint gets exactly the profile docs/ARCHITECTURE.md's tables say. ros2-client's defaults
//! (best-effort depth-1 subscriptions) are not ROS's, so every endpoint names its profile.

use magscan_msgs::topics::{self, Qos};
use ros2_client::{
    qos::{Durability, History, Reliability, WhenFull},
    QosProfile,
};
use std::time::Duration;

/// How long a reliable `publish` may block on a full send window.
const RELIABLE_BLOCK: WhenFull = WhenFull::Wait(Duration::from_millis(100));

/// The ros2-client profile of a table QoS (deadline, lifespan, liveliness: ROS's defaults).
pub const fn profile(qos: Qos) -> QosProfile {
    let reliability = match qos.reliability {
        topics::Reliability::Reliable => Reliability::Reliable { when_full: RELIABLE_BLOCK },
        topics::Reliability::BestEffort => Reliability::BestEffort,
    };
    let durability = match qos.durability {
        topics::Durability::Volatile => Durability::Volatile,
        topics::Durability::TransientLocal => Durability::TransientLocal,
    };
    let history = match qos.history {
        topics::History::KeepLast(depth) => History::KeepLast { depth: depth as usize },
        topics::History::KeepAll => History::KeepAll,
    };
    QosProfile::subscription_default().reliability(reliability).durability(durability).history(history)
}

/// Reliable, volatile, keep-last `depth`, for endpoints outside the table (a recorder's deep
/// reader, a test's burst).
pub const fn reliable(depth: usize) -> QosProfile {
    profile(Qos::reliable(0)).history(History::KeepLast { depth })
}

/// Best effort, volatile, keep-last `depth`.
pub const fn best_effort(depth: usize) -> QosProfile {
    profile(Qos::best_effort(0)).history(History::KeepLast { depth })
}

/// Reliable, transient local ("latched"), keep-last `depth`.
pub const fn latched(depth: usize) -> QosProfile {
    reliable(depth).durability(Durability::TransientLocal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use magscan_msgs::topics::{
        CAMERA_POSE, CLOCK, CMD_VEL, COVERAGE, COVERAGE_MAP, COVERAGE_REGIONS, EPISODE, INITIAL_POSE, MAGNET_POSE, ODOM,
        POLICY_WEIGHTS, ROLLOUTS, STOMACH_MESH, TF, TF_STATIC, ALL,
    };

    /// The profiles the table gives, spelled out in ros2-client's terms (the table before it moved
    /// to magscan_msgs, field by field).
    #[test]
    fn table_matches_design() {
        let q = |t: Qos| profile(t);
        let clock = q(CLOCK.qos());
        assert_eq!(clock.reliability, Reliability::BestEffort);
        assert_eq!(clock.history, History::KeepLast { depth: 1 });
        for t in [ODOM.qos(), CAMERA_POSE.qos(), COVERAGE.qos(), COVERAGE_REGIONS.qos(), CMD_VEL.qos(), MAGNET_POSE.qos()] {
            let p = q(t);
            assert!(matches!(p.reliability, Reliability::Reliable { .. }));
            assert_eq!(p.durability, Durability::Volatile);
            assert_eq!(p.history, History::KeepLast { depth: 10 });
        }
        for t in [STOMACH_MESH.qos(), EPISODE.qos(), INITIAL_POSE.qos(), TF_STATIC.qos(), POLICY_WEIGHTS.qos()] {
            let p = q(t);
            assert!(matches!(p.reliability, Reliability::Reliable { .. }));
            assert_eq!(p.durability, Durability::TransientLocal);
        }
        assert_eq!(q(COVERAGE_MAP.qos()).reliability, Reliability::BestEffort);

        // Exactly the profiles of the named constants this table replaced.
        let rollouts = QosProfile::subscription_default()
            .reliability(Reliability::Reliable { when_full: RELIABLE_BLOCK })
            .durability(Durability::Volatile)
            .history(History::KeepAll);
        let expected = [
            (CLOCK.info(), best_effort(1)),
            (ODOM.info(), reliable(10)),
            (CAMERA_POSE.info(), reliable(10)),
            (COVERAGE.info(), reliable(10)),
            (COVERAGE_MAP.info(), best_effort(1)),
            (COVERAGE_REGIONS.info(), reliable(10)),
            (STOMACH_MESH.info(), latched(1)),
            (CMD_VEL.info(), reliable(10)),
            (MAGNET_POSE.info(), reliable(10)),
            (INITIAL_POSE.info(), latched(10)),
            (TF.info(), reliable(100)),
            (TF_STATIC.info(), latched(1)),
            (EPISODE.info(), latched(10)),
            (POLICY_WEIGHTS.info(), latched(1)),
            (ROLLOUTS.info(), rollouts),
        ];
        assert_eq!(expected.len(), ALL.len());
        for (t, p) in expected {
            assert_eq!(profile(t.qos), p, "/{}", t.name);
        }
        let reliable_10 = QosProfile::subscription_default()
            .reliability(Reliability::Reliable { when_full: RELIABLE_BLOCK })
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: 10 });
        assert_eq!(reliable(10), reliable_10);
        assert_eq!(best_effort(3), reliable_10.reliability(Reliability::BestEffort).history(History::KeepLast { depth: 3 }));
    }
}
