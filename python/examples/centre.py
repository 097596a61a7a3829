#!/usr/bin/env python3
import sys
from rubsim import ActuatorCommand, Controller, ParamsError, Phase


class Centre(Controller):
    """Holds the ring at the centre with a PD law on its offset: a soft, damped mount."""

    def __init__(self, params):
        super().__init__(params)
        # The gains, or the scenario's `controller.custom.kp` and `.kd` if it sets them.
        self.kp = getattr(params.custom, "kp", 200.0)     # [A/m]: 2e5 N/m at 1000 N/A
        self.kd = getattr(params.custom, "kd", 1.0)       # [A s/m]: 1000 N s/m
        self.dt = params.config.dt                        # ΔtC [s]
        self.i0 = params.config.model.bias_current        # [A]
        if self.i0 <= 0:
            raise ParamsError("config.model.bias_current must be > 0")   # exit code 2
        self.last = None

    def step(self, frame):
        x, y = frame.ring_x, frame.ring_y
        vx, vy = (0.0, 0.0) if self.last is None else ((x - self.last[0]) / self.dt, (y - self.last[1]) / self.dt)
        self.last = (x, y)
        clip = lambda i: max(-self.i0, min(self.i0, i))
        return ActuatorCommand(k=frame.k, current_x=clip(-self.kp * x - self.kd * vx),
                               current_y=clip(-self.kp * y - self.kd * vy), phase=Phase.INACTIVE)


if __name__ == "__main__":
    sys.exit(Centre.main())
