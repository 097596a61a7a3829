"""The ctypes payloads against the Rust ones (`rubsim protocol-layouts`, protocol/src/layout.rs):
sizes, alignments, field names, offsets and types, iceoryx2 type names and the protocol version.
A change on either side fails here before any run opens a service with a mismatched type."""

import ctypes
import json

import rubsim
from rubsim import protocol, transport
from conftest import rubsim as run_rubsim


def rust_layouts() -> dict:
    o = run_rubsim("protocol-layouts", timeout=30)
    assert o.returncode == 0, o.stderr
    return json.loads(o.stdout)


def differences(rust: dict, python: dict) -> list[str]:
    """What differs between two layout descriptions, one line per difference."""
    out = []
    if rust["protocol_version"] != python["protocol_version"]:
        out.append(f"protocol version: Rust {rust['protocol_version']}, Python {python['protocol_version']}")
    r_types, p_types = rust["types"], python["types"]
    if [t["rust_name"] for t in r_types] != [t["rust_name"] for t in p_types]:
        out.append(f"types: Rust {[t['rust_name'] for t in r_types]}, Python {[t['rust_name'] for t in p_types]}")
    for r, p in zip(r_types, p_types):
        for key in ("type_name", "size", "align"):
            if r[key] != p[key]:
                out.append(f"{r['rust_name']}.{key}: Rust {r[key]!r}, Python {p[key]!r}")
        if len(r["fields"]) != len(p["fields"]):
            out.append(f"{r['rust_name']}: Rust has {len(r['fields'])} fields, Python {len(p['fields'])}")
        for rf, pf in zip(r["fields"], p["fields"]):
            if rf != pf:
                out.append(f"{r['rust_name']} field: Rust {rf}, Python {pf}")
    return out


def test_the_payloads_have_the_rust_layouts_and_type_names():
    rust = rust_layouts()
    assert [t["type_name"] for t in rust["types"]] == ["RubsimSensorFrame", "RubsimActuatorCommand", "RubsimHello"]
    assert [t["size"] for t in rust["types"]] == [56, 32, 48]
    assert differences(rust, protocol.layouts()) == []
    # What iceoryx2 itself takes as the type name (its get_type_name reads type_name()).
    import iceoryx2

    assert [iceoryx2.get_type_name(t) for t in protocol.PAYLOADS] == [t["type_name"] for t in rust["types"]]


def test_the_greeting_states_the_rust_sizes_and_version():
    rust = {t["rust_name"]: t for t in rust_layouts()["types"]}
    hello = rubsim.Hello.for_run(1e-4, 6000)
    assert hello.protocol_version == rust_layouts()["protocol_version"] == rubsim.PROTOCOL_VERSION
    assert (hello.sensor_frame_size, hello.command_size) == (rust["SensorFrame"]["size"], rust["ActuatorCommand"]["size"])
    assert (hello.dt_controller, hello.periods) == (1e-4, 6000)
    # It promises no polling until a connect states its wait mode's.
    assert hello.polls_after_send_ns == 0
    assert [transport.polls_after_send_ns(m) for m in transport.WaitMode] == [2**64 - 1, 0, 50_000]


def test_a_changed_field_is_found():
    """The check can fail: a structure with two fields swapped, one with a field of another
    type, one with another type name, each against the Rust layouts."""
    rust = rust_layouts()

    class Swapped(ctypes.Structure):
        _fields_ = [(n, t) for n, t in protocol.SensorFrame._fields_]
        _fields_[2], _fields_[4] = _fields_[4], _fields_[2]
        type_name = staticmethod(protocol.SensorFrame.type_name)

    class Narrow(ctypes.Structure):
        _fields_ = [(n, ctypes.c_uint32 if n == "phase" else t) for n, t in protocol.ActuatorCommand._fields_]
        type_name = staticmethod(protocol.ActuatorCommand.type_name)

    class Renamed(protocol.Hello):
        @staticmethod
        def type_name():
            return "Hello"

    for mutant, index, expected in [
        (Swapped, 0, "SensorFrame field"),
        (Narrow, 1, "ActuatorCommand field"),  # padded to 32 bytes still: only the field shows it
        (Renamed, 2, "Hello.type_name"),
    ]:
        payloads = list(protocol.PAYLOADS)
        payloads[index] = mutant
        python = protocol.layouts(payloads)
        python["types"][index]["rust_name"] = rust["types"][index]["rust_name"]
        found = differences(rust, python)
        assert any(line.startswith(expected) for line in found), found
