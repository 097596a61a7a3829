"""Faults of a Python controller, each against what the Rust controller does in its place
(tests/faults.rs, tests/cosim.rs and the hidden `--fault-*` flags of rubsim-controller): a step
that raises, a NaN command, a stale k, a controller that stops answering, a plant that dies or
never comes, SIGTERM, and bad arguments or parameters. Every run has a watchdog and its own
service prefix."""

import os
import re
import signal
import sys
import time

import pytest

from conftest import (
    ACTIVE,
    LONG,
    TWO_PHASE,
    binary,
    faulty_controller,
    pids,
    run_active,
    rust_controller_with,
    spawn,
    summary,
    verified_records,
    wait_for_log,
    watchdog,
)

K = 1234


def normalised(text: str, out, controller_name: str) -> str:
    """An error message with the run directory and the controller's name taken out."""
    return text.replace(str(out), "DIR").replace(controller_name, "CONTROLLER").strip()


def test_a_step_that_raises_fails_the_run_naming_the_controller_and_the_period(tmp_path):
    controller = faulty_controller(
        tmp_path,
        "raises.py",
        f"""
        if frame.k == {K}:
            raise RuntimeError("a deliberate fault")
        return super().step(frame)
        """,
    )
    out = tmp_path / "run"
    o = run_active(out, controller=controller)
    assert o.returncode == 1, o.stderr
    e = o.stderr
    assert f"the controller process exited with code 1 after {K} periods" in e, e
    assert f"raises.py: the controller's step failed at k = {K}: RuntimeError: a deliberate fault" in e, e
    assert f"the plant process then exited with code 1: rubsim-plant: controller: the controller process died (while waiting for period k = {K})" in e, e
    log = (out / "controller.log").read_text()
    assert "Traceback (most recent call last):" in log and 'raise RuntimeError("a deliberate fault")' in log, log
    assert verified_records(out) == K
    assert summary(out)["status"] == "failed"


@pytest.mark.parametrize(
    "fault, rust_flag, step_body, message",
    [
        (
            "nan",
            f"--fault-nan-at {K}",
            f"""
            command = super().step(frame)
            if frame.k == {K}:
                command.current_x = float("nan")
            return command
            """,
            # The Python base class refuses it before it is sent; the Rust controller's reaches
            # the plant, which refuses it: the same period, records and files.
            f"the controller's step failed at k = {K}: ValueError: step() returned current_x = nan",
        ),
        (
            "stale-k",
            f"--fault-stale-k-at {K}",
            f"""
            command = super().step(frame)
            if frame.k == {K}:
                command.k = {K - 1}
            return command
            """,
            f"protocol violation: a message for period k = {K - 1} while waiting for k = {K}",
        ),
    ],
)
def test_a_bad_command_is_refused_as_the_rust_controllers_is(tmp_path, fault, rust_flag, step_body, message):
    rust_out, python_out = tmp_path / "rust", tmp_path / "python"
    rust = run_active(rust_out, controller=rust_controller_with(tmp_path, rust_flag))
    python = run_active(python_out, controller=faulty_controller(tmp_path, f"{fault}.py", step_body))
    assert rust.returncode == python.returncode == 1, (rust.stderr, python.stderr)
    assert message in python.stderr, python.stderr
    if fault == "nan":
        assert f"the controller process sent a bad command at k = {K}: current_x = NaN" in rust.stderr, rust.stderr
    else:
        # Word for word the Rust controller's failure, but for the directory and the controller's name.
        assert normalised(python.stderr, python_out, f"{fault}.py") == normalised(
            rust.stderr, rust_out, "rubsim-controller"
        )
    assert verified_records(python_out) == verified_records(rust_out) == K
    for name in ("sync.log", "timeseries.csv"):
        assert (python_out / name).read_bytes() == (rust_out / name).read_bytes(), name


def test_a_controller_that_stops_answering_is_reported_after_the_peer_timeout(tmp_path):
    controller = faulty_controller(
        tmp_path,
        "hangs.py",
        f"""
        if frame.k == {K}:
            time.sleep(100016)
        return super().step(frame)
        """,
    )
    out = tmp_path / "run"
    started = time.monotonic()
    o = run_active(out, "--peer-timeout", "1", controller=controller)
    print(f"a hung Python controller: the run ended after {time.monotonic() - started:.1f} s")
    assert o.returncode == 1, o.stderr
    e = o.stderr
    # The message quotes the silence it measured: at least the 1 s timeout, more on a busy machine.
    silence = re.search(
        f"the plant process exited with code 1 after {K} periods: rubsim-plant: controller: "
        rf"the controller process sent nothing for (\d+\.\d) s \(while waiting for period k = {K}\): it hangs",
        e,
    )
    assert silence and float(silence.group(1)) >= 1.0, e
    assert "the controller process did not end within 2.0 s and was killed" in e, e
    assert verified_records(out) == K
    assert pids(f"hangs.py.*{out}") == [], "the hung controller outlived the run"


def test_a_controller_reports_a_plant_that_never_comes_as_the_rust_one(tmp_path, rust_run):
    params = rust_run / "controller.toml"
    prefix = f"rubsim-pytest-{os.getpid()}-{time.time_ns()}"
    args = ["--service", prefix, "--params", params, "--peer-timeout", "0.01"]
    started = time.monotonic()
    python = spawn(TWO_PHASE, *args)
    rust = spawn(binary("rubsim-controller"), *[a if a != prefix else prefix + "-rust" for a in args])
    python, rust = watchdog(python, 30), watchdog(rust, 30)
    print(f"no plant: both gave up after {time.monotonic() - started:.1f} s")
    assert python.returncode == rust.returncode == 1, (python.stderr, rust.stderr)
    # The connect timeout is the peer timeout and 5 s; a busy machine may overshoot it a little.
    assert re.fullmatch(r"two_phase\.py: no plant process connected within 5\.\d s", python.stderr.strip()), python.stderr
    assert re.fullmatch(r"rubsim-controller: no plant process connected within 5\.\d s", rust.stderr.strip()), rust.stderr


