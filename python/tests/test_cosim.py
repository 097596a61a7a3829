"""The Python controllers against the plant end to end: `rubsim run --controller` with the
two-phase example reproduces the Rust controller's run (metrics, then sync.log and
timeseries.csv bit for bit: the arithmetic is the Rust one in the same order), in every wait
mode, and on the extended scenario with every extension of the law at work; replay of the Rust
run's log against it finds no divergence (and finds a changed parameter); the PD positioner
reproduces rubsim-ring-positioner; a controller that prints every period does not stall; no
service is left in shared memory."""

import csv
import math
import sys
import time
import tomllib
from pathlib import Path

import iceoryx2 as iox2
import pytest

from conftest import (
    EXTENDED,
    PD_RING_POSITIONER,
    SHORT,
    SHORT_PERIODS,
    SYNCHRONOUS,
    TWO_PHASE,
    binary,
    faulty_controller,
    rubsim,
    run_active,
    summary,
    two_phase,
    verified_records,
)

#: Summary keys that differ between any two runs: wall-clock figures and the service prefix.
VOLATILE = {"performance", "transport"}


def leaves(value, path=""):
    """Every leaf of a JSON value with its dotted path."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from leaves(v, f"{path}.{i}")
    else:
        yield path, value


def metric_differences(a: dict, b: dict, rel: float = 1e-9) -> list[str]:
    """Summary leaves that differ: numbers by more than ``rel`` relative, others at all."""
    la = dict(leaves({k: v for k, v in a.items() if k not in VOLATILE}))
    lb = dict(leaves({k: v for k, v in b.items() if k not in VOLATILE}))
    out = [f"{k}: only in one summary" for k in sorted(set(la) ^ set(lb))]
    for k in sorted(set(la) & set(lb)):
        x, y = la[k], lb[k]
        numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (x, y))
        if numbers and not math.isclose(x, y, rel_tol=rel, abs_tol=0.0):
            out.append(f"{k}: {x!r} against {y!r}")
        elif not numbers and x != y:
            out.append(f"{k}: {x!r} against {y!r}")
    return out


def same_files(a, b, names=("sync.log", "timeseries.csv")) -> list[str]:
    return [n for n in names if (a / n).read_bytes() != (b / n).read_bytes()]


def test_the_python_two_phase_controller_reproduces_the_rust_one(rust_run, tmp_path):
    out = tmp_path / "python"
    o = run_active(out, controller=TWO_PHASE)
    assert o.returncode == 0, o.stderr
    rust, python = summary(rust_run), summary(out)
    assert python["status"] == "ok" and python["transport"].startswith("two-process rubsim-")
    # The metrics first (within 1e-9 relative), then the records bit for bit.
    assert metric_differences(rust, python) == []
    assert same_files(rust_run, out) == []
    assert verified_records(out) == SHORT_PERIODS
    assert (out / "controller.log").read_text() == ""


def test_every_wait_mode_gives_the_same_run(rust_run, tmp_path):
    for wait in ("spin", "block"):  # hybrid is the default, above
        out = tmp_path / wait
        o = run_active(out, "--wait", wait, controller=TWO_PHASE)
        assert o.returncode == 0, f"{wait}: {o.stderr}"
        assert same_files(rust_run, out) == [], wait


def test_a_changed_parameter_changes_the_run(rust_run, tmp_path):
    """The comparison above can fail: f_perm 10 → 10.5 N gives another run."""
    out = tmp_path / "changed"
    o = run_active(out, "--set", "controller.f_perm=10.5", controller=TWO_PHASE)
    assert o.returncode == 0, o.stderr
    assert same_files(rust_run, out) == ["sync.log", "timeseries.csv"]
    assert any(d.startswith("contact.") for d in metric_differences(summary(rust_run), summary(out)))


#: The extensions of the paper's law (docs/controller.md "Extended"), each a [controller] key
#: whose default switches it off.
EXTENSIONS = ("orbit_stiffness", "contact_ramp", "soft_stop_kp", "prediction_periods", "friction_at_rest")


def toml_value(value) -> str:
    """A Python value as a TOML value for ``--set``."""
    return str(value).lower() if isinstance(value, bool) else repr(value)


@pytest.mark.parametrize(
    "settings, at_work",
    [
        # The extended scenario shortened as the reference: contact at 66 ms, then phase 2 for
        # 0.53 s; its ring stays within 0.4 mm, short of the soft stop at 0.6 mm …
        ([], set(EXTENSIONS) - {"soft_stop_kp"}),
        # … which starts at 0.2 mm here, inside the ring's travel.
        (["--set", "controller.soft_stop_start=2e-4"], set(EXTENSIONS)),
    ],
    ids=["as-shipped", "soft-stop-reached"],
)
def test_the_python_controller_reproduces_the_rust_one_on_the_extended_scenario(tmp_path, settings, at_work):
    """The branches the reference scenario leaves off (orbit stiffness, contact ramp, soft stop,
    prediction, friction at rest): the Rust and the Python controller on the extended scenario,
    shortened as the reference, give the same sync.log and timeseries.csv bit for bit. The run
    reaches phase 2 with contact long enough for the force ramp to end, and each extension
    shapes its commands: the Rust log replayed with that extension switched off diverges."""
    rust, python = tmp_path / "rust", tmp_path / "python"
    for out, controller in ((rust, None), (python, TWO_PHASE)):
        o = run_active(out, controller=controller, scenario=EXTENDED, settings=[*SHORT, *settings])
        assert o.returncode == 0, o.stderr
        assert summary(out)["status"] == "ok"
    assert summary(python)["transport"].startswith("two-process rubsim-")
    assert metric_differences(summary(rust), summary(python)) == []
    assert same_files(rust, python) == []
    assert verified_records(python) == SHORT_PERIODS
    # Phase 2 with contact, beyond the ramp: the extensions of phase 2 are reached.
    with open(python / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    phases = [int(row["phase"]) for row in rows]
    assert phases == sorted(phases) and set(phases) == {0, 1, 2}, "activation, approach, contact, latched"
    contact = [row for row in rows if row["phase"] == "2"]
    scenario = tomllib.loads((python / "scenario.toml").read_text())
    ramp = scenario["controller"]["contact_ramp"]
    assert ramp > 0.0 and len(contact) * scenario["timing"]["dt_controller"] > 10 * ramp, "the ramp ends"
    assert sum(float(row["contact_force_n"]) > 0.0 for row in contact) > 0.9 * len(contact), "in contact"
    # Each extension at work: switched off (its default), the commands differ.
    defaults = two_phase().DEFAULTS
    changed = set()
    for key in EXTENSIONS:
        o = rubsim("replay", rust / "sync.log", "--in-process", "--set", f"controller.{key}={toml_value(defaults[key])}")
        assert o.returncode in (0, 1), f"{key}: {o.stderr}"
        if o.returncode == 1:
            assert "first divergence at k = " in o.stderr, f"{key}: {o.stderr}"
            changed.add(key)
    assert changed == at_work


def test_the_python_controller_reproduces_the_rust_one_on_the_synchronous_scenario(tmp_path):
    """The synchronous phase 2: the Rust and the Python controller give the same sync.log and
    timeseries.csv bit for bit on the synchronous scenario, shortened as the reference, which
    reaches phase 2 and there pushes the rotor across the centre."""
    rust, python = tmp_path / "rust", tmp_path / "python"
    for out, controller in ((rust, None), (python, TWO_PHASE)):
        o = run_active(out, controller=controller, scenario=SYNCHRONOUS)
        assert o.returncode == 0, o.stderr
        assert summary(out)["status"] == "ok"
    assert metric_differences(summary(rust), summary(python)) == []
    assert same_files(rust, python) == []
    with open(python / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    contact = [row for row in rows if row["phase"] == "2"]
    assert len(contact) > 1000, "phase 2 is reached"
    # Over the last 0.1 s the ring stands against the unbalance, whose direction the encoder
    # gives (phase 0), and holds the aux disc beyond the centre: no passive mount can.
    def along_unbalance(row, x, y):
        phi = float(row["encoder_angle_rad"])
        return float(row[x]) * math.cos(phi) + float(row[y]) * math.sin(phi)

    last = rows[-1000:]
    assert sum(along_unbalance(r, "ring_x_m", "ring_y_m") for r in last) < 0.0, "the ring crosses the centre"
    assert sum(along_unbalance(r, "rotor_x_m", "rotor_y_m") for r in last) < 0.0, "the rotor is pushed past it"


def test_replay_of_the_rust_log_against_the_python_controller_agrees(rust_run):
    log = rust_run / "sync.log"
    same = rubsim("replay", log, "--controller", TWO_PHASE)
    assert same.returncode == 0, same.stderr
    assert f"no divergence in {SHORT_PERIODS} records" in same.stdout
    changed = rubsim("replay", log, "--controller", TWO_PHASE, "--set", "controller.f_perm=10.5")
    assert changed.returncode == 1, changed.stderr
    assert "first divergence at k = " in changed.stderr and "field `current_" in changed.stderr


def test_the_pd_ring_positioner_reproduces_rubsim_ring_positioner(tmp_path):
    rust, python = tmp_path / "rust", tmp_path / "python"
    o = run_active(rust, controller=binary("rubsim-ring-positioner"))
    assert o.returncode == 0, o.stderr
    o = run_active(python, controller=PD_RING_POSITIONER)
    assert o.returncode == 0, o.stderr
    assert same_files(rust, python) == []
    csv = (python / "timeseries.csv").read_text().splitlines()
    phase = csv[0].split(",").index("phase")
    command_x = csv[0].split(",").index("command_x_a")
    assert all(row.split(",")[phase] == "0" for row in csv[1:])
    assert any(row.split(",")[command_x] not in ("0", "-0") for row in csv[1:])


def test_a_controller_that_prints_every_period_does_not_stall(rust_run, tmp_path):
    chatty = faulty_controller(
        tmp_path,
        "chatty.py",
        """
        command = super().step(frame)
        print(f"k = {frame.k}: i = ({command.current_x!r}, {command.current_y!r})")
        print(f"k = {frame.k}: r_r = ({frame.rotor_x!r}, {frame.rotor_y!r}), r_a = ({frame.ring_x!r}, {frame.ring_y!r})",
              file=sys.stderr)
        return command
        """,
    )
    out = tmp_path / "run"
    started = time.monotonic()
    o = run_active(out, controller=chatty)
    print(f"a chatty controller: {time.monotonic() - started:.2f} s")
    assert o.returncode == 0, o.stderr
    log = (out / "controller.log").read_text().splitlines()
    assert len(log) == SHORT_PERIODS and log[-1].startswith(f"k = {SHORT_PERIODS - 1}: r_r = ")
    assert (out / "controller.log").stat().st_size > 64 * 1024, "more than a pipe's buffer"
    assert same_files(rust_run, out) == []


def services_under(prefix: str) -> list[str]:
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    names = [d.name().to_string() for d in iox2.Service.list(iox2.config.global_config(), iox2.ServiceType.Ipc)]
    return sorted(n for n in names if n.startswith(prefix + "/"))


def test_no_service_is_left_behind(tmp_path):
    # The listing sees a live service (so the check below can fail).
    prefix = f"rubsim-pytest-{time.time_ns()}"
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    service = node.service_builder(iox2.ServiceName.new(f"{prefix}/probe")).event().open_or_create()
    assert services_under(prefix) == [f"{prefix}/probe"]
    del service, node
    assert services_under(prefix) == []
    for name, controller, code in [("ok", TWO_PHASE, 0), ("raises", None, 1)]:
        if controller is None:
            controller = faulty_controller(tmp_path, "raises.py", "raise RuntimeError('at once')")
        out = tmp_path / name
        o = run_active(out, controller=controller)
        assert o.returncode == code, o.stderr
        run_prefix = summary(out)["transport"].removeprefix("two-process ")
        assert run_prefix.startswith("rubsim-")
        assert services_under(run_prefix) == [], name


def test_the_example_runs_without_the_package_installed(rust_run, tmp_path):
    """Under an interpreter that sees iceoryx2 but no installed rubsim (python -S and a path
    holding only iceoryx2 and flatbuffers), the example imports the package from python/."""
    import flatbuffers

    site = tmp_path / "site"
    site.mkdir()
    for module in (iox2, flatbuffers):
        package = Path(module.__file__).parent
        (site / package.name).symlink_to(package)
    wrapper = tmp_path / "bare.py"
    wrapper.write_text(
        f"#!{sys.executable} -S\n"
        "import runpy, sys\n"
        f"sys.path.insert(0, {str(site)!r})\n"
        "try:\n"
        f"    runpy.run_path({str(TWO_PHASE)!r}, run_name='__main__')\n"
        "finally:\n"
        "    print('rubsim from', sys.modules['rubsim'].__file__, file=sys.stderr)\n"
    )
    wrapper.chmod(0o755)
    out = tmp_path / "run"
    o = run_active(out, controller=wrapper)
    assert o.returncode == 0, o.stderr
    log = (out / "controller.log").read_text()
    assert log.startswith("rubsim from "), log
    assert Path(log.removeprefix("rubsim from ").strip()).resolve() == TWO_PHASE.parent.parent / "rubsim" / "__init__.py"
    assert same_files(rust_run, out) == []
