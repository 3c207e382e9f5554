"""The asymmetric time-varying BLF controller of Section III, eqs. (11)-(31).

Functions act elementwise on the two task-space axes and accept stacked inputs of shape
``(..., 2)``, so they evaluate one state or a whole trajectory. The adaptation law is chosen by name
from :data:`LAWS`; ``paper`` is eq. (28) exactly as printed.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from controller.constraints import ConstraintSample
from controller.references import ReferenceSample

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Gains:
    """Design parameters of Section III (paper values in Section IV).

    Parameters
    ----------
    lam
        ``lambda > 0`` of eq. (20).
    Gamma
        Diagonal of the adaptation gain ``Gamma > 0`` of eq. (28).
    Kv
        Diagonal of ``Kv = diag(kappa_v1, kappa_v2) > 0`` of eq. (29).
    Kz
        ``kappa_z1, kappa_z2 > 0`` of eq. (20).
    """

    lam: float = 1.0
    Gamma: tuple[float, float] = (1.0, 1.0)
    Kv: tuple[float, float] = (1.0, 1.0)
    Kz: tuple[float, float] = (4.0, 4.0)


@dataclass(frozen=True)
class AdaptationLaw:
    """A parameter update law ``theta_hat_dot = sign * Gamma psi^T v``.

    Parameters
    ----------
    name
        Name accepted by ``Scenario.law``.
    sign
        Sign in front of ``Gamma psi^T v``.
    summary
        One line saying what the law is and where it comes from.
    mutation
        Zero for a controller as written. Non-zero only for the deliberately broken controllers
        that ``verification.mutants`` adds (through :data:`LAW_PLUGINS`) to test the harness;
        only the fast path implements them, and :func:`controller.closed_loop.evaluate`
        refuses them.
    """

    name: str
    sign: float
    summary: str
    mutation: int = 0


LAWS: dict[str, AdaptationLaw] = {
    "paper": AdaptationLaw("paper", +1.0, "eq. (28) as printed: theta_hat_dot = Gamma psi^T v"),
    "sign-corrected": AdaptationLaw(
        "sign-corrected",
        -1.0,
        "eq. (28) with the sign that cancels v^T psi theta_tilde in (27): "
        "theta_hat_dot = -Gamma psi^T v",
    ),
}
"""Adaptation laws by name. With ``theta_tilde = theta_hat - theta`` and ``f`` of (29), eq. (27)
becomes ``V2_dot = V1_dot + v^T g - v^T Kv v + v^T psi theta_tilde + theta_tilde^T Gamma^-1
theta_hat_dot``; the last two terms cancel only for ``theta_hat_dot = -Gamma psi^T v``. As printed,
(28) doubles them instead."""

#: The entry-point group through which an installed package adds adaptation laws: each entry
#: names a callable that returns :class:`AdaptationLaw` s (the harness's own mutants are one,
#: ``verification.mutants:mutant_laws``).
LAW_PLUGINS = "blf_harness.laws"


@functools.cache
def _plugin_laws() -> tuple[AdaptationLaw, ...]:
    from importlib.metadata import entry_points

    # By name: the order of installed distributions differs from one environment to the next.
    found = sorted(entry_points(group=LAW_PLUGINS), key=lambda e: (e.name, e.value))
    return tuple(law for entry in found for law in entry.load()())


def laws() -> dict[str, AdaptationLaw]:
    """Every law a scenario may name: :data:`LAWS`, then those of the installed plug-ins.

    The plug-ins' laws come from :data:`LAW_PLUGINS`; a plug-in cannot replace a law of
    :data:`LAWS`.
    """
    added = {law.name: law for law in _plugin_laws() if law.name not in LAWS}
    return {**LAWS, **added}


def law_named(name: str) -> AdaptationLaw:
    """The law ``name`` of :func:`laws`, without building that table.

    This is what a right-hand side evaluation reads, once per step.

    Raises
    ------
    KeyError
        For a name no law has (a :class:`~controller.Scenario` refuses it when built).
    """
    law = LAWS.get(name)
    if law is None:
        law = next((p for p in _plugin_laws() if p.name == name), None)
    if law is None:
        raise KeyError(name)
    return law


@dataclass(frozen=True)
class BarrierLimits:
    """Barrier limits ``k_a``, ``k_b`` of eqs. (12)-(13) and their first two time derivatives."""

    k_a: Array
    k_b: Array
    k_a_dot: Array
    k_b_dot: Array
    k_a_ddot: Array
    k_b_ddot: Array


def barrier_limits(constraint: ConstraintSample, reference: ReferenceSample) -> BarrierLimits:
    """``k_a = kc + xd`` (12) and ``k_b = kc - xd`` (13), differentiated twice."""
    return BarrierLimits(
        k_a=constraint.kc + reference.xd,
        k_b=constraint.kc - reference.xd,
        k_a_dot=constraint.kc_dot + reference.xd_dot,
        k_b_dot=constraint.kc_dot - reference.xd_dot,
        k_a_ddot=constraint.kc_ddot + reference.xd_ddot,
        k_b_ddot=constraint.kc_ddot - reference.xd_ddot,
    )


def indicator(z: Array) -> Array:
    """``p(z) = 1`` if ``z > 0`` else ``0``, eq. (14)."""
    return (np.asarray(z) > 0).astype(float)


def barrier_variable(z: Array, limits: BarrierLimits) -> Array:
    """``xi = z / k_b`` if ``z > 0`` else ``z / k_a``, eqs. (16)-(17)."""
    out: Array = np.where(z > 0, z / limits.k_b, z / limits.k_a)
    return out


def barrier_energy(z: Array, limits: BarrierLimits) -> Array:
    """``V1`` of eq. (11), summed over the two axes.

    Returns ``inf`` where ``z`` has reached or crossed a barrier.
    """
    p = indicator(z)
    with np.errstate(divide="ignore", invalid="ignore"):
        term_b = np.log(limits.k_b**2 / (limits.k_b**2 - z**2))
        term_a = np.log(limits.k_a**2 / (limits.k_a**2 - z**2))
    terms = np.where(p > 0, term_b, term_a)
    out: Array = 0.5 * np.sum(np.where(np.isnan(terms), np.inf, terms), axis=-1)
    return out


def barrier_energy_from_xi(xi: Array) -> Array:
    """``V1 = 1/2 sum log(1 / (1 - xi^2))``, eq. (18)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = -np.log1p(-(xi**2))
    out: Array = 0.5 * np.sum(np.where(np.isnan(terms), np.inf, terms), axis=-1)
    return out


