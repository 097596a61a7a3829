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

use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::{ActuatorCommand, SensorFrame, PROTOCOL_VERSION};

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
    /// promising no polling ([`ControllerEndpoint::connect`] states its wait mode's).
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
    /// The controller's [`Hello`] does not match the plant's, or did not come within the peer timeout.
    #[error("handshake: {0}")]
    Handshake(String),
    /// An iceoryx2 call failed (node, service or port creation, send or receive); its error in debug form.
    #[error("iceoryx2: {0}")]
    Transport(String),
}

fn transport(e: impl std::fmt::Debug) -> IpcError {
    IpcError::Transport(format!("{e:?}"))
}

const SLICE: Duration = Duration::from_millis(100);
/// Messages a subscriber of `PREFIX/sensor` or `PREFIX/command` holds before the oldest is lost.
pub const SUBSCRIBER_BUFFER: usize = 64;
const SPIN_BUDGET: Duration = Duration::from_micros(50);
/// What a publish must come before the end of the controller's polling to leave out its
/// wake-up [ns]: far more than a store takes to reach the other core.
const WAKE_MARGIN_NS: u64 = 10_000;

/// The service names of one run.
pub fn service_name(prefix: &str, what: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(&format!("{prefix}/{what}")).map_err(transport)
}

/// One side of the loop: sends `Tx`, receives `Rx`.
pub struct Endpoint<
    Tx: std::fmt::Debug + ZeroCopySend + Copy + 'static,
    Rx: std::fmt::Debug + ZeroCopySend + Copy + 'static,
> {
    node: Node<ipc::Service>,
    publisher: Publisher<ipc::Service, Tx, ()>,
    notifier: Notifier<ipc::Service>,
    subscriber: Subscriber<ipc::Service, Rx, ()>,
    listener: Listener<ipc::Service>,
    /// The controller's greeting port (publisher on the controller, subscriber on the plant),
    /// kept alive so the greeting stays deliverable.
    hello: HelloPort,
    peer: UniqueNodeId,
    peer_name: &'static str,
    mode: WaitMode,
    timeouts: Timeouts,
    /// When SIGINT/SIGTERM were last polled: a busy lock-step never has an empty slice.
    last_signal_poll: std::cell::Cell<Instant>,
    /// When a message last came in a real-time wait ([`crate::realtime::now_ns`], ns).
    last_heard_ns: std::cell::Cell<u64>,
    /// The lock-step receives that found nothing at their first look.
    waits: std::cell::Cell<Waits>,
    /// When a send wakes the peer.
    wake: Wake,
    /// When the last send began ([`crate::realtime::now_ns`], ns; 0 before the first), kept
    /// for [`Wake::UnlessPolling`] only.
    last_send_ns: std::cell::Cell<u64>,
    /// Whether a lock-step receive has taken the peer's answer to the last message sent.
    answered: std::cell::Cell<bool>,
    /// Sends that woke the peer through the event [-].
    woken: std::cell::Cell<u64>,
}

/// When a send wakes the peer through the event (docs/protocol.md, "Waking the controller").
#[derive(Debug, Clone, Copy, PartialEq)]
enum Wake {
    /// Every send: the peer may block at once.
    Always,
    /// Never: the peer never blocks.
    Never,
    /// Unless the peer, which polls this long [ns] after it has sent, is still polling: the
    /// send follows the peer's answer to the last one (a lock-step receive took it) and
    /// publishes more than [`WAKE_MARGIN_NS`] before that polling ends, counted from the start
    /// of the last send, which the answer came after.
    UnlessPolling(u64),
}

impl Wake {
    /// For a peer that polls `polls_ns` after each send ([`Hello::polls_after_send_ns`]).
    fn for_polling(polls_ns: u64) -> Self {
        match polls_ns {
            0 => Self::Always,
            u64::MAX => Self::Never,
            ns => Self::UnlessPolling(ns),
        }
    }