def _long_run(out, controller):
    """A 60 s run in the background (with the Rust controller if ``controller`` is None)."""
    extra = [] if controller is None else ["--controller", controller]
    return spawn(binary("rubsim"), "run", ACTIVE, *LONG, "--out", out, *extra)


def test_a_plant_that_dies_is_reported_by_the_python_controller(tmp_path):
    out = tmp_path / "run"
    child = _long_run(out, TWO_PHASE)
    wait_for_log(out, 200_000)
    (plant,) = pids(f"rubsim-plant.*{out}")
    os.kill(plant, signal.SIGKILL)
    o = watchdog(child, 20)
    assert o.returncode == 1, o.stderr
    assert "the plant process was killed by signal 9 after " in o.stderr, o.stderr
    log = (out / "controller.log").read_text()
    last = log.splitlines()[-1] if log else ""
    assert re.fullmatch(r"two_phase\.py: the plant process died \(while waiting for period k = \d+\)", last), log
    assert pids(f"two_phase.py.*{out}") == []


def test_sigterm_stops_the_python_controller_as_the_rust_one(tmp_path):
    reports = {}
    for name, controller, pattern in [
        ("rust", None, "rubsim-controller.*{out}"),
        ("python", TWO_PHASE, "two_phase.py.*{out}"),
    ]:
        out = tmp_path / name
        child = _long_run(out, controller)
        wait_for_log(out, 200_000)
        (pid,) = pids(pattern.format(out=out))
        os.kill(pid, signal.SIGTERM)
        o = watchdog(child, 20)
        assert o.returncode == 1, o.stderr
        report = normalised(o.stderr, out, "two_phase.py" if controller else "rubsim-controller")
        reports[name] = re.sub(r"after \d+ periods", "after N periods", re.sub(r"k = \d+", "k = N", report))
    assert "the controller process exited with code 1 after N periods: CONTROLLER: stopped by a signal" in reports["python"]
    assert reports["python"] == reports["rust"]


BAD_PARAMS = {
    "syntax.toml": "periods = 6000\n[config\n",
    "no-periods.toml": "[config]\ndt = 1e-4\n",
    "negative-f_perm.toml": None,  # the reference file with f_perm = -1
    "unknown-key.toml": None,  # the reference file with an unknown parameter
    "unknown-top-key.toml": None,  # … with an unknown key beside `periods`
    "unknown-model-key.toml": None,  # … with an unknown key in the actuator model
}


def test_bad_arguments_and_parameters_exit_2_as_the_rust_controller(tmp_path, rust_run):
    good = (rust_run / "controller.toml").read_text()
    files = {}
    for name, text in BAD_PARAMS.items():
        if name == "negative-f_perm.toml":
            text = good.replace("f_perm = 10.0", "f_perm = -1.0")
        elif name == "unknown-key.toml":
            text = good.replace("f_perm = 10.0", "f_perm = 10.0\nf_prem = 3.0")
        elif name == "unknown-top-key.toml":
            text = "extra = 1\n" + good
        elif name == "unknown-model-key.toml":
            text = good + "coil_inductance = 0.01\n"
        files[name] = tmp_path / name
        files[name].write_text(text)
    params = str(rust_run / "controller.toml")
    base = ["--service", f"rubsim-pytest-{os.getpid()}-{time.time_ns()}"]
    cases = [
        ([], "--service"),
        (base, "--params"),
        ([*base, "--params", params, "--wait", "fast"], "--wait"),
        ([*base, "--params", params, "--peer-timeout", "0"], "0 s: must be between 0.01 and 3600 s"),
        ([*base, "--params", params, "--peer-timeout", "soon"], "`soon` is not a number of seconds"),
        ([*base, "--params", params, "--cpu", "-1"], "--cpu"),
        ([*base, "--params", str(tmp_path / "missing.toml")], "cannot read"),
        ([*base, "--params", str(files["syntax.toml"])], "syntax.toml"),
        ([*base, "--params", str(files["no-periods.toml"])], "`periods`"),
        ([*base, "--params", str(files["negative-f_perm.toml"])], "`controller.f_perm` = -1.0: must be ≥ 0"),
        ([*base, "--params", str(files["unknown-key.toml"])], "`controller.f_prem`: unknown field"),
        ([*base, "--params", str(files["unknown-top-key.toml"])], "unknown key `extra`"),
        ([*base, "--params", str(files["unknown-model-key.toml"])], "coil_inductance"),
    ]
    for args, message in cases:
        python = watchdog(spawn(TWO_PHASE, *args), 30)
        rust = watchdog(spawn(binary("rubsim-controller"), *args), 30)
        assert python.returncode == rust.returncode == 2, (args, python.stderr, rust.stderr)
        assert message in python.stderr, (args, python.stderr)


def test_an_interpreter_without_iceoryx2_is_named(tmp_path):
    """The example under an interpreter that cannot see the venv's packages (python -S)."""
    controller = tmp_path / "bare.py"
    controller.write_text(f"#!{sys.executable} -S\nimport runpy\nrunpy.run_path({str(TWO_PHASE)!r}, run_name='__main__')\n")
    controller.chmod(0o755)
    out = tmp_path / "run"
    o = run_active(out, controller=controller)
    assert o.returncode == 1, o.stderr
    assert "the controller process exited with code 1 after 0 periods" in o.stderr, o.stderr
    assert f"No module named 'iceoryx2' for {sys.executable}: install python/requirements.txt" in o.stderr, o.stderr
