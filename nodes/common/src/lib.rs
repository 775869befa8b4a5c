//! Shared DDS wiring for the magscan nodes: `--ros-args` parsing, one config struct per node mapped
//! to ROS parameters, loopback-only participants by default, endpoints from the topic table
//! (`RosNode::publisher_on`, its QoS as ros2-client profiles in [`qos`]), and the injected clocks.
#![warn(missing_docs)]

pub mod args;
pub mod clock;
pub mod convert;
pub mod hop_trace;
pub mod net;
pub mod node;
pub mod live_params;
pub mod params;
pub mod qos;
pub mod regions;
pub mod stamp;
pub mod test_domains;

pub use args::RosArgs;
pub use clock::{Clock, ClockMode, ScaledWallClock, SetClock};
pub use net::{DiscoveryRange, NetworkConfig};
pub use node::{drain, type_name_of, Inbox, NodeError, RosNode, Stopped, TypeName, Waiter};

/// Why a node could not start (one line).
#[derive(Debug, thiserror::Error)]
pub enum StartupError {
    /// The network environment variables are invalid.
    #[error(transparent)]
    Net(#[from] net::NetError),
    /// The command line does not parse.
    #[error(transparent)]
    Args(#[from] args::ArgsError),
    /// A `--params-file` could not be used.
    #[error(transparent)]
    ParamsFile(#[from] args::ParamsFileError),
    /// A parameter is unknown or has the wrong type.
    #[error(transparent)]
    Params(#[from] params::ParamsError),
}

/// Everything a node's `main` needs before it builds its node: the parsed ROS arguments, the node
/// name and namespace, and its config with defaults overridden by `-p` / `--params-file`.
pub struct Startup<C> {
    /// Parsed arguments.
    pub args: RosArgs,
    /// The node's config.
    pub config: C,
    /// Network (domain, discovery range) from the environment.
    pub net: NetworkConfig,
}

/// Parses `argv` (without the program name) for node `default_name` with config `defaults`.
/// Every error is one line naming the problem.
pub fn startup<C>(default_name: &str, argv: Vec<String>, defaults: C) -> Result<Startup<C>, StartupError>
where
    C: serde::Serialize + serde::de::DeserializeOwned,
{
    startup_with(default_name, argv, defaults, NetworkConfig::from_env()?)
}

/// Like [`startup`] with an explicit network (tests run several node graphs in one process, one
/// domain each).
pub fn startup_with<C>(default_name: &str, argv: Vec<String>, defaults: C, net: NetworkConfig) -> Result<Startup<C>, StartupError>
where
    C: serde::Serialize + serde::de::DeserializeOwned,
{
    let args = RosArgs::parse(argv)?;
    let name = args.node_name.clone().unwrap_or_else(|| default_name.to_string());
    let ns = args.namespace.clone().unwrap_or_else(|| "/".to_string());
    let overrides = args.collect_params(&name, &ns)?;
    let config = params::apply_params(&name, &defaults, &overrides)?;
    Ok(Startup { args, config, net })
}

/// Runs `body`; on error prints `program: error: MESSAGE` (one line) and exits 1. The message is the
/// error's alternate form (`{:#}`), so an `anyhow::Error` prints its whole context chain.
pub fn exit_on_error<E: std::fmt::Display>(program: &str, result: Result<(), E>) {
    if let Err(e) = result {
        eprintln!("{program}: error: {}", format!("{e:#}").replace('\n', " "));
        std::process::exit(1);
    }
}

/// A stop flag set by Ctrl-C / SIGTERM (installed once per process; later calls share it).
pub fn stop_on_signal() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    use std::sync::{atomic::AtomicBool, Arc, OnceLock};
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        if let Err(e) = ctrlc::set_handler(move || f.store(true, std::sync::atomic::Ordering::SeqCst)) {
            log::warn!("no signal handler: {e}");
        }
        flag
    })
    .clone()
}
