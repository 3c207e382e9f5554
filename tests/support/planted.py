"""Planted false claims for the proofs: a plant, a regressor and a design they must refute."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from controller import Robot
from controller.designs import TimeVaryingAsymmetricBarrier

#: The paper's arm with its base at the centre of the static box |x_i| <= 0.15 m: with
#: l1 = l2 the arm folds onto its base there, q2 = pi, a singular configuration (det J =
#: l1 l2 sin q2 = 0) inside the workspace, where Property 1 is false (Mx is not defined).
SINGULAR_PLANT = Robot(base=(0.0, 0.0))
SINGULAR_WORKSPACE = (0.15, 0.15)


@dataclass(frozen=True)
class WrongRegressor(Robot):
    """The arm of (39) whose regressor (5) has one entry, row 2 of column 1, of wrong sign."""

    def regressor(self, phi1: Any, phi2: Any, q: Any, qdot: Any) -> Any:
        psi = super().regressor(phi1, phi2, q, qdot).copy()
        psi[..., 1, 0] = -psi[..., 1, 0]
        return psi


#: The band of ``|xi|`` in which :class:`WrongBandSlope`'s ``E'`` has the wrong sign.
WRONG_BAND = (0.95, 0.97)


class WrongBandSlope(TimeVaryingAsymmetricBarrier):
    """The paper's log barrier whose ``E'`` has the wrong sign for ``|xi|`` in
    :data:`WRONG_BAND`, next to the barrier: ``xi E' < 0`` there, and ``E' != dE/dxi``."""

    name = "planted-wrong-band"

    def shape_slope(self, xi: Any) -> Any:
        inside = (np.abs(xi) > WRONG_BAND[0]) & (np.abs(xi) < WRONG_BAND[1])
        right = super().shape_slope(xi)
        return np.where(inside, -right, right)
