"""The controller's side of the iceoryx2 transport (docs/protocol.md), a port of
``protocol/src/ipc.rs``: the same services, settings, handshake, waits, liveness checks and
error messages as the Rust ``ControllerEndpoint`` and ``serve``.

Per run, under a unique prefix: ``PREFIX/sensor`` (SensorFrame, plant → controller),
``PREFIX/command`` (ActuatorCommand, controller → plant), ``PREFIX/hello`` (Hello, controller →
plant, once), and the events ``PREFIX/sensor-event``, ``PREFIX/command-event`` that wake a
blocked peer (not in spin mode).

Waits come in bounded slices (100 ms). After each empty slice the waiter checks for SIGINT or
SIGTERM (iceoryx2's handler, installed before the first wait), asks iceoryx2 whether the plant's
node is still alive (iceoryx2 does not tell a blocked waiter that its peer died) and removes a
dead plant's resources, and gives up after the peer timeout.
"""

import ctypes
import enum
import math
import os
import sys
import time
from typing import Callable, Optional

try:
    import iceoryx2 as iox2
except ModuleNotFoundError as e:
    if e.name != "iceoryx2":
        raise
    raise ModuleNotFoundError(
        f"No module named 'iceoryx2' for {sys.executable}: install python/requirements.txt into the "
        "interpreter that runs the controller (python/README.md, \"Which interpreter\")",
        name="iceoryx2",
    ) from None

from .protocol import ActuatorCommand, Hello, SensorFrame

#: Wait slice [s]: how often a waiter checks for signals, the peer's state and the timeout.
SLICE = 0.1
#: How long a hybrid waiter spins before it blocks on the event [s].
SPIN_BUDGET = 50e-6
#: The peer timeouts a process accepts [s] (``PEER_TIMEOUT_RANGE_S``).
PEER_TIMEOUT_RANGE_S = (0.01, 3600.0)

_SLICE = iox2.Duration.from_millis(100)
_ZERO = iox2.Duration.from_secs(0)
_ONE_MS = iox2.Duration.from_millis(1)


class WaitMode(enum.Enum):
    """How a process waits for its peer's next message (``--wait spin|block|hybrid``)."""

    #: Busy-poll: lowest latency, a core each; no events are sent.
    SPIN = "spin"
    #: Block on the event listener: frees the core, tens of µs per wake-up.
    BLOCK = "block"
    #: Spin up to 50 µs, then block.
    HYBRID = "hybrid"


def polls_after_send_ns(mode: WaitMode) -> int:
    """How long a waiter in ``mode`` polls before it may block [ns]
    (``WaitMode::polls_after_send_ns``): 2⁶⁴ − 1 for spin, 0 for block, the spin budget for hybrid."""
    return {WaitMode.SPIN: 2**64 - 1, WaitMode.BLOCK: 0, WaitMode.HYBRID: round(SPIN_BUDGET * 1e9)}[mode]


class Timeouts:
    """Bounds on waiting [s]: ``peer`` (a peer silent for this long hangs, default 5 s) and
    ``connect`` (the peer must connect within the peer timeout and 5 s more)."""

    def __init__(self, peer: float = 5.0):
        self.peer = peer
        self.connect = peer + 5.0

    def __repr__(self) -> str:
        return f"Timeouts(peer={self.peer}, connect={self.connect})"


def parse_peer_timeout(text: str) -> float:
    """``--peer-timeout SECONDS`` as every process of the protocol reads it; raises ValueError
    with the Rust message for text that is not a number within 0.01 … 3600 s."""
    try:
        seconds = float(text.strip())
    except ValueError:
        raise ValueError(f"`{text}` is not a number of seconds") from None
    low, high = PEER_TIMEOUT_RANGE_S
    if not (low <= seconds <= high):
        raise ValueError(f"{_rust_float(seconds)} s: must be between {_rust_float(low)} and {_rust_float(high)} s")
    return seconds


def _rust_float(x: float) -> str:
    """A float as Rust's Display writes it (``5`` not ``5.0``, ``NaN``, ``inf``)."""
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return str(int(x)) if x == int(x) and abs(x) < 1e16 else repr(x)


class TransportError(Exception):
    """Why the transport stopped (``protocol::ipc::IpcError``); ``str()`` is the Rust message."""


class PeerDied(TransportError):
    """iceoryx2 reports the plant's node dead (or unknown) while waiting for it; its resources
    are cleaned."""

    def __init__(self, peer: str, k: int):
        self.peer, self.k = peer, k
        super().__init__(f"the {peer} process died (while waiting for period k = {k})")


class PeerHung(TransportError):
    """The plant is alive but sent nothing within the peer timeout."""

    def __init__(self, peer: str, k: int, waited_s: float):
        self.peer, self.k, self.waited_s = peer, k, waited_s
        super().__init__(
            f"the {peer} process sent nothing for {waited_s:.1f} s (while waiting for period k = {k}): it hangs"
        )


class NoPeer(TransportError):
    """No plant connected its ports within the connect timeout."""

    def __init__(self, peer: str, waited_s: float):
        self.peer, self.waited_s = peer, waited_s
        super().__init__(f"no {peer} process connected within {waited_s:.1f} s")