    /// Whether a send whose publish completed at `now_ns` wakes the peer, the last send having
    /// begun at `previous_ns` (0: none) and the peer's answer to it taken (`answered`).
    fn wakes(self, answered: bool, previous_ns: u64, now_ns: u64) -> bool {
        match self {
            Self::Always => true,
            Self::Never => false,
            Self::UnlessPolling(polls) => {
                let since = now_ns.saturating_sub(previous_ns);
                !(answered && previous_ns != 0 && since.saturating_add(WAKE_MARGIN_NS) <= polls)
            }
        }
    }
}

/// The lock-step receives ([`Endpoint::receive`]) that had to wait: the peer's message was not
/// there at the first look. On the plant's side these are the periods in which the controller,
/// not the plant, set the pace (docs/protocol.md, "Who sets the pace").
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Waits {
    /// Receives that waited [-].
    pub count: u64,
    /// Wall time they waited, from the first empty look to the message [s].
    pub seconds: f64,
}

enum HelloPort {
    Send(Publisher<ipc::Service, Hello, ()>),
    Receive(Subscriber<ipc::Service, Hello, ()>),
}

/// The plant's side.
pub type PlantEndpoint = Endpoint<SensorFrame, ActuatorCommand>;
/// A controller's side.
pub type ControllerEndpoint = Endpoint<ActuatorCommand, SensorFrame>;

fn pubsub<T: std::fmt::Debug + ZeroCopySend + Copy + 'static>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>, IpcError> {
    // No history, one publisher and one subscriber (plus a replay). Lock-step needs a buffer of
    // one; the buffer of 64 lets a controller that falls behind in a real-time run catch up on
    // the frames it missed, in order, instead of losing them.
    node.service_builder(name)
        .publish_subscribe::<T>()
        .history_size(0)
        .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
        .max_publishers(1)
        .max_subscribers(2)
        .open_or_create()
        .map_err(transport)
}

