"""The tolerances of the properties, each with its derivation.

Tolerances, and why:

- ``barrier``, ``constraint``: none. The theorem allows ``|xi|`` arbitrarily close to 1 when
  ``V2(0)`` is large, so only a run that stops at the barrier (the simulator's ``barrier
  reached``: every smaller step crosses it) or a step past it violates them.
- V2 per step (``lyapunov``, ``bounded``): ``SAFETY * sum_i |dV2/dy_i| e_i``, the first-order
  effect on ``V2`` of the local error ``e`` of the step (``Trace.local_error``: on the fast path
  the embedded estimate the step committed, on the reference path what its tolerances allow),
  times ``SAFETY = 10`` because the embedded estimate is an estimate, not a bound (notably where
  ``g`` is only Lipschitz, at ``z = 0``). Only the step's own local error enters: the exact flow
  from the step's start satisfies (32), so the global error committed before it does not. Plus
  twice the rounding of ``V2`` (:func:`v2_rounding`), for the two values a step compares.
- the dissipation ``d = rho + v^T Kv v`` of (32) over a step is integrated by the trapezoid
  rule, less its error bound ``h^3 / 12 max|d''|`` (``d''`` from second divided differences of
  ``d`` over neighbouring steps, times ``SAFETY``): a lower bound of the integral, on steps
  that resolve ``d`` (it changes by at most a factor of 2 over the step, and ``t`` resolves
  the step and its neighbours); on the others (through a bounce, ``rho ~ 1 / (1 - xi^2)``)
  the lower bound ``0`` of the integral of ``d >= 0``.
- ``convergence``: none; Theorem 1 (iv) is not testable on a finite horizon (see
  :func:`convergence`), and the property says so instead of holding.
- state properties: second-order differences in time along the flow with ``h = 1e-6`` s; each
  check allows ``FD_TOLERANCE = 1e-5`` of the size of the terms it compares plus twice the
  differences' own error estimate: truncation ``|D(h) - D(2h)|`` and rounding
  ``ROUNDING |V| / h``, ``ROUNDING = 1e-13`` (a few hundred ulps: ``V`` is computed from the state
  through kinematics, logs and sums). Both matter where the compared rates are tiny next to
  ``V`` itself: near ``z = 0``, or at rest with ``V2`` dominated by ``theta_tilde``.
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
