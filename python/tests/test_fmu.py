"""The plant as an FMI 3.0 Co-Simulation FMU, checked by a master we did not write (FMPy,
docs/fmu.md): `rubsim fmu` writes an archive that FMPy's own validation accepts; FMPy drives
it with the commands of a recorded `rubsim run --in-process` and every output equals the run's
records bit for bit (same library, same arithmetic: the FMU's step is `rig.apply` then the
plant steps, as the run loop's period); a bad step size, current or scenario is an Error status
with a logged message naming the value and the rule, never a crash of the host; the FMPy
example closes the PD ring positioner around the FMU, gives the contact force of
`rubsim-ring-positioner` bit for bit and plots it."""

import csv
import subprocess
import sys

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import ACTIVE, EXAMPLES, RUN_TIMEOUT, binary, env, rubsim

sys.path.insert(0, str(EXAMPLES))
import fmu_pd_loop  # noqa: E402

#: A short active run with the unbalance on from the start: the rotor strikes the ring within
#: a few periods and the controller acts, 2000 periods.
FMU_RUN = ["--set", "unbalance.t_on=0.0", "--set", "timing.t_end=0.2", "--set", "metrics.steady_window=0.1"]
OUTPUTS = ("rotor_x", "rotor_y", "ring_x", "ring_y", "encoder_angle", "contact_force", "largest_deflection")
#: Sensor-frame outputs and their columns in `rubsim log --csv`.
FRAME_COLUMNS = {
    "rotor_x": "rotor_x_m",
    "rotor_y": "rotor_y_m",
    "ring_x": "ring_x_m",
    "ring_y": "ring_y_m",
    "encoder_angle": "encoder_angle_rad",
}
FMI_ERROR = 3


@pytest.fixture(scope="module")
def plant_fmu(tmp_path_factory):
    """`rubsim fmu` of the shortened active reference."""
    path = tmp_path_factory.mktemp("fmu") / "plant.fmu"
    o = rubsim("fmu", ACTIVE, *FMU_RUN, "--out", path)
    assert o.returncode == 0, o.stderr
    return path


def test_a_bad_scenario_is_refused_with_the_rule_and_writes_nothing(tmp_path):
    path = tmp_path / "bad.fmu"
    o = rubsim("fmu", ACTIVE, "--set", "ring.clearance=-1.0", "--out", path)
    assert o.returncode == 2, o.stderr
    assert "`ring.clearance` = -1" in o.stderr, o.stderr
    assert not path.exists()


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """The same scenario run in process: its sync log (as CSV) and time series, rows by name."""
    out = tmp_path_factory.mktemp("run") / "run"
    o = rubsim("run", ACTIVE, *FMU_RUN, "--in-process", "--out", out)
    assert o.returncode == 0, o.stderr
    o = rubsim("log", out / "sync.log", "--csv", "--out", out / "sync.csv")
    assert o.returncode == 0, o.stderr
    with open(out / "sync.csv", newline="") as f:
        log = list(csv.DictReader(f))
    with open(out / "timeseries.csv", newline="") as f:
        series = list(csv.DictReader(f))
    return log, series


