//! What the two processes agree on before the first period: the controller's greeting, how
//! each waits for the other, and how long before a silent peer counts as hung.

use std::time::Duration;

use iceoryx2::prelude::*;

use super::IpcError;
use crate::{ActuatorCommand, SensorFrame, PROTOCOL_VERSION};

/// How long the hybrid wait spins before it blocks.
pub(super) const SPIN_BUDGET: Duration = Duration::from_micros(50);

/// The controller's greeting: what it speaks and what it was configured for.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("RubsimHello")]
#[repr(C)]
pub struct Hello {
    /// The controller's [`PROTOCOL_VERSION`].
    pub protocol_version: u64,
    /// Its size of [`SensorFrame`] [bytes].
    pub sensor_frame_size: u64,
    /// Its size of [`ActuatorCommand`] [bytes].
    pub command_size: u64,
    /// Its controller period ΔtC [s].
    pub dt_controller: f64,
    /// The periods it will answer.
    pub periods: u64,
    /// How long after sending a command it keeps polling for the next frame before it may
    /// block on the event [ns]: `u64::MAX` never blocks (spin), 0 may block at once. A promise
    /// the plant relies on to leave out wake-ups (docs/protocol.md, "Waking the controller"),
    /// not compared with anything.
    pub polls_after_send_ns: u64,
}

impl Hello {
    /// The greeting of a controller of this build for a run of `periods` periods of `dt`,
    /// promising no polling ([`super::ControllerEndpoint::connect`] states its wait mode's).
    pub fn new(dt_controller: f64, periods: u64) -> Self {
        Self {
            protocol_version: PROTOCOL_VERSION as u64,
            sensor_frame_size: std::mem::size_of::<SensorFrame>() as u64,
            command_size: std::mem::size_of::<ActuatorCommand>() as u64,
            dt_controller,
            periods,
            polls_after_send_ns: 0,
        }
    }

    /// Checks a controller's greeting against what the plant expects.
    pub fn check(&self, expected: &Hello) -> Result<(), IpcError> {
        let bad = |what: &str, got: String, want: String| {
            Err(IpcError::Handshake(format!("the controller has {what} {got}, the plant {want}")))
        };
        if self.protocol_version != expected.protocol_version {
            return bad("protocol version", self.protocol_version.to_string(), expected.protocol_version.to_string());
        }
        if (self.sensor_frame_size, self.command_size) != (expected.sensor_frame_size, expected.command_size) {
            return bad(
                "message sizes",
                format!("{}/{}", self.sensor_frame_size, self.command_size),
                format!("{}/{}", expected.sensor_frame_size, expected.command_size),
            );
        }
        if self.dt_controller.to_bits() != expected.dt_controller.to_bits() || self.periods != expected.periods {
            return bad(
                "ΔtC/periods",
                format!("{}/{}", self.dt_controller, self.periods),
                format!("{}/{}", expected.dt_controller, expected.periods),
            );
        }
        Ok(())
    }
}

/// How a process waits for its peer's next message (`--wait spin|block|hybrid`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WaitMode {
    /// Busy-poll: lowest latency, a core each.
    Spin,
    /// Block on the event: frees the core, ~20 µs per wake-up.
    Block,
    /// Spin up to 50 µs, then block.
    Hybrid,
}

impl WaitMode {
    /// The command-line word: spin, block or hybrid.
    pub fn name(self) -> &'static str {
        match self {
            Self::Spin => "spin",
            Self::Block => "block",
            Self::Hybrid => "hybrid",
        }
    }

    /// How long a waiter in this mode polls before it may block [ns]: what a controller's
    /// [`Hello::polls_after_send_ns`] states. It takes its first look after it has sent.
    pub fn polls_after_send_ns(self) -> u64 {
        match self {
            Self::Spin => u64::MAX,
            Self::Block => 0,
            Self::Hybrid => SPIN_BUDGET.as_nanos() as u64,
        }
    }
}

/// The peer timeouts a process accepts [s]: from a hundredth of a second to an hour.
pub const PEER_TIMEOUT_RANGE_S: std::ops::RangeInclusive<f64> = 0.01..=3600.0;

/// `--peer-timeout SECONDS` as every process of the protocol reads it (a clap value parser).
pub fn parse_peer_timeout(text: &str) -> Result<Duration, String> {
    let seconds: f64 = text.trim().parse().map_err(|_| format!("`{text}` is not a number of seconds"))?;
    if !PEER_TIMEOUT_RANGE_S.contains(&seconds) {
        return Err(format!(
            "{seconds} s: must be between {} and {} s",
            PEER_TIMEOUT_RANGE_S.start(),
            PEER_TIMEOUT_RANGE_S.end()
        ));
    }
    Ok(Duration::from_secs_f64(seconds))
}

/// Bounds on waiting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeouts {
    /// A peer that sends nothing for this long has hung (default 5 s).
    pub peer: Duration,
    /// The peer must connect within this (default 10 s: the peer timeout and 5 s to start).
    pub connect: Duration,
}

impl Timeouts {
    /// The timeouts for a peer timeout: a peer that starts must connect within it and 5 s more.
    pub fn for_peer(peer: Duration) -> Self {
        Self { peer, connect: peer + Duration::from_secs(5) }
    }
}

impl Default for Timeouts {
    fn default() -> Self {
        Self::for_peer(Duration::from_secs(5))
    }
}
