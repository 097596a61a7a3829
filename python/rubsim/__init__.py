"""Controllers for the rubsim co-simulation in Python (python/README.md).

A controller subclasses :class:`Controller`, overrides ``step(frame) -> command`` and calls
``sys.exit(MyController.main())``; ``rubsim run SCENARIO --controller my_controller.py`` then
runs it against the plant over the same iceoryx2 shared-memory protocol as the Rust
controllers (docs/protocol.md).
"""

from .controller import Controller, ParamsError, load_params, run
from .protocol import PROTOCOL_VERSION, ActuatorCommand, Hello, Phase, SensorFrame
from .transport import Timeouts, TransportError, WaitMode

__all__ = [
    "PROTOCOL_VERSION",
    "ActuatorCommand",
    "Controller",
    "Hello",
    "ParamsError",
    "Phase",
    "SensorFrame",
    "Timeouts",
    "TransportError",
    "WaitMode",
    "load_params",
    "run",
]
