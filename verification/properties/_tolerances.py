"""The tolerances of the properties, each a named constant.

Per step, ``lyapunov`` and ``bounded`` allow ``SAFETY`` times the first-order effect on ``V2``
of the local error the step committed (an estimate, not a bound), plus ``V2``'s own rounding;
(32)'s dissipation integral is bounded below by the trapezoid rule less ``SAFETY`` times its
error bound. The state properties difference along the flow with ``FD_STEP`` and allow
``FD_TOLERANCE`` of the terms they compare plus the differences' own truncation and
``ROUNDING`` error; ``alpha_c1`` compares one-sided quotients ``C1_OFFSET`` away within
``C1_TOLERANCE``. ``barrier``, ``constraint`` and ``convergence`` have none.

Derivation: docs/explanation/tolerances.md.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from controller import Scenario

Array = NDArray[np.float64]

SAFETY = 10.0
FD_STEP = 1e-6
FD_TOLERANCE = 1e-5
ROUNDING = 1e-13
C1_TOLERANCE = 1e-5
C1_OFFSET = 1e-6


def position_size(scenario: Scenario, xd: Array) -> Array:
    """The size of the terms ``z = x - xd`` is computed from, per axis: its rounding scale.

    ``x = base + l1 c1 + l2 c12`` (forward kinematics) is a sum of terms of size
    ``|base_i| + l1 + l2``, so its rounding is ``ROUNDING`` of that, not of ``|x|``, which may be 0.
    """
    robot = scenario.robot
    out: Array = np.abs(np.asarray(robot.base)) + robot.l1 + robot.l2 + np.abs(xd)
    return out