class Terminated(TransportError):
    """SIGINT or SIGTERM arrived while connecting or waiting."""

    def __init__(self):
        super().__init__("stopped by a signal")


class OutOfOrder(TransportError):
    """The plant's frame is for another period than the one awaited: a protocol violation."""

    def __init__(self, got: int, expected: int):
        self.got, self.expected = got, expected
        super().__init__(f"protocol violation: a message for period k = {got} while waiting for k = {expected}")


class Transport(TransportError):
    """An iceoryx2 call failed (node, service or port creation, send or receive)."""

    def __init__(self, error: BaseException):
        self.error = error
        super().__init__(f"iceoryx2: {type(error).__name__}({error})")


def service_name(prefix: str, what: str) -> "iox2.ServiceName":
    """The service ``PREFIX/what`` of one run."""
    try:
        return iox2.ServiceName.new(f"{prefix}/{what}")
    except Exception as e:  # iceoryx2 raises its own error types
        raise Transport(e) from e


def _node_id(state) -> Optional[int]:
    """The node id (as an integer) of a ``NodeState`` of any variant."""
    inner = state._0
    return inner.id.value if hasattr(inner, "id") else inner.value


class ControllerEndpoint:
    """A controller's side of the loop: receives :class:`SensorFrame`, sends
    :class:`ActuatorCommand` (``protocol::ipc::ControllerEndpoint``). Use :meth:`connect`."""

    def __init__(self, prefix: str, mode: WaitMode, timeouts: Timeouts):
        self.mode = mode
        self.timeouts = timeouts
        self.peer_name = "plant"
        try:
            self._open(prefix)
        except TransportError:
            self.close()
            raise
        except Exception as e:
            self.close()
            raise Transport(e) from e

    def _open(self, prefix: str) -> None:
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self.node = (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new("controller"))
            .signal_handling_mode(iox2.SignalHandlingMode.HandleTerminationRequests)
            .create(iox2.ServiceType.Ipc)
        )
        # iceoryx2 installs its SIGINT/SIGTERM handler on first use: install it now, or a signal
        # before the first wait would kill the process without releasing its ports.
        self._poll_signals()
        # Residue of earlier runs that crashed.
        self.node.try_cleanup_dead_nodes()
        # The greeting port first: it exists before the peer can see us connected.
        self._hello_service = (
            self.node.service_builder(service_name(prefix, "hello"))
            .publish_subscribe(Hello)
            .history_size(1)
            .subscriber_max_buffer_size(1)
            .max_publishers(1)
            .max_subscribers(2)
            .open_or_create()
        )
        self._hello = self._hello_service.publisher_builder().create()
        self._tx = self._pubsub(ActuatorCommand, service_name(prefix, "command"))
        self._rx = self._pubsub(SensorFrame, service_name(prefix, "sensor"))
        self._tx_event = self.node.service_builder(service_name(prefix, "command-event")).event().open_or_create()
        self._rx_event = self.node.service_builder(service_name(prefix, "sensor-event")).event().open_or_create()
        self._publisher = self._tx.publisher_builder().create()
        self._subscriber = self._rx.subscriber_builder().create()
        self._notifier = self._tx_event.notifier_builder().create()
        self._listener = self._rx_event.listener_builder().create()
        # Connected once the plant has a subscriber on what we send and a publisher on what we
        # receive: history is 0, so nothing may be sent before. We hold neither kind of port on
        # those services, so every one counted is a peer's.
        started = time.monotonic()
        while True:
            if (
                self._tx.dynamic_config.number_of_subscribers > 0
                and self._rx.dynamic_config.number_of_publishers > 0
            ):
                peer = self._find_peer()
                if peer is not None:
                    self._peer = peer
                    break
            waited = time.monotonic() - started
            if waited > self.timeouts.connect:
                raise NoPeer(self.peer_name, waited)
            self._wait_node(_ONE_MS)
        self._last_signal_poll = time.monotonic()

    def _pubsub(self, payload, name):
        # No history, one publisher and one subscriber (plus a replay); the buffer of 64 is the
        # Rust side's (protocol::ipc::SUBSCRIBER_BUFFER): a controller behind in a real-time run
        # catches up on the frames it missed.
        return (
            self.node.service_builder(name)
            .publish_subscribe(payload)
            .history_size(0)
            .subscriber_max_buffer_size(64)
            .max_publishers(1)
            .max_subscribers(2)
            .open_or_create()
        )

    def _find_peer(self) -> Optional[int]:
        """The id of the other live node on both the sensor and the command service."""
        me = self.node.id.value
        on_rx = {_node_id(s) for s in self._rx.nodes if isinstance(s, iox2.NodeState.Alive)}
        for s in self._tx.nodes:
            if isinstance(s, iox2.NodeState.Alive) and _node_id(s) != me and _node_id(s) in on_rx:
                return _node_id(s)
        return None

    @classmethod
    def connect(cls, prefix: str, mode: WaitMode, timeouts: Timeouts, hello: Hello) -> "ControllerEndpoint":
        """Connects as a controller and greets the plant, stating how long its waits poll
        (:func:`polls_after_send_ns`): its receives take their first look after its sends."""
        endpoint = cls(prefix, mode, timeouts)
        stated = Hello.from_buffer_copy(hello)
        stated.polls_after_send_ns = polls_after_send_ns(mode)
        try:
            endpoint._hello.send_copy(stated)
        except Exception as e:
            endpoint.close()
            raise Transport(e) from e
        return endpoint

    def _wait_node(self, duration) -> None:
        try:
            self.node.wait(duration)
        except iox2.NodeWaitFailure:
            raise Terminated() from None

    def _poll_signals(self) -> None:
        self._wait_node(_ZERO)

    def send(self, command: ActuatorCommand) -> None:
        """Publishes ``command`` and wakes the plant (not in spin mode)."""
        try:
            self._publisher.send_copy(command)
            if self.mode is not WaitMode.SPIN:
                self._notifier.notify()
        except Exception as e:
            raise Transport(e) from e

    def _check_peer(self, k: int) -> None:
        """After an empty slice: a signal, a dead plant (whose resources are then removed), or none."""
        self._poll_signals()
        try:
            states = iox2.Node.list(iox2.ServiceType.Ipc, self.node.config)
        except Exception as e:
            raise Transport(e) from e
        for state in states:
            if _node_id(state) != self._peer:
                continue
            if isinstance(state, iox2.NodeState.Alive):
                return
            if isinstance(state, iox2.NodeState.Dead):
                try:
                    state._0.try_remove_stale_resources()
                except Exception:
                    pass
                self.node.try_cleanup_dead_nodes()
            raise PeerDied(self.peer_name, k)
        raise PeerDied(self.peer_name, k)

    def _check_hang(self, k: int, started: float) -> None:
        waited = time.monotonic() - started
        if waited > self.timeouts.peer:
            raise PeerHung(self.peer_name, k, waited)

    def _poll(self, k: int) -> Optional[SensorFrame]:
        try:
            sample = self._subscriber.receive()
        except Exception as e:
            raise Transport(e) from e
        if sample is None:
            return None
        frame = SensorFrame()
        ctypes.memmove(ctypes.addressof(frame), sample.payload_ptr, ctypes.sizeof(SensorFrame))
        sample.delete()
        if frame.k != k:
            raise OutOfOrder(frame.k, k)
        return frame

    def receive(self, k: int) -> SensorFrame:
        """Waits for the plant's frame of period ``k`` (a copy, owned by the caller). Every
        100 ms of wall time, busy or not, it also polls for SIGINT/SIGTERM."""
        now = time.monotonic()
        if now - self._last_signal_poll > SLICE:
            self._last_signal_poll = now
            self._poll_signals()
        poll = self._poll
        monotonic = time.monotonic
        started = monotonic()
        last_check = started
        if self.mode is not WaitMode.BLOCK:
            hybrid = self.mode is WaitMode.HYBRID
            while True:
                frame = poll(k)
                if frame is not None:
                    return frame
                now = monotonic()
                if hybrid and now - started > SPIN_BUDGET:
                    break
                if now - last_check > SLICE:
                    self._check_peer(k)
                    self._check_hang(k, started)
                    last_check = monotonic()
        while True:
            frame = poll(k)
            if frame is not None:
                return frame
            failed = False
            try:
                self._listener.timed_wait(_SLICE)
            except Exception:
                failed = True
            frame = poll(k)
            if frame is not None:
                return frame
            if monotonic() - last_check >= SLICE or failed:
                self._check_peer(k)
                self._check_hang(k, started)
                last_check = monotonic()

    def close(self) -> None:
        """Releases the ports, then the services and the node (also on every error path)."""
        for port in ("_listener", "_notifier", "_subscriber", "_publisher", "_hello"):
            p = self.__dict__.pop(port, None)
            if p is not None:
                try:
                    p.delete()
                except Exception:
                    pass
        for name in ("_rx_event", "_tx_event", "_rx", "_tx", "_hello_service", "node"):
            self.__dict__.pop(name, None)


def serve(
    prefix: str,
    mode: WaitMode,
    timeouts: Timeouts,
    hello: Hello,
    law: Callable[[SensorFrame], ActuatorCommand],
) -> None:
    """A controller process's whole life (``protocol::ipc::serve``): connect, greet, answer
    periods 0 … periods − 1 with ``law``, return. Raises :class:`TransportError`; an exception
    of ``law`` propagates as it is."""
    endpoint = ControllerEndpoint.connect(prefix, mode, timeouts, hello)
    try:
        receive, send = endpoint.receive, endpoint.send
        for k in range(hello.periods):
            send(law(receive(k)))
    finally:
        endpoint.close()


def pin_to_cpu(cpu: int) -> None:
    """Pins this process to one CPU core; best effort, as the Rust ``pin_to_cpu``: a core that
    does not exist is ignored."""
    try:
        os.sched_setaffinity(0, {cpu})
    except (OSError, ValueError, OverflowError):
        pass
