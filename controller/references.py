"""Desired trajectories ``xd(t)`` with the derivatives the controller needs (Assumption 2)."""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ReferenceSample:
    """``xd``, ``xd_dot`` and ``xd_ddot`` at one or many times, each of shape ``(..., 2)``."""

    xd: Array
    xd_dot: Array
    xd_ddot: Array


def as_times(t: ArrayLike) -> Array:
    """``t`` as an array of doubles, or as it is if it holds objects (balls of ball arithmetic).

    Every signal of time goes through this, so that the closed loop can be evaluated on an
    interval of time in ball arithmetic as well as at doubles.
    """
    out = np.asarray(t)
    return out if out.dtype == object else out.astype(float)


def sinusoids(
    t: ArrayLike,
    offset: tuple[float, float],
    amplitude: tuple[float, float],
    rate: tuple[float, float],
    phase: tuple[float, float],
) -> tuple[Array, Array, Array]:
    """``offset + amplitude sin(rate t + phase)`` per axis and its first two time derivatives."""
    t = as_times(t)[..., None]
    amp, w = np.asarray(amplitude, dtype=float), np.asarray(rate, dtype=float)
    angle = w * t + np.asarray(phase)
    sin, cos = np.sin(angle), np.cos(angle)
    return np.asarray(offset) + amp * sin, amp * w * cos, -amp * w**2 * sin


class Reference(abc.ABC):
    """A smooth desired end-effector trajectory ``xd(t)``."""

    @abc.abstractmethod
    def sample(self, t: ArrayLike) -> ReferenceSample:
        """Evaluate ``xd`` and its first two time derivatives at ``t``."""

    @abc.abstractmethod
    def speed_bound(self) -> Array:
        """Constants ``Y_i`` of Assumption 2 with ``|xd_dot_i(t)| <= Y_i`` for all ``t``."""

    @abc.abstractmethod
    def acceleration_bound(self) -> Array:
        """Constants ``W_i`` of Assumption 2 with ``|xd_ddot_i(t)| <= W_i`` for all ``t``."""

    @abc.abstractmethod
    def max_rate(self) -> float:
        """Largest angular rate in rad/s; sets how finely a check must sample the trajectory."""


@dataclass(frozen=True)
class Circle(Reference):
    """Circle of eq. (40): ``xd = center + radius [cos(rate t + phase), sin(rate t + phase)]``.

    The defaults are the paper's: radius 0.14 m, rate 0.5 rad/s, phase 0, centred at the origin.
    """

    radius: float = 0.14
    rate: float = 0.5
    phase: float = 0.0
    center: tuple[float, float] = (0.0, 0.0)

    def sample(self, t: ArrayLike) -> ReferenceSample:
        angle = self.rate * as_times(t) + self.phase
        cos, sin = np.cos(angle), np.sin(angle)
        r, w = self.radius, self.rate
        return ReferenceSample(
            xd=np.stack((self.center[0] + r * cos, self.center[1] + r * sin), -1),
            xd_dot=np.stack((-r * w * sin, r * w * cos), -1),
            xd_ddot=np.stack((-r * w**2 * cos, -r * w**2 * sin), -1),
        )

    def speed_bound(self) -> Array:
        return np.full(2, abs(self.radius * self.rate))

    def acceleration_bound(self) -> Array:
        return np.full(2, abs(self.radius) * self.rate**2)

    def max_rate(self) -> float:
        return abs(self.rate)


@dataclass(frozen=True)
class Lissajous(Reference):
    """Lissajous curve ``xd_i = center_i + amplitude_i sin(rate_i t + phase_i)``."""

    amplitude: tuple[float, float] = (0.1, 0.08)
    rate: tuple[float, float] = (0.5, 1.0)
    phase: tuple[float, float] = (0.0, 0.0)
    center: tuple[float, float] = (0.0, 0.0)

    def sample(self, t: ArrayLike) -> ReferenceSample:
        return ReferenceSample(*sinusoids(t, self.center, self.amplitude, self.rate, self.phase))

    def speed_bound(self) -> Array:
        out: Array = np.abs(np.asarray(self.amplitude, dtype=float) * np.asarray(self.rate))
        return out

    def acceleration_bound(self) -> Array:
        out: Array = np.abs(np.asarray(self.amplitude, dtype=float)) * np.square(self.rate)
        return out

    def max_rate(self) -> float:
        return float(np.max(np.abs(self.rate)))
