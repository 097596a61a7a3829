//! Why the transport stopped: the peer gone, hung or out of step, a signal, or iceoryx2 itself.

/// Why the transport stopped.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// iceoryx2 reports the peer's node dead (or unknown) while waiting for it; its resources are cleaned.
    #[error("the {peer} process died (while waiting for period k = {k})")]
    PeerDied {
        /// The peer's role: `plant` or `controller`.
        peer: &'static str,
        /// The period k whose message was awaited (0 during the handshake).
        k: u64,
    },
    /// The peer is alive but sent nothing within the peer timeout.
    #[error("the {peer} process sent nothing for {waited_s:.1} s (while waiting for period k = {k}): it hangs")]
    PeerHung {
        /// The peer's role: `plant` or `controller`.
        peer: &'static str,
        /// The period k whose message was awaited.
        k: u64,
        /// Wall time waited for that message [s].
        waited_s: f64,
    },
    /// No peer connected its ports within the connect timeout.
    #[error("no {peer} process connected within {waited_s:.1} s")]
    NoPeer {
        /// The role of the peer that never came: `plant` or `controller`.
        peer: &'static str,
        /// Wall time waited [s].
        waited_s: f64,
    },
    /// SIGINT or SIGTERM arrived while connecting or waiting.
    #[error("stopped by a signal")]
    Terminated,
    /// The peer's message is for another period than the one awaited: in lock-step every message
    /// answers exactly the period it echoes, so a stale or early one is a protocol violation.
    #[error("protocol violation: a message for period k = {got} while waiting for k = {expected}")]
    OutOfOrder {
        /// The period k of the message received.
        got: u64,
        /// The period k awaited.
        expected: u64,
    },
    /// The controller's [`super::Hello`] does not match the plant's, or did not come within the peer timeout.
    #[error("handshake: {0}")]
    Handshake(String),
    /// An iceoryx2 call failed (node, service or port creation, send or receive); its error in debug form.
    #[error("iceoryx2: {0}")]
    Transport(String),
}

/// An iceoryx2 failure, by its debug form (its errors have no Display).
pub(super) fn transport(e: impl std::fmt::Debug) -> IpcError {
    IpcError::Transport(format!("{e:?}"))
}
