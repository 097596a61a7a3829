"""A controller process in Python: the base class a user's controller overrides, its parameter
file, and the command line every controller binary takes (``controller/src/process.rs``)::

    CONTROLLER --service PREFIX --params FILE [--wait spin|block|hybrid] [--peer-timeout S] [--cpu N]

Exit codes, as the Rust controllers: 0 after answering period ``periods − 1``; 1 if the
transport fails or the controller's :meth:`Controller.step` raises (the traceback goes to
standard error); 2 on bad arguments or a bad parameter file.
"""

import argparse
import math
import os
import sys
import tomllib
import traceback
import types
from typing import Callable, Optional

from . import transport
from .protocol import ActuatorCommand, Hello, SensorFrame


class ParamsError(Exception):
    """The parameter file is unreadable or breaks a rule (exit code 2). A controller's
    constructor raises it for parameters it cannot work with."""


def to_namespace(value):
    """TOML tables as nested ``types.SimpleNamespace`` (arrays of tables too); other values as they are."""
    if isinstance(value, dict):
        return types.SimpleNamespace(**{k: to_namespace(v) for k, v in value.items()})
    if isinstance(value, list):
        return [to_namespace(v) for v in value]
    return value


def load_params(path: str) -> types.SimpleNamespace:
    """Reads the parameter file ``--params FILE`` that the orchestrator writes
    (``controller::process::ControllerFile``): ``periods``, and ``config`` with ``dt`` [s],
    ``clearance`` [m], ``parameters`` (the scenario's ``[controller]`` table) and ``model`` (the
    actuator model: ``ring_mass`` [kg], ``return_stiffness`` [N/m], ``guidance_friction`` [N],
    ``air_gap`` [m], ``bias_current`` [A], ``force_constant`` [N m²/A²]), and ``custom``: the
    scenario's ``[controller.custom]`` table as it is, your controller's own parameters (an
    empty namespace if there are none; set them with ``--set controller.custom.KEY=VALUE``).
    Checks the file's
    frame as the Rust controllers do (no other keys, ``periods`` a whole number ≥ 0, ``dt``
    finite and > 0, ``clearance`` finite and ≥ 0, ``parameters`` and ``model`` tables; ``dt``
    and ``clearance`` as floats) and raises :class:`ParamsError` otherwise; what is inside
    ``parameters`` and ``model`` is the controller's to check."""
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as e:
        raise ParamsError(f"cannot read {path}: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise ParamsError(f"{path}: {e}") from None
    # The keys of ControllerFile and ControllerConfig and no others (deny_unknown_fields).
    unknown = sorted(set(data) - {"periods", "config", "custom"})
    if unknown:
        raise ParamsError(f"{path}: unknown key `{unknown[0]}`")
    periods = data.get("periods")
    if isinstance(periods, bool) or not isinstance(periods, int) or periods < 0:
        raise ParamsError(f"{path}: `periods` = {periods!r}: must be a whole number ≥ 0")
    config = data.get("config")
    if not isinstance(config, dict):
        raise ParamsError(f"{path}: missing table `config`")
    unknown = sorted(set(config) - {"dt", "clearance", "parameters", "model"})
    if unknown:
        raise ParamsError(f"{path}: unknown key `config.{unknown[0]}`")
    for key in ("parameters", "model"):
        if not isinstance(config.get(key), dict):
            raise ParamsError(f"{path}: missing table `config.{key}`")
    for key, rule in (("dt", "a finite number of seconds > 0"), ("clearance", "a finite number of metres ≥ 0")):
        value = config.get(key)
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
            or not (value > 0 if key == "dt" else value >= 0)
        ):
            raise ParamsError(f"{path}: `config.{key}` = {value!r}: must be {rule}")
        config[key] = float(value)
    if not isinstance(data.setdefault("custom", {}), dict):
        raise ParamsError(f"{path}: `custom` must be a table")
    return to_namespace(data)


