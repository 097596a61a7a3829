#!/usr/bin/env python3
"""A control loop of your own around the plant FMU (docs/fmu.md), with FMPy as the master: the
PD ring positioner of pd_ring_positioner.py (the two-phase controller's ring loop, same law and
gains from the scenario's [controller] table) holds the ring at the centre, and the mean contact
force F_k over each step is plotted against time.

The loop keeps the co-simulation's timing (docs/protocol.md): at t_k the positioner reads the
outputs y_k and computes u_k, which the plant holds over [t_{k+1}, t_{k+2}]; so before the step
from t_k the inputs are set to u_{k-1}. One communication step is one controller period ΔtC.

    rubsim fmu scenarios/active-500rpm.toml --out plant.fmu
    python python/examples/fmu_pd_loop.py plant.fmu fk.png [--t-end 0.5]
"""

import argparse
import os
import sys
import time
import tomllib
from types import SimpleNamespace

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # two_phase.py beside this file
from two_phase import ActuatorModel, parameters, ring_loop  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")  # a file, no display
import matplotlib.pyplot as plt  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402


def load_scenario(unzipped: str) -> dict:
    """The scenario the FMU runs: its resources/scenario.toml (`rubsim fmu` resolves it)."""
    with open(os.path.join(unzipped, "resources", "scenario.toml"), "rb") as f:
        return tomllib.load(f)


def actuator_model(s: dict) -> ActuatorModel:
    """The nominal actuator and ring values the positioner is designed on (the plant's own)."""
    a = s["actuator"]
    return ActuatorModel(
        ring_mass=s["ring"]["mass"],
        return_stiffness=a["return_stiffness"],
        guidance_friction=a["guidance_friction"],
        air_gap=a["air_gap"],
        bias_current=a["bias_current"],
        force_constant=a["force_constant"],
    )


def run(fmu: str, t_end: float):
    """Simulates ``t_end`` [s] of the FMU under the PD positioner; (t [s], F_k [N], wall [s])."""
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(fmu)
    s = load_scenario(unzipped)
    model = actuator_model(s)
    loop = ring_loop(parameters(SimpleNamespace(**s.get("controller", {}))))
    dt = s["timing"]["dt_controller"]
    periods = round(t_end / dt)

    plant = FMU3Slave(
        guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plant"
    )
    plant.instantiate()
    plant.enterInitializationMode(startTime=0.0)
    plant.exitInitializationMode()
    ring_vr = [vr["ring_x"], vr["ring_y"]]
    inputs = [vr["current_x"], vr["current_y"]]
    force_vr = [vr["contact_force"]]

    times, forces = [], []
    command = [0.0, 0.0]  # u_{-1}
    previous_ring = None
    started = time.perf_counter()
    for k in range(periods):
        ring = plant.getFloat64(ring_vr)
        prev = previous_ring if previous_ring is not None else ring
        velocity = [(ring[i] - prev[i]) / dt for i in range(2)]
        previous_ring = ring
        # u_k from y_k: the ring loop per axis, target the centre at rest.
        u = [loop.axis(model, dt, 0.0, 0.0, ring[i], velocity[i])[1] for i in range(2)]
        plant.setFloat64(inputs, command)  # u_{k-1} held over [t_k, t_{k+1}]
        plant.doStep(k * dt, dt)
        command = u
        times.append((k + 1) * dt)
        forces.append(plant.getFloat64(force_vr)[0])
    wall = time.perf_counter() - started
    plant.terminate()
    plant.freeInstance()
    return times, forces, wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fmu", help="the plant FMU (rubsim fmu SCENARIO --out plant.fmu)")
    parser.add_argument("png", help="where to draw F_k over time")
    parser.add_argument("--t-end", type=float, default=0.5, help="simulated time [s] (default 0.5)")
    args = parser.parse_args()
    if not args.t_end > 0.0:
        parser.error(f"--t-end = {args.t_end}: must be a number > 0")

    times, forces, wall = run(args.fmu, args.t_end)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(times, forces, linewidth=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("F_k [N]")
    ax.set_title("Contact force, PD ring positioner around the plant FMU")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.png, dpi=120)
    simulated = times[-1] if times else 0.0
    print(
        f"{len(times)} periods, peak F_k = {max(forces, default=0.0):.1f} N, "
        f"real-time factor {simulated / wall:.2f} (simulated/wall, as summary.json) -> {args.png}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
