//! Which networks a participant uses, from ROS 2's environment variables.
//!
//! ROS 2 (Iron and later) reads `ROS_AUTOMATIC_DISCOVERY_RANGE` (`SUBNET`, the default;
//! `LOCALHOST`; `OFF`; `SYSTEM_DEFAULT`) and the older `ROS_LOCALHOST_ONLY=1`, which still
//! forces localhost. RustDDS knows neither, so the runtime maps them onto its interface
//! filter. `WIA_DDS_INTERFACES` (comma-separated interface names, e.g. `lo,eth0`) restricts a
//! participant further to named interfaces. A value that cannot be read is an error rather
//! than the default, because the default is the widest exposure.

use std::net::{IpAddr, Ipv4Addr};

use rustdds::DomainParticipantBuilder;

/// The environment variable naming the interfaces DDS may use.
pub const INTERFACES_ENV: &str = "WIA_DDS_INTERFACES";

/// How far automatic discovery reaches (`ROS_AUTOMATIC_DISCOVERY_RANGE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Every interface (ROS's `SUBNET`, also `SYSTEM_DEFAULT` here: RustDDS's default).
    Subnet,
    /// Loopback only: peers on this host.
    Localhost,
    /// No automatic discovery at all, not even on this host.
    Off,
}

/// A bad network setting in the environment.
#[derive(Debug, thiserror::Error)]
pub enum NetworkError {
    #[error(
        "ROS_AUTOMATIC_DISCOVERY_RANGE='{0}' is not one of SUBNET, LOCALHOST, OFF, SYSTEM_DEFAULT"
    )]
    Range(String),
    #[error("ROS_LOCALHOST_ONLY='{0}' is not 0 or 1")]
    LocalhostOnly(String),
    #[error("{INTERFACES_ENV}: no IPv4 interface named '{name}' (this host has: {available})")]
    Interface { name: String, available: String },
}

/// The networks a participant may use.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NetworkSelection {
    /// How far discovery reaches.
    pub range: DiscoveryRange,
    /// Interface names the participant is limited to (`None`: all that the range allows).
    pub interfaces: Option<Vec<String>>,
}

impl NetworkSelection {
    /// Reads `ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_LOCALHOST_ONLY` and `WIA_DDS_INTERFACES`.
    pub fn from_env() -> Result<Self, NetworkError> {
        let var = |name: &str| std::env::var(name).ok().filter(|v| !v.trim().is_empty());
        Self::parse(
            var("ROS_AUTOMATIC_DISCOVERY_RANGE").as_deref(),
            var("ROS_LOCALHOST_ONLY").as_deref(),
            var(INTERFACES_ENV).as_deref(),
        )
    }

    /// The selection for these variable values (`None`: unset).
    pub fn parse(
        range: Option<&str>,
        localhost_only: Option<&str>,
        interfaces: Option<&str>,
    ) -> Result<Self, NetworkError> {
        let mut range = match range.map(|r| r.trim().to_ascii_uppercase()).as_deref() {
            None | Some("SUBNET") | Some("SYSTEM_DEFAULT") => DiscoveryRange::Subnet,
            Some("LOCALHOST") => DiscoveryRange::Localhost,
            Some("OFF") => DiscoveryRange::Off,
            Some(_) => return Err(NetworkError::Range(range.unwrap_or_default().into())),
        };
        match localhost_only.map(str::trim) {
            None | Some("0") => {}
            // As in ROS 2 Jazzy: the deprecated variable still narrows the range.
            Some("1") if range == DiscoveryRange::Subnet => range = DiscoveryRange::Localhost,
            Some("1") => {}
            Some(other) => return Err(NetworkError::LocalhostOnly(other.into())),
        }
        let interfaces = interfaces.map(|list| {
            list.split(',')
                .map(|n| n.trim().to_string())
                .filter(|n| !n.is_empty())
                .collect()
        });
        Ok(Self { range, interfaces })
    }

    /// The IPv4 addresses RustDDS may use, `None` for no filter, from this host's interfaces.
    pub fn addresses(&self) -> Result<Option<Vec<IpAddr>>, NetworkError> {
        let host = host_interfaces();
        let named = match &self.interfaces {
            None => None,
            Some(names) => Some(named_addresses(names, &host)?),
        };
        Ok(match self.range {
            DiscoveryRange::Off => Some(Vec::new()),
            DiscoveryRange::Localhost => Some(
                named
                    .unwrap_or_else(|| vec![IpAddr::V4(Ipv4Addr::LOCALHOST)])
                    .into_iter()
                    .filter(IpAddr::is_loopback)
                    .collect(),
            ),
            DiscoveryRange::Subnet => named,
        })
    }

