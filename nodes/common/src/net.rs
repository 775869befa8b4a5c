//! Where DDS discovery may reach, from the environment, with ROS 2 (Jazzy) semantics, except that
//! magscan's default is localhost: a user opts in to the subnet with
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`. `ROS_LOCALHOST_ONLY=1` (deprecated in ROS) still forces
//! localhost. `ROS_DOMAIN_ID` selects the domain (0..=232, ROS's range for the default port mapping).

use std::net::{IpAddr, Ipv4Addr};

/// Discovery range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Only this host, over loopback (127.0.0.1).
    Localhost,
    /// Every interface (ROS's SUBNET).
    Subnet,
}

/// What a participant is built with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NetworkConfig {
    /// DDS domain id.
    pub domain_id: u16,
    /// Discovery range.
    pub range: DiscoveryRange,
}

/// Why the network could not be configured or the DDS participant created (one line).
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    /// `ROS_DOMAIN_ID` is not a usable domain.
    #[error("ROS_DOMAIN_ID=`{0}` is not an integer in 0..={MAX_DOMAIN_ID}")]
    DomainId(String),
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE` is not one we support.
    #[error("ROS_AUTOMATIC_DISCOVERY_RANGE=`{0}` is not supported (use LOCALHOST, the default, or SUBNET)")]
    DiscoveryRange(String),
    /// RustDDS could not create the participant.
    #[error("cannot create DDS participant on domain {domain_id}: {detail}")]
    Participant {
        /// The domain.
        domain_id: u16,
        /// RustDDS's error (debug form).
        detail: String,
    },
    /// ros2-client could not create its context.
    #[error("cannot create ROS context: {0}")]
    Context(String),
}

/// Largest domain id for which the default RTPS port mapping stays below 65535 (ROS 2 docs).
pub const MAX_DOMAIN_ID: u16 = 232;

impl NetworkConfig {
    /// Loopback only, on `domain_id` (tests).
    pub fn loopback(domain_id: u16) -> NetworkConfig {
        NetworkConfig { domain_id, range: DiscoveryRange::Localhost }
    }

    /// From the process environment.
    pub fn from_env() -> Result<NetworkConfig, NetError> {
        Self::from_lookup(|k| std::env::var(k).ok())
    }

    /// From any variable lookup (testable).
    pub fn from_lookup(get: impl Fn(&str) -> Option<String>) -> Result<NetworkConfig, NetError> {
        let domain_id = match get("ROS_DOMAIN_ID").filter(|s| !s.trim().is_empty()) {
            None => 0,
            Some(s) => match s.trim().parse::<u16>() {
                Ok(d) if d <= MAX_DOMAIN_ID => d,
                _ => return Err(NetError::DomainId(s)),
            },
        };
        let localhost_only = get("ROS_LOCALHOST_ONLY").is_some_and(|s| s.trim() == "1");
        let range = match get("ROS_AUTOMATIC_DISCOVERY_RANGE").map(|s| s.trim().to_ascii_uppercase()) {
            _ if localhost_only => DiscoveryRange::Localhost,
            None => DiscoveryRange::Localhost,
            Some(s) if s.is_empty() || s == "SYSTEM_DEFAULT" || s == "LOCALHOST" => DiscoveryRange::Localhost,
            Some(s) if s == "SUBNET" => DiscoveryRange::Subnet,
            Some(s) => {
                return Err(NetError::DiscoveryRange(s))
            }
        };
        Ok(NetworkConfig { domain_id, range })
    }

    /// The interface addresses to restrict RustDDS to (`None` = all).
    pub fn only_networks(&self) -> Option<Vec<IpAddr>> {
        match self.range {
            DiscoveryRange::Localhost => Some(vec![IpAddr::V4(Ipv4Addr::LOCALHOST)]),
            DiscoveryRange::Subnet => None,
        }
    }

    /// A ros2-client context on a RustDDS participant restricted as configured.
    pub fn context(&self) -> Result<ros2_client::Context, NetError> {
        let mut b = rustdds::DomainParticipantBuilder::new(self.domain_id);
        if let Some(nets) = self.only_networks() {
            b = b.with_only_networks(nets);
        }
        let dp = b.build().map_err(|e| NetError::Participant { domain_id: self.domain_id, detail: format!("{e:?}") })?;
        ros2_client::Context::from_domain_participant(dp).map_err(|e| NetError::Context(format!("{e:?}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn cfg(vars: &[(&str, &str)]) -> Result<NetworkConfig, NetError> {
        let m: HashMap<String, String> = vars.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect();
        NetworkConfig::from_lookup(|k| m.get(k).cloned())
    }

    #[test]
    fn default_is_localhost_domain_0() {
        let c = cfg(&[]).unwrap();
        assert_eq!(c, NetworkConfig { domain_id: 0, range: DiscoveryRange::Localhost });
        assert_eq!(c.only_networks(), Some(vec![IpAddr::V4(Ipv4Addr::LOCALHOST)]));
    }

    #[test]
    fn subnet_is_opt_in_and_localhost_only_wins() {
        assert_eq!(cfg(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")]).unwrap().range, DiscoveryRange::Subnet);
        assert_eq!(cfg(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")]).unwrap().only_networks(), None);
        assert_eq!(
            cfg(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET"), ("ROS_LOCALHOST_ONLY", "1")]).unwrap().range,
            DiscoveryRange::Localhost
        );
        assert_eq!(cfg(&[("ROS_LOCALHOST_ONLY", "0")]).unwrap().range, DiscoveryRange::Localhost);
        assert!(cfg(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")]).is_err());
    }

    #[test]
    fn domain_id_is_honoured_and_checked() {
        assert_eq!(cfg(&[("ROS_DOMAIN_ID", "42")]).unwrap().domain_id, 42);
        assert!(cfg(&[("ROS_DOMAIN_ID", "233")]).unwrap_err().to_string().contains("ROS_DOMAIN_ID"));
        assert!(cfg(&[("ROS_DOMAIN_ID", "x")]).is_err());
    }
}
