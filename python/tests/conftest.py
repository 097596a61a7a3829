"""What the Python controllers' tests share: the built rubsim binaries (``RUBSIM_BIN_DIR``,
default ``<repo>/target/release``), runs under a watchdog, the shortened active reference scenario
of tests/cosim.rs (and the extended one), one reference run with the Rust controller, the
two-phase example as a module, and controllers with a fault.

Every process is started with a timeout; every run gets its own service prefix from the
orchestrator (``rubsim run`` makes one per run), so the tests never meet another run's services.
"""

import functools
import importlib.util
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PYTHON_DIR = REPO / "python"
try:
    import rubsim as _installed  # noqa: F401 (installed by python/run-tests)
except ImportError:
    sys.path.insert(0, str(PYTHON_DIR))
EXAMPLES = PYTHON_DIR / "examples"
TWO_PHASE = EXAMPLES / "two_phase.py"
PD_RING_POSITIONER = EXAMPLES / "pd_ring_positioner.py"
ACTIVE = REPO / "scenarios" / "active-500rpm.toml"
#: The active scenario with every extension of the law switched on (docs/controller.md "Extended").
EXTENDED = REPO / "scenarios" / "active-extended-500rpm.toml"
#: The synchronous phase 2 (docs/controller.md "Synchronous phase 2").
SYNCHRONOUS = REPO / "scenarios" / "active-synchronous-500rpm.toml"
BIN_DIR = Path(os.environ.get("RUBSIM_BIN_DIR", REPO / "target" / "release"))

#: The shortened active reference run of tests/cosim.rs: onset at 0.05 s, 6000 periods.
SHORT = ["--set", "unbalance.t_on=0.05", "--set", "timing.t_end=0.6", "--set", "metrics.steady_window=0.2"]
SHORT_PERIODS = 6000
#: A run long enough to be hit by a fault while it goes.
LONG = ["--set", "timing.t_end=60.0"]

#: Wall-time bound of one shortened run (about 1.5 s on 2 cores).
RUN_TIMEOUT = 90


def binary(name: str) -> Path:
    """A built binary of the workspace; fails the test with the fix if it is missing."""
    path = BIN_DIR / name
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo build --workspace --release` (or python/run-tests) first")
    return path


def env() -> dict:
    """The environment of every child: this interpreter first on PATH, so the examples'
    ``#!/usr/bin/env python3`` runs it (with iceoryx2 installed)."""
    e = dict(os.environ)
    e["PATH"] = os.path.dirname(sys.executable) + os.pathsep + e.get("PATH", "")
    return e


def watchdog(proc: subprocess.Popen, timeout: float) -> subprocess.CompletedProcess:
    """Waits for ``proc`` at most ``timeout`` seconds, draining its pipes; a hang is stopped
    (SIGTERM, which `rubsim` passes to both children, then SIGKILL) and fails the test."""
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGTERM)
        try:
            out, err = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
        pytest.fail(f"watchdog: {proc.args!r} did not end within {timeout} s; stderr: {err}")
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def spawn(program, *args) -> subprocess.Popen:
    """Starts ``program args`` with its output piped (for :func:`watchdog`)."""
    return subprocess.Popen(
        [str(program), *map(str, args)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env(),
    )


def rubsim(*args, timeout: float = RUN_TIMEOUT) -> subprocess.CompletedProcess:
    """``rubsim args`` under a watchdog."""
    return watchdog(spawn(binary("rubsim"), *args), timeout)


def run_active(out: Path, *extra, controller=None, scenario=ACTIVE, settings=SHORT) -> subprocess.CompletedProcess:
    """``rubsim run`` of the active reference (shortened) into ``out``, with ``--controller``."""
    args = ["run", scenario, *settings, "--out", out, *extra]
    if controller is not None:
        args += ["--controller", controller]
    return rubsim(*args)


@functools.cache
def two_phase():
    """The two-phase example as a module (its ``DEFAULTS``, ``RULES`` and ``parameters``)."""
    spec = importlib.util.spec_from_file_location("two_phase", TWO_PHASE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def summary(out: Path) -> dict:
    """A run's summary.json."""
    return json.loads((out / "summary.json").read_text())


def verified_records(out: Path) -> int:
    """Every record of the run's sync.log verifies (`rubsim log --csv`); their number."""
    o = rubsim("log", out / "sync.log", "--csv")
    assert o.returncode == 0, f"the log does not verify: {o.stderr}"
    return len(o.stdout.splitlines()) - 1


def faulty_controller(directory: Path, name: str, step_body: str) -> Path:
    """An executable controller ``directory/name``: the two-phase example with ``step`` replaced
    by ``step_body`` (which may call ``super().step(frame)``), run by this interpreter."""
    path = directory / name
    body = textwrap.indent(textwrap.dedent(step_body).strip(), " " * 8)
    path.write_text(
        f"#!{sys.executable}\n"
        "import sys, time\n"
        f"sys.path[:0] = [{str(PYTHON_DIR)!r}, {str(EXAMPLES)!r}]\n"
        "from two_phase import TwoPhase\n\n\n"
        "class Faulty(TwoPhase):\n"
        "    def step(self, frame):\n"
        f"{body}\n\n\n"
        "sys.exit(Faulty.main())\n"
    )
    path.chmod(0o755)
    return path


def rust_controller_with(directory: Path, flag: str) -> Path:
    """``rubsim-controller`` with a hidden fault flag, as tests/support.rs `controller_with`."""
    path = directory / "rust-controller-with-flag.sh"
    path.write_text(f'#!/bin/sh\nexec {binary("rubsim-controller")} {flag} "$@"\n')
    path.chmod(0o755)
    return path


def pids(pattern: str) -> list[int]:
    """The processes whose command line matches ``pattern`` (pgrep -f)."""
    o = subprocess.run(["pgrep", "-f", pattern], capture_output=True, text=True, timeout=10)
    return [int(p) for p in o.stdout.split()]


def wait_for_log(out: Path, size: int, timeout: float = 30.0) -> None:
    """Waits until the run's sync.log holds ``size`` bytes, so a fault hits it mid-run."""
    started = time.monotonic()
    log = out / "sync.log"
    while not (log.is_file() and log.stat().st_size >= size):
        assert time.monotonic() - started < timeout, "the run did not start"
        time.sleep(0.02)


@pytest.fixture(scope="session")
def rust_run(tmp_path_factory) -> Path:
    """The shortened active reference run with the Rust controller (``rubsim-controller``)."""
    out = tmp_path_factory.mktemp("rust") / "run"
    o = run_active(out)
    assert o.returncode == 0, o.stderr
    return out