class Controller:
    """The base class of a controller: override :meth:`step`.

    The constructor receives the parameter file as a namespace (see :func:`load_params`), e.g.
    ``params.periods``, ``params.config.dt``, ``params.config.parameters.f_perm``; it may raise
    :class:`ParamsError` (exit code 2). :meth:`main` runs the whole process::

        class Hold(Controller):
            def step(self, frame):
                return ActuatorCommand(k=frame.k, current_x=0.0, current_y=0.0, phase=Phase.INACTIVE)

        if __name__ == "__main__":
            sys.exit(Hold.main())
    """

    def __init__(self, params: types.SimpleNamespace):
        self.params = params

    def step(self, frame: SensorFrame) -> ActuatorCommand:
        """The command u_k for the sensor frame y_k (docs/protocol.md "Timing").

        ``frame``: ``k``, ``t`` [s], ``rotor_x``, ``rotor_y``, ``ring_x``, ``ring_y`` [m],
        ``encoder_angle`` [rad]. Return an :class:`ActuatorCommand` with ``k = frame.k``,
        ``current_x``, ``current_y`` [A] (finite, |i| ≤ the bias current i0) and ``phase`` (0, 1
        or 2, for the records). The plant applies it from t_{k+1} on, held one period ΔtC.
        Called once per period, in order, k = 0 … periods − 1; keep the state you need on
        ``self``. An exception ends the run (exit code 1).
        """
        raise NotImplementedError("a controller overrides step(frame)")

    @classmethod
    def main(cls, argv: Optional[list[str]] = None) -> int:
        """Parses the command line, reads the parameters, builds the controller and serves the
        run; returns the exit code."""
        return run(cls, argv)


def _peer_timeout(text: str) -> float:
    try:
        return transport.parse_peer_timeout(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _cpu(text: str) -> int:
    try:
        cpu = int(text, 10)
    except ValueError:
        cpu = -1
    if cpu < 0:
        raise argparse.ArgumentTypeError(f"`{text}` is not a core number (0, 1, …)")
    return cpu


def parser(name: str) -> argparse.ArgumentParser:
    """The command line every controller binary takes (``controller::process::ControllerArgs``)."""
    p = argparse.ArgumentParser(prog=name, description="A rubsim controller process (python/README.md).")
    p.add_argument("--service", required=True, help="service prefix of the run (all services are PREFIX/...)")
    p.add_argument("--params", required=True, help="parameter file written by the orchestrator")
    p.add_argument(
        "--wait",
        choices=[m.value for m in transport.WaitMode],
        default="spin",
        help="how to wait for the next sensor frame (default: spin)",
    )
    p.add_argument(
        "--peer-timeout",
        type=_peer_timeout,
        default=5.0,
        metavar="S",
        help="seconds without a frame after which the plant counts as hung (default: 5)",
    )
    p.add_argument("--cpu", type=_cpu, metavar="N", help="pin this process to a CPU core")
    return p


def run(factory: Callable[[types.SimpleNamespace], Controller], argv: Optional[list[str]] = None,
        name: Optional[str] = None) -> int:
    """The common life of a controller process (``controller::process::run``): parse the
    command line, read the parameters, build the controller with ``factory(params)``, pin,
    connect and greet, answer every period with its ``step``, report. Returns the exit code."""
    name = name or os.path.basename(sys.argv[0] or "controller")
    args = parser(name).parse_args(argv)  # exits 2 on bad arguments
    try:
        params = load_params(args.params)
        controller = factory(params)
    except ParamsError as e:
        print(f"{name}: {e}", file=sys.stderr)
        return 2
    if args.cpu is not None:
        transport.pin_to_cpu(args.cpu)
    hello = Hello.for_run(params.config.dt, params.periods)
    timeouts = transport.Timeouts(args.peer_timeout)
    step = controller.step
    current = [0]

    def law(frame: SensorFrame) -> ActuatorCommand:
        current[0] = frame.k
        command = step(frame)
        if type(command) is not ActuatorCommand:
            raise TypeError(f"step() returned {type(command).__name__}, not an ActuatorCommand")
        # NaN or ±∞ never reach the plant: a clip would have turned NaN into +i0 unseen.
        if not (math.isfinite(command.current_x) and math.isfinite(command.current_y)):
            raise ValueError(
                f"step() returned current_x = {command.current_x}, current_y = {command.current_y}: "
                "the currents must be finite"
            )
        return command

    try:
        transport.serve(args.service, transport.WaitMode(args.wait), timeouts, hello, law)
    except transport.TransportError as e:
        print(f"{name}: {e}", file=sys.stderr)
        return 1
    except Exception as e:
        traceback.print_exc()
        print(f"{name}: the controller's step failed at k = {current[0]}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0
