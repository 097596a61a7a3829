//! One side of the loop over iceoryx2: its ports, the lock-step and the real-time receives in
//! bounded slices, and when a send wakes the peer (docs/protocol.md).

use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use super::error::transport;
use super::settings::SPIN_BUDGET;
use super::{service_name, Hello, IpcError, Timeouts, WaitMode};
use crate::{ActuatorCommand, SensorFrame};

/// A wait's slice: after each empty one the waiter checks for signals and the peer's liveness.
pub(super) const SLICE: Duration = Duration::from_millis(100);

/// The shortest wait the real-time wait (`receive_until`) blocks for: below it, it spins. iceoryx2
/// truncates a timed wait to whole microseconds, and a timeout of zero blocks for ever.
const SHORTEST_TIMED_WAIT: Duration = Duration::from_micros(20);
/// Messages a subscriber of `PREFIX/sensor` or `PREFIX/command` holds before the oldest is lost.
pub const SUBSCRIBER_BUFFER: usize = 64;
/// What a publish must come before the end of the controller's polling to leave out its
/// wake-up [ns]: far more than a store takes to reach the other core.
const WAKE_MARGIN_NS: u64 = 10_000;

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
    fn open(
        prefix: &str,
        is_plant: bool,
        mode: WaitMode,
        timeouts: Timeouts,
        alive: &mut dyn FnMut() -> Result<(), IpcError>,
    ) -> Result<Self, IpcError> {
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
            alive()?;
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
            // The peer is checked before the deadline returns: a plant that overruns every
            // period never waits, and must still notice a peer that went silent.
            if self.last_signal_poll.get().elapsed() > SLICE {
                self.last_signal_poll.set(Instant::now());
                self.check_peer(k)?;
                let silent = Duration::from_nanos(now.saturating_sub(self.last_heard_ns.get()));
                if silent > self.timeouts.peer {
                    return Err(IpcError::PeerHung { peer: self.peer_name, k, waited_s: silent.as_secs_f64() });
                }
            }
            if now >= deadline_ns {
                return Ok(false);
            }
            let left = Duration::from_nanos(deadline_ns - now);
            // A timed wait rounds to whole microseconds, and one of zero waits for ever: the
            // last stretch before a deadline is spun.
            if now < spin_until || left < SHORTEST_TIMED_WAIT {
                std::hint::spin_loop();
            } else {
                let _ = self.listener.timed_wait(|_| {}, SLICE.min(left));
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
        Self::connect_while(prefix, mode, timeouts, expected, || Ok(()))
    }

    /// [`Self::connect`], giving up as soon as `alive` fails: a supervisor that started the
    /// controller need not wait out the timeout for one that has already ended.
    pub fn connect_while(
        prefix: &str,
        mode: WaitMode,
        timeouts: Timeouts,
        expected: &Hello,
        mut alive: impl FnMut() -> Result<(), IpcError>,
    ) -> Result<Self, IpcError> {
        let mut endpoint = Self::open(prefix, true, mode, timeouts, &mut alive)?;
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
            alive()?;
            endpoint.node.wait(Duration::from_millis(1)).map_err(|_| IpcError::Terminated)?;
        }
    }
}

impl ControllerEndpoint {
    /// Connects as a controller and greets the plant, stating how long its waits poll
    /// ([`WaitMode::polls_after_send_ns`]): its receives take their first look after its sends.
    pub fn connect(prefix: &str, mode: WaitMode, timeouts: Timeouts, hello: &Hello) -> Result<Self, IpcError> {
        let endpoint = Self::open(prefix, false, mode, timeouts, &mut || Ok(()))?;
        let HelloPort::Send(publisher) = &endpoint.hello else { unreachable!("a controller sends the greeting") };
        let hello = Hello { polls_after_send_ns: mode.polls_after_send_ns(), ..*hello };
        publisher.send_copy(hello).map_err(transport)?;
        Ok(endpoint)
    }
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
