"""The messages of the co-simulation protocol (docs/protocol.md "Messages") as ctypes structures.

Each mirrors a ``#[repr(C)]`` Rust structure of ``protocol/src/lib.rs`` or ``protocol/src/ipc.rs``
field for field (every field 8 bytes: ``u64`` as ``c_uint64``, ``f64`` as ``c_double``) and
carries the iceoryx2 type name of the Rust ``ZeroCopySend`` derive in a static ``type_name()``:
iceoryx2 opens a service only if a peer's type name, size and alignment are the Rust ones.
``python/tests/test_layout.py`` checks all of it against ``rubsim protocol-layouts``.

All quantities are SI: metres, seconds, radians, amperes.
"""

import ctypes
import enum

#: Version of the messages and of the sync log; the plant rejects a greeting of another one
#: (``protocol::PROTOCOL_VERSION``).
PROTOCOL_VERSION = 4


class SensorFrame(ctypes.Structure):
    """What the rig's sensors read at the sync point t_k = k·ΔtC (``protocol::SensorFrame``).

    Fields: ``k`` (period index), ``t`` [s] = k·ΔtC, ``rotor_x``, ``rotor_y`` [m] (rotor centre
    r_r in the auxiliary-bearing plane), ``ring_x``, ``ring_y`` [m] (ring centre r_a),
    ``encoder_angle`` [rad] (φ = ∫Ω dt, not wrapped). Velocities are the controller's business.
    """

    _fields_ = [
        ("k", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("rotor_x", ctypes.c_double),
        ("rotor_y", ctypes.c_double),
        ("ring_x", ctypes.c_double),
        ("ring_y", ctypes.c_double),
        ("encoder_angle", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name of the Rust structure."""
        return "RubsimSensorFrame"

    def relative_position(self) -> tuple[float, float]:
        """Rotor centre relative to ring centre, r_N = r_r − r_a [m]."""
        return (self.rotor_x - self.ring_x, self.rotor_y - self.ring_y)

    def __repr__(self) -> str:
        fields = ", ".join(f"{name}={getattr(self, name)!r}" for name, _ in self._fields_)
        return f"SensorFrame({fields})"


class Phase(enum.IntEnum):
    """The controller phase an :class:`ActuatorCommand` carries for the records (``protocol::Phase``)."""

    #: |r_N| has stayed within r_limit: the ring is held at the centre.
    INACTIVE = 0
    #: Phase 1: approach the rotor with the contact points' speed limited.
    APPROACH = 1
    #: Phase 2: permanent contact.
    CONTACT = 2


class ActuatorCommand(ctypes.Structure):
    """The command u_k for period k (``protocol::ActuatorCommand``), applied by the plant over
    [t_{k+1}, t_{k+2}].

    Fields: ``k`` (must echo the frame's k), ``current_x``, ``current_y`` [A] (control current
    commands, finite with |i| ≤ i0 or the plant refuses them), ``phase`` (a :class:`Phase`
    code: 0, 1 or 2).
    """

    _fields_ = [
        ("k", ctypes.c_uint64),
        ("current_x", ctypes.c_double),
        ("current_y", ctypes.c_double),
        ("phase", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name of the Rust structure."""
        return "RubsimActuatorCommand"

    def __repr__(self) -> str:
        fields = ", ".join(f"{name}={getattr(self, name)!r}" for name, _ in self._fields_)
        return f"ActuatorCommand({fields})"


class Hello(ctypes.Structure):
    """The controller's greeting (``protocol::ipc::Hello``): what it speaks and what it was
    configured for. The plant compares every field with its own (ΔtC bit for bit) but the last,
    ``polls_after_send_ns``: how long after sending a command the controller keeps polling for
    the next frame before it may block [ns] (2⁶⁴ − 1: never; 0: at once), the promise the plant
    leaves out wake-ups on (docs/protocol.md, "Waking the controller")."""

    _fields_ = [
        ("protocol_version", ctypes.c_uint64),
        ("sensor_frame_size", ctypes.c_uint64),
        ("command_size", ctypes.c_uint64),
        ("dt_controller", ctypes.c_double),
        ("periods", ctypes.c_uint64),
        ("polls_after_send_ns", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name of the Rust structure."""
        return "RubsimHello"

    @classmethod
    def for_run(cls, dt_controller: float, periods: int) -> "Hello":
        """The greeting of this package for a run of ``periods`` periods of ``dt_controller`` [s],
        promising no polling (``ControllerEndpoint.connect`` states its wait mode's)."""
        return cls(
            protocol_version=PROTOCOL_VERSION,
            sensor_frame_size=ctypes.sizeof(SensorFrame),
            command_size=ctypes.sizeof(ActuatorCommand),
            dt_controller=dt_controller,
            periods=periods,
            polls_after_send_ns=0,
        )


#: The payloads in the order ``rubsim protocol-layouts`` lists them.
PAYLOADS = (SensorFrame, ActuatorCommand, Hello)

_KINDS = {ctypes.c_uint64: "u64", ctypes.c_double: "f64"}


def layouts(payloads=PAYLOADS) -> dict:
    """The protocol version and each payload's layout, in the shape ``rubsim protocol-layouts``
    prints: name, type name, size, alignment, and each field's name, offset, size and type."""
    types = []
    for t in payloads:
        fields = [
            {
                "name": name,
                "offset": getattr(t, name).offset,
                "size": getattr(t, name).size,
                "kind": _KINDS.get(ctype, ctype.__name__),
            }
            for name, ctype in t._fields_
        ]
        types.append(
            {
                "rust_name": t.__name__,
                "type_name": t.type_name(),
                "size": ctypes.sizeof(t),
                "align": ctypes.alignment(t),
                "fields": fields,
            }
        )
    return {"protocol_version": PROTOCOL_VERSION, "types": types}
