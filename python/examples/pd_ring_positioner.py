#!/usr/bin/env python3
"""A plain PD ring positioner in Python, a port of rubsim-ring-positioner
(controller/src/positioner.rs): it holds the ring at the centre with the two-phase controller's
ring loop and never looks at the rotor, so the active ring behaves like a controlled, centred,
soft ring (docs/controller.md "Ring position loop").

Per axis: a = k_p (0 − x) + k_d (0 − ẋ) with ẋ the backward difference over ΔtC, the desired
force F = m_a a + k_c x + F_fric tanh(ẋ/v), and the current from the exact inverse of the magnet
law, limited to ±i0 (the ring loop and the actuator model of two_phase.py, configured by the
same [controller] table).

    rubsim run scenarios/active-500rpm.toml --controller python/examples/pd_ring_positioner.py --out out/pd
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # two_phase.py beside this file
from two_phase import model_from, parameters, ring_loop  # noqa: E402 (also makes `rubsim` importable)

from rubsim import ActuatorCommand, Controller, Phase  # noqa: E402


class RingPositioner(Controller):
    """Holds the ring at ``target`` = (0, 0) [m]."""

    target = (0.0, 0.0)

    def __init__(self, params):
        super().__init__(params)
        p = parameters(getattr(params.config, "parameters", None))
        self.model = model_from(params.config.model)
        self.dt = params.config.dt
        self.ring_loop = ring_loop(p)
        self.previous_ring = None  # the previous frame's ring position r_a [m]

    def step(self, frame):
        ring = (frame.ring_x, frame.ring_y)
        prev = self.previous_ring if self.previous_ring is not None else ring
        vx, vy = (ring[0] - prev[0]) / self.dt, (ring[1] - prev[1]) / self.dt
        self.previous_ring = ring
        _, current_x, _ = self.ring_loop.axis(self.model, self.dt, self.target[0], 0.0, ring[0], vx)
        _, current_y, _ = self.ring_loop.axis(self.model, self.dt, self.target[1], 0.0, ring[1], vy)
        return ActuatorCommand(k=frame.k, current_x=current_x, current_y=current_y, phase=Phase.INACTIVE)


if __name__ == "__main__":
    sys.exit(RingPositioner.main())
