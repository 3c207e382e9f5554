"""Constraint shapes: the limits ``kc(t)`` of ``|x_i(t)| < kc_i(t)`` and the regions they describe.

A shape gives ``kc``, ``kc_dot`` and ``kc_ddot`` (Assumption 3) and says whether a point lies in the
region as a user states it. The two need not coincide: the ellipse-derived limits of eq. (41) bound
``x`` by a box that changes with ``xd(t)``, not by the ellipse itself.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controller.references import Reference, ReferenceSample, sinusoids

Array = NDArray[np.float64]

#: Samples per period of the fastest rate in a scenario when its assumptions are checked over time.
SAMPLES_PER_PERIOD = 400


@dataclass(frozen=True)
class ConstraintSample:
    """``kc``, ``kc_dot`` and ``kc_ddot`` at one or many times, each of shape ``(..., 2)``."""

    kc: Array
    kc_dot: Array
    kc_ddot: Array


class Constraint(abc.ABC):
    """Position constraint ``|x_i(t)| < kc_i(t)``, i = 1, 2."""

    @abc.abstractmethod
    def limits(self, t: ArrayLike, reference: ReferenceSample) -> ConstraintSample:
        """``kc(t)`` and its first two derivatives; ``reference`` is ``xd`` at the same times."""

    @abc.abstractmethod
    def bound(self) -> Array:
        """Constants ``C_i`` of Assumption 3, ``kc_i(t) <= C_i`` for all ``t``."""

    @abc.abstractmethod
    def region_margin(self, x: ArrayLike, t: ArrayLike) -> Array:
        """Signed distance-like margin of ``x`` to the stated region's edge at ``t``, in m.

        Positive inside, negative outside; for a box the distance to the nearest side, for the
        ellipse ``(1 - r) min(a)`` with ``r`` its normalised radius.
        """

    def region_contains(self, x: ArrayLike, t: ArrayLike) -> NDArray[np.bool_]:
        """Whether ``x`` lies in the region as stated by the user, at time ``t``."""
        inside: NDArray[np.bool_] = self.region_margin(x, t) > 0
        return inside

    def max_rate(self) -> float:
        """Largest angular rate of ``kc(t)`` of its own, in rad/s (0 when it has none)."""
        return 0.0


@dataclass(frozen=True)
class StaticBox(Constraint):
    """Rectangle ``|x_i| < kc_i`` with constant limits, Section IV-A (paper: ``kc_i = 0.15`` m)."""

    half_width: tuple[float, float] = (0.15, 0.15)

    def limits(self, t: ArrayLike, reference: ReferenceSample) -> ConstraintSample:
        kc = np.broadcast_to(np.asarray(self.half_width, dtype=float), reference.xd.shape)
        zero = np.zeros_like(kc)
        return ConstraintSample(kc=kc.copy(), kc_dot=zero, kc_ddot=zero.copy())

    def bound(self) -> Array:
        return np.asarray(self.half_width, dtype=float)

    def region_margin(self, x: ArrayLike, t: ArrayLike) -> Array:
        out: Array = np.min(np.asarray(self.half_width) - np.abs(x), axis=-1)
        return out


@dataclass(frozen=True)
class EllipseConstraint(Constraint):
    """Dynamic limits of eq. (41), ``kc_i(t) = a_i sqrt(1 - xd_j(t)^2 / a_j^2)``, ``j != i``.

    The stated region is the ellipse ``x1^2/a1^2 + x2^2/a2^2 < 1`` (paper: ``a = (0.2, 0.15)``).
    The limit on ``x_i`` is the half-chord of the ellipse at the reference's other coordinate, so
    the box ``|x_i| < kc_i(t)`` pokes out of the ellipse at its corners.
    """

    semi_axes: tuple[float, float] = (0.2, 0.15)

    def limits(self, t: ArrayLike, reference: ReferenceSample) -> ConstraintSample:
        a = np.asarray(self.semi_axes, dtype=float)
        a_other = a[::-1]
        y, y_dot, y_ddot = (
            s[..., ::-1] for s in (reference.xd, reference.xd_dot, reference.xd_ddot)
        )
        s = 1.0 - y**2 / a_other**2
        s_dot = -2.0 * y * y_dot / a_other**2
        s_ddot = -2.0 * (y_dot**2 + y * y_ddot) / a_other**2
        root = np.sqrt(np.maximum(s, 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            kc_dot = a * s_dot / (2.0 * root)
            kc_ddot = a * (s_ddot / (2.0 * root) - s_dot**2 / (4.0 * root**3))
        return ConstraintSample(kc=a * root, kc_dot=kc_dot, kc_ddot=kc_ddot)

    def bound(self) -> Array:
        return np.asarray(self.semi_axes, dtype=float)

    def region_margin(self, x: ArrayLike, t: ArrayLike) -> Array:
        radius = np.sqrt(np.sum((np.asarray(x) / np.asarray(self.semi_axes)) ** 2, axis=-1))
        out: Array = (1.0 - radius) * min(self.semi_axes)
        return out


@dataclass(frozen=True)
class BreathingBox(Constraint):
    """Smooth time-varying box ``kc_i(t) = mean_i + amplitude_i sin(rate_i t + phase_i)``.

    Positive for all time when ``amplitude_i < mean_i``.
    """

    mean: tuple[float, float] = (0.15, 0.15)
    amplitude: tuple[float, float] = (0.01, 0.01)
    rate: tuple[float, float] = (0.3, 0.2)
    phase: tuple[float, float] = (0.0, 0.0)

    def limits(self, t: ArrayLike, reference: ReferenceSample) -> ConstraintSample:
        return ConstraintSample(*sinusoids(t, self.mean, self.amplitude, self.rate, self.phase))

    def bound(self) -> Array:
        out: Array = np.asarray(self.mean, dtype=float) + np.abs(np.asarray(self.amplitude, float))
        return out

    def region_margin(self, x: ArrayLike, t: ArrayLike) -> Array:
        kc = self.limits(t, ReferenceSample(*(np.zeros(2),) * 3)).kc
        out: Array = np.min(kc - np.abs(x), axis=-1)
        return out

    def max_rate(self) -> float:
        return float(np.max(np.abs(self.rate)))


def time_grid(reference: Reference, constraint: Constraint, horizon: float) -> Array:
    """:data:`SAMPLES_PER_PERIOD` samples per period of the fastest rate on ``[0, horizon]``.

    At least 2,001 and at most 200,001 samples.
    """
    rate = max(reference.max_rate(), constraint.max_rate(), 1e-9)
    periods = horizon * rate / (2 * math.pi)
    count = int(min(max(2001, SAMPLES_PER_PERIOD * periods), 200_001))
    return np.linspace(0.0, horizon, count)