impl<Tx: std::fmt::Debug + ZeroCopySend + Copy + 'static, Rx: std::fmt::Debug + ZeroCopySend + Copy + 'static>
    Endpoint<Tx, Rx>
{
    fn open(prefix: &str, is_plant: bool, mode: WaitMode, timeouts: Timeouts) -> Result<Self, IpcError> {
        set_log_level_from_env_or(LogLevel::Error);
        let (own, peer_name) = if is_plant { ("plant", "controller") } else { ("controller", "plant") };
        let node = NodeBuilder::new()
            .name(&NodeName::new(own).map_err(transport)?)
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<ipc::Service>()
            .map_err(transport)?;
        // iceoryx2 installs its SIGINT/SIGTERM handler on first use: install it now, or a signal
        // before the first wait would kill the process without releasing its ports.
        node.wait(Duration::ZERO).map_err(|_| IpcError::Terminated)?;
        // Residue of earlier runs that crashed.
        node.try_cleanup_dead_nodes();
        // The greeting port first: it exists before the peer can see us connected.
        let hello_service = node
            .service_builder(&service_name(prefix, "hello")?)
            .publish_subscribe::<Hello>()
            .history_size(1)
            .subscriber_max_buffer_size(1)
            .max_publishers(1)
            .max_subscribers(2)
            .open_or_create()
            .map_err(transport)?;
        let hello = if is_plant {
            HelloPort::Receive(hello_service.subscriber_builder().create().map_err(transport)?)
        } else {
            HelloPort::Send(hello_service.publisher_builder().create().map_err(transport)?)
        };
        let (tx_name, rx_name) = if is_plant { ("sensor", "command") } else { ("command", "sensor") };
        let tx = pubsub::<Tx>(&node, &service_name(prefix, tx_name)?)?;
        let rx = pubsub::<Rx>(&node, &service_name(prefix, rx_name)?)?;
        let tx_event = node
            .service_builder(&service_name(prefix, &format!("{tx_name}-event"))?)
            .event()
            .open_or_create()
            .map_err(transport)?;
        let rx_event = node
            .service_builder(&service_name(prefix, &format!("{rx_name}-event"))?)
            .event()
            .open_or_create()
            .map_err(transport)?;
        let publisher = tx.publisher_builder().create().map_err(transport)?;
        let subscriber = rx.subscriber_builder().create().map_err(transport)?;
        let notifier = tx_event.notifier_builder().create().map_err(transport)?;
        let listener = rx_event.listener_builder().create().map_err(transport)?;
        // Connected once the peer has a subscriber on what we send and a publisher on what we
        // receive: history is 0, so nothing may be sent before.
        let me = *node.id();
        let started = Instant::now();
        let peer = loop {
            let mut peer = None;
            let mut peer_sends = false;
            tx.dynamic_config().list_subscribers(|d| {
                if d.node_id != me {
                    peer = Some(d.node_id);
                }
                CallbackProgression::Continue
            });
            rx.dynamic_config().list_publishers(|d| {
                if Some(d.node_id) == peer {
                    peer_sends = true;
                }
                CallbackProgression::Continue
            });
            if let (Some(p), true) = (peer, peer_sends) {
                break p;
            }
            if started.elapsed() > timeouts.connect {
                return Err(IpcError::NoPeer { peer: peer_name, waited_s: started.elapsed().as_secs_f64() });
            }
            node.wait(Duration::from_millis(1)).map_err(|_| IpcError::Terminated)?;
        };
        let last_signal_poll = std::cell::Cell::new(Instant::now());
        let last_heard_ns = std::cell::Cell::new(crate::realtime::now_ns());
        Ok(Self {
            node,
            publisher,
            notifier,
            subscriber,
            listener,
            hello,
            peer,
            peer_name,
            mode,
            timeouts,
            last_signal_poll,
            last_heard_ns,
            waits: std::cell::Cell::new(Waits::default()),
            // A peer that states nothing (the plant, for a controller) waits as `mode` says.
            wake: if mode == WaitMode::Spin { Wake::Never } else { Wake::Always },
            last_send_ns: std::cell::Cell::new(0),
            answered: std::cell::Cell::new(false),
            woken: std::cell::Cell::new(0),
        })
    }

    /// Publishes `value` and wakes the peer unless it is still polling (docs/protocol.md,
    /// "Waking the controller").
    pub fn send(&self, value: Tx) -> Result<(), IpcError> {
        let answered = self.answered.replace(false);
        // The start of this send, for a peer whose polling the next send is measured against.
        let started = matches!(self.wake, Wake::UnlessPolling(_)).then(crate::realtime::now_ns);
        self.publisher.send_copy(value).map_err(transport)?;
        let (previous, now) = match started {
            Some(started) => (self.last_send_ns.replace(started), crate::realtime::now_ns()),
            None => (0, 0),
        };
        if self.wake.wakes(answered, previous, now) {
            self.notifier.notify().map_err(transport)?;
            self.woken.set(self.woken.get() + 1);
        }
        Ok(())
    }

    /// The sends so far that woke the peer through the event.
    pub fn woken(&self) -> u64 {
        self.woken.get()
    }

    /// After an empty slice: a signal, a dead peer (whose resources are then removed), or none.
    fn check_peer(&self, k: u64) -> Result<(), IpcError> {
        self.node.wait(Duration::ZERO).map_err(|_| IpcError::Terminated)?;
        match Node::<ipc::Service>::state_of(self.node.config(), self.peer).map_err(transport)? {
            Some(NodeState::Alive(_)) => Ok(()),
            Some(NodeState::Dead(view)) => {
                let _ = view.try_remove_stale_resources();
                self.node.try_cleanup_dead_nodes();
                Err(IpcError::PeerDied { peer: self.peer_name, k })
            }
            _ => Err(IpcError::PeerDied { peer: self.peer_name, k }),
        }
    }

    /// The receives so far that found nothing at their first look, and how long they waited.
    pub fn waits(&self) -> Waits {
        self.waits.get()
    }

    /// Waits for the peer's message of period `k` (`key` reads its k). Every 100 ms of wall
    /// time, busy or not, it also polls for SIGINT/SIGTERM.
    pub fn receive(&self, k: u64, key: impl Fn(&Rx) -> u64) -> Result<Rx, IpcError> {
        self.receive_from(k, key, false)
    }

    /// Waits for the peer's next message of period `k` or later; older ones are skipped. A
    /// controller uses it for the frames of a real-time plant, which does not wait for it:
    /// once behind, it answers the newest frame (docs/realtime.md).
    pub fn receive_latest(&self, k: u64, key: impl Fn(&Rx) -> u64) -> Result<Rx, IpcError> {
        self.receive_from(k, key, true)
    }

    fn receive_from(&self, k: u64, key: impl Fn(&Rx) -> u64, or_later: bool) -> Result<Rx, IpcError> {
        if self.last_signal_poll.get().elapsed() > SLICE {
            self.last_signal_poll.set(Instant::now());
            self.node.wait(Duration::ZERO).map_err(|_| IpcError::Terminated)?;
        }
        let poll = || -> Result<Option<Rx>, IpcError> {
            loop {
                let Some(sample) = self.subscriber.receive().map_err(transport)? else { return Ok(None) };
                match key(&sample) {
                    got if got == k || (or_later && got > k) => return Ok(Some(*sample)),
                    got if or_later && got < k => continue,
                    got => return Err(IpcError::OutOfOrder { got, expected: k }),
                }
            }
        };
        // In lock-step the message for k answers the last one sent.
        self.answered.set(!or_later);
        // A message already there costs no look at the clock.
        if let Some(v) = poll()? {
            return Ok(v);
        }
        let started = Instant::now();
        let got = self.wait_for(k, poll, started);
        let mut waits = self.waits.get();
        waits.count += 1;
        waits.seconds += started.elapsed().as_secs_f64();
        self.waits.set(waits);
        got
    }

    /// Polls with `poll` until it gives the message, spinning, blocking or both as the wait mode
    /// says, and checks the peer every [`SLICE`] from `started`.
    fn wait_for(
        &self,
        k: u64,
        poll: impl Fn() -> Result<Option<Rx>, IpcError>,
        started: Instant,
    ) -> Result<Rx, IpcError> {
        let mut last_check = started;
        if self.mode != WaitMode::Block {
            loop {
                if let Some(v) = poll()? {
                    return Ok(v);
                }
                std::hint::spin_loop();
                if self.mode == WaitMode::Hybrid && started.elapsed() > SPIN_BUDGET {
                    break;
                }
                if last_check.elapsed() > SLICE {
                    self.check_peer(k)?;
                    self.check_hang(k, started)?;
                    last_check = Instant::now();
                }
            }
        }
        loop {
            if let Some(v) = poll()? {
                return Ok(v);
            }
            let woken = self.listener.timed_wait(|_| {}, SLICE);
            if let Some(v) = poll()? {
                return Ok(v);
            }
            if last_check.elapsed() >= SLICE || woken.is_err() {
                self.check_peer(k)?;
                self.check_hang(k, started)?;
                last_check = Instant::now();
            }
        }
    }

    /// The real-time wait (docs/realtime.md): hands every message that comes, with its arrival
    /// on [`crate::realtime::now_ns`] and whether it came in time, to `accept` until `accept`
    /// takes one (returns true) or the clock reaches `deadline_ns`; true if a message was taken.
    /// In time means seen by a look that began before the deadline, or by the first look (a
    /// waiter that comes after its deadline has overrun, and what is already there counts).
    /// A message seen late is still handed over, to be counted. It spins, blocks, or spins
    /// 50 µs and then blocks, as the wait mode says. Every 100 ms of wall time it polls for
    /// signals and the peer's state, and once nothing came for the peer timeout the peer has hung.
    pub fn receive_until(
        &self,
        k: u64,
        deadline_ns: u64,
        mut accept: impl FnMut(Rx, u64, bool) -> Result<bool, IpcError>,
    ) -> Result<bool, IpcError> {
        use crate::realtime::now_ns;
        let started = now_ns();
        let spin_until = match self.mode {
            WaitMode::Spin => deadline_ns,
            WaitMode::Hybrid => deadline_ns.min(started + SPIN_BUDGET.as_nanos() as u64),
            WaitMode::Block => started,
        };
        let mut first = true;
        loop {
            let in_time = first || now_ns() < deadline_ns;
            first = false;
            let mut taken = false;
            while let Some(sample) = self.subscriber.receive().map_err(transport)? {
                let arrived = now_ns();
                self.last_heard_ns.set(arrived);
                if accept(*sample, arrived, in_time)? {
                    taken = true;
                    break;
                }
            }
            if taken {
                return Ok(in_time);
            }
            let now = now_ns();
            if now >= deadline_ns {
                return Ok(false);
            }
            if self.last_signal_poll.get().elapsed() > SLICE {
                self.last_signal_poll.set(Instant::now());
                self.check_peer(k)?;
                let silent = Duration::from_nanos(now.saturating_sub(self.last_heard_ns.get()));
                if silent > self.timeouts.peer {
                    return Err(IpcError::PeerHung { peer: self.peer_name, k, waited_s: silent.as_secs_f64() });
                }
            }
            if now < spin_until {
                std::hint::spin_loop();
            } else {
                let _ = self.listener.timed_wait(|_| {}, SLICE.min(Duration::from_nanos(deadline_ns - now)));
            }
        }
    }

    fn check_hang(&self, k: u64, started: Instant) -> Result<(), IpcError> {
        let waited = started.elapsed();
        if waited > self.timeouts.peer {
            Err(IpcError::PeerHung { peer: self.peer_name, k, waited_s: waited.as_secs_f64() })
        } else {
            Ok(())
        }
    }
}