    /// A participant builder for `domain` that uses only the selected networks.
    pub fn builder(&self, domain: u16) -> Result<DomainParticipantBuilder, NetworkError> {
        let mut builder = DomainParticipantBuilder::new(domain);
        if let Some(addrs) = self.addresses()? {
            builder = builder.with_only_networks(addrs);
        }
        // RustDDS also announces itself to fixed 127.0.0.1 ports; "off" means no discovery.
        Ok(builder.same_host_loopback(self.range != DiscoveryRange::Off))
    }
}

/// This host's interfaces: name and IPv4 addresses.
fn host_interfaces() -> Vec<(String, Vec<Ipv4Addr>)> {
    netdev::get_interfaces()
        .into_iter()
        .map(|i| {
            let addrs = i.ipv4.iter().map(|n| n.addr()).collect();
            (i.name, addrs)
        })
        .collect()
}

/// The IPv4 addresses of the interfaces `names`; an unknown name is an error listing the
/// interfaces there are.
fn named_addresses(
    names: &[String],
    host: &[(String, Vec<Ipv4Addr>)],
) -> Result<Vec<IpAddr>, NetworkError> {
    let mut out = Vec::new();
    for name in names {
        match host.iter().find(|(n, a)| n == name && !a.is_empty()) {
            Some((_, addrs)) => out.extend(addrs.iter().copied().map(IpAddr::V4)),
            None => {
                let available: Vec<&str> = host
                    .iter()
                    .filter(|(_, a)| !a.is_empty())
                    .map(|(n, _)| n.as_str())
                    .collect();
                return Err(NetworkError::Interface {
                    name: name.clone(),
                    available: available.join(", "),
                });
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ros_variables_map_to_a_range() {
        let range = |r, l| NetworkSelection::parse(r, l, None).unwrap().range;
        assert_eq!(range(None, None), DiscoveryRange::Subnet);
        assert_eq!(range(Some("SYSTEM_DEFAULT"), None), DiscoveryRange::Subnet);
        assert_eq!(range(Some("localhost"), None), DiscoveryRange::Localhost);
        assert_eq!(range(Some("OFF"), None), DiscoveryRange::Off);
        assert_eq!(range(None, Some("1")), DiscoveryRange::Localhost);
        assert_eq!(range(Some("SUBNET"), Some("1")), DiscoveryRange::Localhost);
        assert_eq!(range(Some("OFF"), Some("1")), DiscoveryRange::Off);
        assert_eq!(range(None, Some("0")), DiscoveryRange::Subnet);
    }

    #[test]
    fn unreadable_values_are_errors_naming_the_variable() {
        let e = NetworkSelection::parse(Some("LAN"), None, None).unwrap_err();
        assert!(
            e.to_string()
                .contains("ROS_AUTOMATIC_DISCOVERY_RANGE='LAN'"),
            "{e}"
        );
        let e = NetworkSelection::parse(None, Some("yes"), None).unwrap_err();
        assert!(e.to_string().contains("ROS_LOCALHOST_ONLY='yes'"), "{e}");
    }

    #[test]
    fn interfaces_resolve_to_their_addresses_and_unknown_names_are_refused() {
        let host = vec![
            ("lo".to_string(), vec![Ipv4Addr::LOCALHOST]),
            ("eth0".to_string(), vec![Ipv4Addr::new(10, 1, 2, 3)]),
        ];
        let got = named_addresses(&["eth0".into()], &host).unwrap();
        assert_eq!(got, vec![IpAddr::V4(Ipv4Addr::new(10, 1, 2, 3))]);
        let e = named_addresses(&["wlan0".into()], &host).unwrap_err();
        assert_eq!(
            e.to_string(),
            "WIA_DDS_INTERFACES: no IPv4 interface named 'wlan0' (this host has: lo, eth0)"
        );
    }

    #[test]
    fn localhost_and_off_never_select_a_network_interface() {
        let sel = NetworkSelection::parse(Some("LOCALHOST"), None, None).unwrap();
        assert_eq!(
            sel.addresses().unwrap(),
            Some(vec![IpAddr::V4(Ipv4Addr::LOCALHOST)])
        );
        let sel = NetworkSelection::parse(Some("OFF"), None, None).unwrap();
        assert_eq!(sel.addresses().unwrap(), Some(vec![]));
        let all = NetworkSelection::parse(None, None, None).unwrap();
        assert_eq!(all.addresses().unwrap(), None);
    }
}