class Plant:
    """The FMU under FMPy's FMU3Slave, logging on, every message kept."""

    def __init__(self, fmu, instance="plant"):
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []
        self.slave = FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=extract(str(fmu)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance,
        )

        def keep(_env, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self.slave.instantiate(loggingOn=True, logMessage=keep)
        # The trace category would log every call; errors come under logAll.
        self.slave.setDebugLogging(False, ["trace"])

    def initialise(self):
        self.slave.enterInitializationMode(startTime=0.0)
        self.slave.exitInitializationMode()

    def outputs(self):
        return dict(zip(OUTPUTS, self.slave.getFloat64([self.vr[n] for n in OUTPUTS])))

    def step(self, t, h, current):
        self.slave.setFloat64([self.vr["current_x"], self.vr["current_y"]], list(current))
        self.slave.doStep(t, h)

    def errors(self):
        return [m for status, _, m in self.messages if status == FMI_ERROR]

    def free(self):
        self.slave.freeInstance()


def bits(x: float) -> str:
    return float(x).hex()


def test_fmpy_validation_finds_no_problem(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []
    md = read_model_description(str(plant_fmu))
    assert md.fmiVersion.startswith("3.0") and md.coSimulation.modelIdentifier == "rubsim_plant_fmu"
    causality = {v.name: v.causality for v in md.modelVariables}
    assert causality["scenario"] == "structuralParameter"
    assert [n for n, c in causality.items() if c == "input"] == ["current_x", "current_y"]
    assert sorted(n for n, c in causality.items() if c == "output") == sorted(OUTPUTS)


def test_the_fmu_driven_by_the_logged_commands_reproduces_the_run_bit_for_bit(plant_fmu, recorded):
    log, series = recorded
    assert len(log) == len(series) == 2000
    plant = Plant(plant_fmu)
    dt = float(plant.md.defaultExperiment.stepSize)
    assert bits(dt) == bits(float(log[1]["t_s"]))
    plant.initialise()
    differences = []
    previous = (0.0, 0.0)  # u_{-1}: the run loop's first period holds zero currents
    for k, (record, row) in enumerate(zip(log, series)):
        y = plant.outputs()
        expected = {name: record[column] for name, column in FRAME_COLUMNS.items()}
        expected["largest_deflection"] = row["shaft_max_deflection_m"]
        if k > 0:  # F_k over the last step is the previous row's contact force
            expected["contact_force"] = series[k - 1]["contact_force_n"]
        differences += [f"k={k} {n}: {y[n]!r} against {v}" for n, v in expected.items() if bits(y[n]) != bits(v)]
        # Synchronisation B of the run loop: u_{k-1} is held over [t_k, t_{k+1}].
        plant.step(k * dt, dt, previous)
        previous = (float(record["command_x_a"]), float(record["command_y_a"]))
    assert plant.errors() == []
    plant.free()
    assert differences == [], f"{len(differences)} differences, first: {differences[:5]}"
    # The comparison covered the non-smooth part: contact and the controller's currents.
    assert sum(float(r["contact_force_n"]) > 0.0 for r in series) > 100
    assert any(float(r["command_x_a"]) != 0.0 for r in log)


def test_a_bad_step_current_or_scenario_is_an_error_status_with_the_rule(plant_fmu):
    plant = Plant(plant_fmu)
    plant.initialise()
    with pytest.raises(FMICallException) as e:
        plant.step(0.0, 1.5e-5, (0.0, 0.0))
    assert e.value.status == FMI_ERROR
    assert any(
        "communicationStepSize = 0.000015: must be a whole multiple (≥ 1) of the plant step timing.dt_plant" in m
        for m in plant.errors()
    ), plant.messages
    with pytest.raises(FMICallException):
        plant.step(0.0, 1e-4, (2.0, 0.0))
    assert any("current_x = 2: must be finite with |i| ≤ 1 A" in m for m in plant.errors()), plant.messages
    # A refused step leaves the plant as it was: a right one goes on from t = 0.
    plant.step(0.0, 1e-4, (0.0, 0.0))
    plant.free()

    bad = Plant(plant_fmu, "bad-scenario")
    bad.slave.setString([bad.vr["scenario"]], ['mode = "active"\n[ring]\nclearance = -1.0\n'])
    with pytest.raises(FMICallException) as e:
        bad.initialise()
    assert e.value.status == FMI_ERROR
    assert any("`ring.clearance` = -1" in m for m in bad.errors()), bad.messages
    # The failed initialisation leaves no plant: a step is refused, not a crash.
    with pytest.raises(FMICallException):
        bad.step(0.0, 1e-4, (0.0, 0.0))
    assert any("no plant" in m for m in bad.errors()), bad.messages
    bad.free()


def test_the_pd_loop_around_the_fmu_is_rubsim_ring_positioner_bit_for_bit(plant_fmu, tmp_path):
    """The example's loop keeps the co-simulation's timing, so FMPy with the Python positioner
    gives the contact force of `rubsim run --controller rubsim-ring-positioner`."""
    out = tmp_path / "pd"
    o = rubsim("run", ACTIVE, *FMU_RUN, "--controller", binary("rubsim-ring-positioner"), "--out", out)
    assert o.returncode == 0, o.stderr
    with open(out / "timeseries.csv", newline="") as f:
        expected = [r["contact_force_n"] for r in csv.DictReader(f)]
    _, forces, _ = fmu_pd_loop.run(str(plant_fmu), 0.2)
    assert len(forces) == len(expected) == 2000
    differences = [k for k, (a, b) in enumerate(zip(forces, expected)) if bits(a) != bits(b)]
    assert differences == [], f"{len(differences)} periods differ, first k = {differences[0]}"
    assert max(forces) > 0.0


def test_the_pd_loop_example_plots_the_contact_force(plant_fmu, tmp_path):
    png = tmp_path / "fk.png"
    o = subprocess.run(
        [sys.executable, EXAMPLES / "fmu_pd_loop.py", plant_fmu, png, "--t-end", "0.05"],
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT,
        env=env(),
    )
    assert o.returncode == 0, o.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "500 periods" in o.stdout, o.stdout


def test_fmpy_simulate_fmu_gives_the_run_s_contact_force_and_ends_with_a_short_step(tmp_path):
    """FMPy's own driver (`simulate_fmu`) passes h = next − time, a rounding off ΔtC: F_k
    differed from `rubsim run` in 68 937 of 79 999 rows (by up to 2.6e-9 N) while it divided by
    h; it divides by the steps taken now, to the bit. A last step shorter than ΔtS (OMSimulator
    ends with one of 5.3e-12 s) takes no plant step and is no error (issue 32, item 6)."""
    from fmpy import simulate_fmu

    passive = ACTIVE.parent / "passive-500rpm.toml"
    fmu = tmp_path / "passive.fmu"
    o = rubsim("fmu", passive, *FMU_RUN, "--out", fmu)
    assert o.returncode == 0, o.stderr
    out = tmp_path / "run"
    o = rubsim("run", passive, *FMU_RUN, "--out", out)
    assert o.returncode == 0, o.stderr
    with open(out / "timeseries.csv", newline="") as f:
        series = list(csv.DictReader(f))
    dt = float(read_model_description(str(fmu)).defaultExperiment.stepSize)
    result = simulate_fmu(str(fmu), step_size=dt, output_interval=dt, output=["contact_force"])
    assert len(result) == len(series) + 1, len(result)
    # The output at t_{k+1} is F_k over [t_k, t_{k+1}], row k's contact force.
    differing = [k for k, row in enumerate(series) if bits(result["contact_force"][k + 1]) != bits(row["contact_force_n"])]
    assert differing == [], f"{len(differing)} of {len(series)} rows differ, first k = {differing[:5]}"
    assert sum(float(r["contact_force_n"]) > 0.0 for r in series) > 100
    plant = Plant(fmu)
    plant.initialise()
    for k in range(3):
        plant.step(k * dt, dt, (0.0, 0.0))
    before = plant.outputs()
    plant.step(3 * dt, 5.3e-12, (0.0, 0.0))
    assert plant.errors() == [] and plant.outputs() == before
    plant.free()


#: Calls the FMU's C API with NULL arguments (argv: the unpacked archive, its token); prints one
#: line per case. A child process, so that a crash is a failed test, not the end of pytest.
NULL_CALLS = r"""
import ctypes, sys
from pathlib import Path
unzipped, token = Path(sys.argv[1]), sys.argv[2].encode()
lib = ctypes.CDLL(str(next((unzipped / "binaries" / "x86_64-linux").glob("*.so"))))
inst = lib.fmi3InstantiateCoSimulation
inst.restype = ctypes.c_void_p
inst.argtypes = [ctypes.c_char_p] * 3 + [ctypes.c_bool] * 4 + [ctypes.c_void_p, ctypes.c_size_t] + [ctypes.c_void_p] * 3
lib.fmi3EnterInitializationMode.argtypes = [ctypes.c_void_p, ctypes.c_bool, ctypes.c_double, ctypes.c_double, ctypes.c_bool, ctypes.c_double]
lib.fmi3ExitInitializationMode.argtypes = [ctypes.c_void_p]
lib.fmi3SetDebugLogging.argtypes = [ctypes.c_void_p, ctypes.c_bool, ctypes.c_size_t, ctypes.c_void_p]
lib.fmi3FreeInstance.argtypes = [ctypes.c_void_p]
resources = str(unzipped / "resources").encode()
def make(name, tok, res):
    return inst(name, tok, res, False, True, False, False, None, 0, None, None, None)
print("name", make(None, token, resources))
print("token", make(b"plant", None, resources))
for label, res in (("resources", resources), ("no-resources", None)):
    i = make(b"plant", token, res)
    print(label, "instance", i is not None)
    print(label, "logging", lib.fmi3SetDebugLogging(i, True, 0, None))
    print(label, "enter", lib.fmi3EnterInitializationMode(i, False, 0.0, 0.0, False, 0.0))
    print(label, "exit", lib.fmi3ExitInitializationMode(i))
    lib.fmi3FreeInstance(i)
"""


def test_null_arguments_are_refused_or_defaulted_never_a_crash(plant_fmu, tmp_path):
    """fmi-export 0.3.0 dereferenced a NULL instanceName (a segfault of the master) and a NULL
    resourcePath, which FMI 3.0 allows (vendor/fmi-export/PATCHED.md). Now a NULL name or
    token gives no instance; without a resourcePath the instance is made and its
    initialisation is an Error naming the rule, since resources/scenario.toml cannot be found."""
    unzipped = extract(str(plant_fmu), unzipdir=str(tmp_path / "unzipped"))
    token = read_model_description(str(plant_fmu)).guid
    o = subprocess.run([sys.executable, "-c", NULL_CALLS, unzipped, token], capture_output=True, text=True, timeout=60)
    assert o.returncode == 0, (o.returncode, o.stdout, o.stderr)
    lines = dict(line.rsplit(" ", 1) for line in o.stdout.splitlines())
    assert lines["name"] == "None" and lines["token"] == "None", o.stdout
    assert "instanceName and instantiationToken must not be NULL" in o.stderr, o.stderr
    assert lines["resources instance"] == "True" and lines["resources exit"] == "0", o.stdout
    assert lines["resources logging"] == "0", o.stdout
    assert lines["no-resources instance"] == "True" and lines["no-resources logging"] == "0", o.stdout
    assert lines["no-resources exit"] == str(FMI_ERROR), o.stdout
    assert "resourcePath = NULL: without it resources/scenario.toml cannot be found" in o.stderr, o.stderr