impl PlantEndpoint {
    /// Connects as the plant and checks the controller's [`Hello`] against `expected`.
    pub fn connect(prefix: &str, mode: WaitMode, timeouts: Timeouts, expected: &Hello) -> Result<Self, IpcError> {
        let mut endpoint = Self::open(prefix, true, mode, timeouts)?;
        let HelloPort::Receive(subscriber) = &endpoint.hello else { unreachable!("the plant receives the greeting") };
        let started = Instant::now();
        loop {
            if let Some(sample) = subscriber.receive().map_err(transport)? {
                sample.check(expected)?;
                endpoint.wake = Wake::for_polling(sample.polls_after_send_ns);
                return Ok(endpoint);
            }
            if started.elapsed() > timeouts.peer {
                let waited = timeouts.peer.as_secs_f64();
                return Err(IpcError::Handshake(format!("no greeting from the controller within {waited:.1} s")));
            }
            endpoint.check_peer(0)?;
            endpoint.node.wait(Duration::from_millis(1)).map_err(|_| IpcError::Terminated)?;
        }
    }
}

impl ControllerEndpoint {
    /// Connects as a controller and greets the plant, stating how long its waits poll
    /// ([`WaitMode::polls_after_send_ns`]): its receives take their first look after its sends.
    pub fn connect(prefix: &str, mode: WaitMode, timeouts: Timeouts, hello: &Hello) -> Result<Self, IpcError> {
        let endpoint = Self::open(prefix, false, mode, timeouts)?;
        let HelloPort::Send(publisher) = &endpoint.hello else { unreachable!("a controller sends the greeting") };
        let hello = Hello { polls_after_send_ns: mode.polls_after_send_ns(), ..*hello };
        publisher.send_copy(hello).map_err(transport)?;
        Ok(endpoint)
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_send_within_the_peers_polling_leaves_the_wake_up_out() {
        let hybrid = Wake::for_polling(WaitMode::Hybrid.polls_after_send_ns());
        assert_eq!(hybrid, Wake::UnlessPolling(50_000));
        let t0 = 1_000_000;
        // The peer answered the send begun at t0 and polls until at least t0 + 50 µs: a publish
        // done 10 µs before that is seen without a wake-up, one later is woken.
        assert!(!hybrid.wakes(true, t0, t0 + 8_000));
        assert!(!hybrid.wakes(true, t0, t0 + 40_000));
        assert!(hybrid.wakes(true, t0, t0 + 40_001));
        // A send that follows no answer (a real-time run's), or the first send, is woken.
        assert!(hybrid.wakes(false, t0, t0 + 8_000));
        assert!(hybrid.wakes(true, 0, 8_000));
        // A peer that never blocks is never woken; one that blocks at once, always.
        let (spin, block) = (WaitMode::Spin.polls_after_send_ns(), WaitMode::Block.polls_after_send_ns());
        assert!(!Wake::for_polling(spin).wakes(false, 0, t0));
        assert!(Wake::for_polling(block).wakes(true, t0, t0 + 1));
    }
}
