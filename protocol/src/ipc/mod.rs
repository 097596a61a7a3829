//! The iceoryx2 transport between the plant and a controller process (docs/protocol.md, feature
//! `ipc`). Per run, under a unique prefix: `PREFIX/sensor` (SensorFrame, plant → controller),
//! `PREFIX/command` (ActuatorCommand, controller → plant), `PREFIX/hello` (Hello, controller →
//! plant, once), and the events `PREFIX/sensor-event`, `PREFIX/command-event` that wake a blocked
//! peer.
//!
//! Waits come in bounded slices (100 ms). After each empty slice the waiter checks for SIGINT or
//! SIGTERM, asks iceoryx2 whether the peer's node is still alive (iceoryx2 does not tell a
//! blocked waiter that its peer died) and cleans a dead peer's resources, and gives up after the
//! peer timeout.

use iceoryx2::prelude::*;

use crate::{ActuatorCommand, SensorFrame};

mod endpoint;
mod error;
mod settings;

pub use endpoint::{ControllerEndpoint, Endpoint, PlantEndpoint, Waits, SUBSCRIBER_BUFFER};
use error::transport;
pub use error::IpcError;
pub use settings::{parse_peer_timeout, Hello, Timeouts, WaitMode, PEER_TIMEOUT_RANGE_S};

/// The service names of one run.
pub fn service_name(prefix: &str, what: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(&format!("{prefix}/{what}")).map_err(transport)
}

/// A controller process's whole life: connect, greet, answer every period with `law`, return.
/// In lock-step every frame comes; a real-time plant goes on without the controller, and a
/// frame the controller did not get in time is skipped: it answers the newest.
pub fn serve(
    prefix: &str,
    mode: WaitMode,
    timeouts: Timeouts,
    hello: &Hello,
    mut law: impl FnMut(&SensorFrame) -> ActuatorCommand,
) -> Result<(), IpcError> {
    let endpoint = ControllerEndpoint::connect(prefix, mode, timeouts, hello)?;
    let mut k = 0;
    while k < hello.periods {
        let frame = endpoint.receive_latest(k, |f| f.k)?;
        endpoint.send(law(&frame))?;
        k = frame.k + 1;
    }
    Ok(())
}

/// Removes what dead nodes left in shared memory; returns how many were cleaned.
pub fn cleanup_dead_nodes() -> Result<u64, IpcError> {
    set_log_level_from_env_or(LogLevel::Error);
    let node = NodeBuilder::new().create::<ipc::Service>().map_err(transport)?;
    Ok(node.try_cleanup_dead_nodes().cleanups)
}

/// The services that exist under `prefix` (empty once a run has ended and its resources are
/// gone: the check for shared-memory residue).
pub fn services_under(prefix: &str) -> Result<Vec<String>, IpcError> {
    set_log_level_from_env_or(LogLevel::Error);
    let mut names = Vec::new();
    let wanted = format!("{prefix}/");
    ipc::Service::list(Config::global_config(), |details| {
        let name = details.static_details.name().to_string();
        if name.starts_with(&wanted) {
            names.push(name);
        }
        CallbackProgression::Continue
    })
    .map_err(transport)?;
    names.sort();
    Ok(names)
}

/// Pins the calling process to one CPU core (docs/protocol.md: plant and controller on different
/// cores when there are two). Best effort: a core that does not exist is ignored
/// ([`crate::realtime::pin_to_cpu`] says why a pinning failed).
pub fn pin_to_cpu(cpu: usize) {
    let _ = crate::realtime::pin_to_cpu(cpu);
}