def damping_rate(limits: BarrierLimits, lam: float) -> Array:
    """``sqrt((k_a_dot/k_a)^2 + (k_b_dot/k_b)^2 + lambda)``, the last factor of eq. (20)."""
    out: Array = np.sqrt(
        (limits.k_a_dot / limits.k_a) ** 2 + (limits.k_b_dot / limits.k_b) ** 2 + lam
    )
    return out


def _active(z: Array, limits: BarrierLimits) -> tuple[Array, Array]:
    """The limit ``z`` approaches and its rate: ``(k_b, k_b_dot)`` if ``z > 0``, else ``k_a``'s."""
    k = np.where(z > 0, limits.k_b, limits.k_a)
    k_dot = np.where(z > 0, limits.k_b_dot, limits.k_a_dot)
    return k, k_dot


def stabilising_function(z: Array, limits: BarrierLimits, xd_dot: Array, gains: Gains) -> Array:
    """Stabilising function ``alpha``, eq. (20).

    ``alpha_i = -(p/k_b^2 + (1-p)/k_a^2) kappa_z z^3 + xd_dot - z sqrt(...)``.
    """
    k, _ = _active(z, limits)
    kz = np.asarray(gains.Kz)
    out: Array = -kz * z**3 / k**2 + xd_dot - z * damping_rate(limits, gains.lam)
    return out


def stabilising_function_dz(z: Array, limits: BarrierLimits, gains: Gains) -> Array:
    """``d alpha_i / d z_i`` at fixed time: ``-3 kappa_z z^2 / k^2 - sqrt(...)``."""
    k, _ = _active(z, limits)
    out: Array = -3.0 * np.asarray(gains.Kz) * z**2 / k**2 - damping_rate(limits, gains.lam)
    return out


def stabilising_function_rate(
    z: Array, z_dot: Array, limits: BarrierLimits, xd_ddot: Array, gains: Gains
) -> Array:
    """Exact time derivative ``alpha_dot`` of eq. (26), from measured signals.

    ``z_dot = xdot - xd_dot`` uses the measured velocity ``eta2``; no signal is differentiated
    numerically. With ``k`` the active limit and ``S`` the damping rate,
    ``alpha_dot = -3 kz z^2 z_dot / k^2 + 2 kz z^3 k_dot / k^3 + xd_ddot - z_dot S - z S_dot``.
    """
    k, k_dot = _active(z, limits)
    kz = np.asarray(gains.Kz)
    s = damping_rate(limits, gains.lam)
    ra, rb = limits.k_a_dot / limits.k_a, limits.k_b_dot / limits.k_b
    ra_dot = limits.k_a_ddot / limits.k_a - ra**2
    rb_dot = limits.k_b_ddot / limits.k_b - rb**2
    s_dot = (ra * ra_dot + rb * rb_dot) / s
    out: Array = (
        -3.0 * kz * z**2 * z_dot / k**2
        + 2.0 * kz * z**3 * k_dot / k**3
        + xd_ddot
        - z_dot * s
        - z * s_dot
    )
    return out


def coupling(z: Array, limits: BarrierLimits) -> Array:
    """``g_i = -(p xi_b / (k_b (1 - xi_b^2)) + (1-p) xi_a / (k_a (1 - xi_a^2)))``, eq. (31)."""
    k, _ = _active(z, limits)
    xi = z / k
    out: Array = -xi / (k * (1.0 - xi**2))
    return out


def adaptation_rate(law: AdaptationLaw, gains: Gains, psi: Array, v: Array) -> Array:
    """``theta_hat_dot`` of the chosen law; for ``paper``, ``Gamma psi^T v``, eq. (28)."""
    psi_t_v = np.einsum("...ik,...i->...k", psi, v)
    out: Array = law.sign * np.asarray(gains.Gamma) * psi_t_v
    return out


def task_force(v: Array, psi: Array, theta_hat: Array, g: Array, gains: Gains) -> Array:
    """``f = -Kv v + psi theta_hat + g``, eq. (29)."""
    out: Array = -np.asarray(gains.Kv) * v + np.einsum("...ik,...k->...i", psi, theta_hat) + g
    return out
