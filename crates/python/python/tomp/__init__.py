"""tomp: time-optimal, torque-limited motion for industrial robot arms, learned.

The Python face of the tomp Rust workspace (PyO3 bindings, numpy in and out):

- ``tomp.Robot``: rigid-body model from URDF (limits, payload, rnea, crba, aba,
  forward kinematics, inverse kinematics: analytic OPW and UR, numeric).
- ``tomp.optimal``: one time-optimal, torque-limited motion (the ground truth).
- ``tomp.Planner``: the learned planner of a model file (``plan``, ``plan_batch``).
- ``tomp.dmp3``: the DMP3 trajectory codec, usable without a robot.
- the ``tomp`` command (installed with the package; ``tomp --help``): the same
  command line as the Rust binary.

Errors: ``ValueError`` for bad input, ``OSError`` (``FileNotFoundError``, ...)
for files, ``tomp.PlanningError`` (a ``RuntimeError``) when a valid query has no
admissible trajectory; the message is always the Rust one.
"""

from . import dmp3
from ._tomp import (
    OptimalResult,
    Payload,
    PlanningError,
    PlanOutput,
    Planner,
    Robot,
    Trajectory,
    __version__,
    optimal,
)

__all__ = [
    "OptimalResult",
    "Payload",
    "PlanOutput",
    "Planner",
    "PlanningError",
    "Robot",
    "Trajectory",
    "__version__",
    "dmp3",
    "optimal",
]
