"""The fast path of one scenario: its compiled kernel and packed arrays, behind one object.

Every use of the fast path outside this package goes through a :class:`FastPath`, so that a
kernel never meets another scenario's arrays and no caller flattens a scenario itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controller import Scenario
from verification.fastpath import _dop853, _kernel
from verification.fastpath._generated import dop853_of, kernel_of

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class FastPath:
    """One scenario's compiled closed loop: the kernel, the re-check's DOP853 and the arrays.

    ``kernel`` is the built-in kernel or a plug-in design's own compiled module, ``packed`` the
    scenario flattened for it (``params, reference, kind, constraint``). Each method is the
    kernel function of the same name with the arrays filled in.
    """

    scenario: Scenario
    kernel: ModuleType
    packed: tuple[Array, Array, int, Array]

    def rhs(self, t: float, y: Array, dy: Array) -> int:
        """The field at one state in the joint coordinates, as a status."""
        return int(self.kernel.rhs(t, y, *self.packed, dy))

    def rescaled(self, y: Array, dy: Array) -> int:
        """The field against the rescaled time at one state ``[t, u, qdot, theta_hat]``."""
        return int(self.kernel.rescaled(y, *self.packed, dy))

    def signals_along(self, t: Array, y: Array, coordinates: int = _kernel.JOINT) -> Array:
        """The signals (:data:`SIGNALS`) at every state, one row each."""
        rows: Array = self.kernel.signals_along(t, y, *self.packed, coordinates)
        return rows

    def to_gap(self, t: float, y: Array, out: Array) -> None:
        """``y`` at ``t`` in the gap coordinates: ``out = [t, u, qdot, theta_hat]``."""
        self.kernel.to_gap(t, y, *self.packed, out)

    def joint_states(self, t: Array, y: Array) -> Array:
        """States in the gap coordinates as joint states ``[q, qdot, theta_hat]``."""
        states: Array = self.kernel.joint_states(t, y, *self.packed)
        return states

    def v2_step_tolerance(
        self, t: Array, y: Array, errors: Array, in_gap: NDArray[np.bool_]
    ) -> Array:
        """How far each step's local error can move ``V2``."""
        tolerance: Array = self.kernel.v2_step_tolerance(t, y, *self.packed, errors, in_gap)
        return tolerance

    def field_rounding(
        self, t: Array, y: Array, coordinates: int, ulps: float = _kernel.FIELD_ULPS
    ) -> tuple[Array, Array]:
        """The field at every state and the bound on its rounding, in ``coordinates``."""
        found: tuple[Array, Array] = self.kernel.field_rounding(
            t, y, *self.packed, ulps, coordinates
        )
        return found

    def approach_profile(self, t: float, y: Array, axis: int, offsets: Array, out: Array) -> int:
        """The field along the approach of ``axis`` to its barrier (:data:`APPROACH_COLUMNS`)."""
        return int(self.kernel.approach_profile(t, y, axis, offsets, *self.packed, out))

    def integrate(
        self,
        y0: Array,
        horizon: float,
        rtol: float,
        atol: float,
        max_steps: int,
        max_state: float,
        stop: float,
        region: bool,
    ) -> tuple[int, Array, Array, Array, int, int, int, int]:
        """The compiled Dormand-Prince 5(4) run from ``y0``."""
        run: tuple[int, Array, Array, Array, int, int, int, int] = self.kernel.integrate(
            y0, horizon, *self.packed, rtol, atol, max_steps, max_state, stop, region
        )
        return run

    def recheck(
        self,
        y0: Array,
        horizon: float,
        rtol: float,
        atol: float,
        max_evaluations: int,
        max_state: float,
    ) -> tuple[int, Array, Array, int, int]:
        """The compiled DOP853 run in the gap coordinates from ``y0`` (the barrier's re-check)."""
        run: tuple[int, Array, Array, int, int] = dop853_of(self.scenario).integrate(
            y0, horizon, *self.packed, rtol, atol, max_evaluations, max_state
        )
        return run

    def keeps_region(
        self,
        y0: Array,
        horizon: float,
        rtol: float,
        atol: float,
        max_steps: int,
        max_state: float,
    ) -> int:
        """Whether DOP853's run keeps ``|x_i| < kc_i`` on a field without a kink, as a status.

        The status is ``COMPLETED``, ``LEFT_REGION``, or another that leaves the answer to
        :meth:`integrate`.
        """
        smooth: Any = _dop853  # numba's Dispatcher is typed without the function's signature
        found = smooth.keeps_region(
            y0, horizon, *self.packed, rtol, atol, max_steps, max_state, _dop853.BETWEEN
        )
        return int(found[0])


def fast_path(scenario: Scenario) -> FastPath:
    """The fast path of ``scenario``.

    For a plug-in design, its module is written (or found in the cache) and loaded first.

    Raises
    ------
    TypeError
        For a reference or constraint the fast path does not know.
    ScenarioError
        For a design whose equations the fast path cannot follow, before anything is compiled.
    """
    packed = _kernel.pack(scenario)
    return FastPath(scenario, kernel_of(scenario), packed)
