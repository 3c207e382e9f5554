"""Deliberately broken controllers and a deliberately broken harness: each must be caught.

Each *mutant* is one defect planted in the ``sign-corrected`` controller (the one that
satisfies the proof), a law named ``mutant-<name>`` (the project's own entry point in the group
``blf_harness.laws`` adds them to :func:`controller.laws`) so that scenarios, ``check``
and ``replay`` accept it: a controller that breaks the paper's claims, which the properties
must find ``violated``. Only the fast path implements them (``verification.catalog``).

Each *harness defect* (:data:`HARNESS_DEFECTS`) is one defect planted in the fast path alone,
a law named ``defect-<name>`` (added the same way) that ``controller/`` runs as the law it is
planted under and the fast path runs with the defect: a bug of the harness, which
must come out ``harness defect`` (exit 3), never ``violated`` (a finding about the paper for a
bug of the harness) and never ``holds`` (a verdict resting on a wrong fast path).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from controller import LAWS, AdaptationLaw
from controller.designs import TimeVaryingAsymmetricBarrier
from verification import catalog as codes


@dataclass(frozen=True)
class Mutant:
    """A planted defect: its law name, the kernel's mutation code, and what it changes."""

    name: str
    code: int
    defect: str

    @property
    def law(self) -> str:
        """The name under which the mutant is a law (:func:`controller.laws`)."""
        return f"mutant-{self.name}"


MUTANTS: tuple[Mutant, ...] = (
    Mutant("coupling-sign", codes.COUPLING_SIGN, "g of (31) with the wrong sign"),
    Mutant("coupling-dropped", codes.COUPLING_DROPPED, "g of (31) left out of f (29)"),
    Mutant(
        "barrier-side", codes.BARRIER_SIDE, "k_a used for z > 0 and k_b for z <= 0 in (20), (31)"
    ),
    Mutant("damping-dropped", codes.DAMPING_DROPPED, "the -z sqrt(...) term of (20) left out"),
    Mutant(
        "damping-one-sided",
        codes.DAMPING_ONE_SIDED,
        "the -z sqrt(...) term of (20) for z > 0 only",
    ),
    Mutant("alpha-dot-dropped", codes.ALPHA_DOT_DROPPED, "alpha_dot replaced by 0 in psi"),
    Mutant("alpha-dot-term", codes.ALPHA_DOT_TERM, "the -z dS/dt term of alpha_dot (26) left out"),
    Mutant(
        "regressor-coriolis",
        codes.REGRESSOR_CORIOLIS,
        "the Coriolis entry C J^-1 alpha of psi (5) left out",
    ),
    Mutant("regressor-swap", codes.REGRESSOR_SWAP, "the columns of psi (5) swapped"),
    Mutant("kv-sign", codes.KV_SIGN, "+Kv v instead of -Kv v in (29)"),
    Mutant("cubic-sign", codes.CUBIC_SIGN, "+kappa_z z^3 / k^2 instead of - in (20)"),
    Mutant("feedforward-dropped", codes.FEEDFORWARD_DROPPED, "xd_dot left out of alpha (20)"),
    Mutant("adaptation-frozen", codes.ADAPTATION_FROZEN, "theta_hat_dot = 0 instead of (28)"),
    Mutant(
        "damping-rate-sign",
        codes.DAMPING_RATE_SIGN,
        "+z dS/dt instead of -z dS/dt in alpha_dot (26)",
    ),
    Mutant(
        "coupling-capped",
        codes.COUPLING_CAPPED,
        f"g of (31) saturated at |g| <= {codes.COUPLING_CAP:g} 1/m: a barrier that can be crossed",
    ),
    Mutant(
        "coupling-saturated",
        codes.COUPLING_SATURATED,
        f"g of (31) as {codes.COUPLING_CAP:g} tanh(g / {codes.COUPLING_CAP:g}) 1/m: a smooth "
        "bounded barrier force, which can be crossed",
    ),
    Mutant(
        "damping-lambda-only",
        codes.DAMPING_LAMBDA_ONLY,
        "S = sqrt(lambda) in (20): the (k_dot / k)^2 terms left out",
    ),
)
"""The planted defects. The printed law (28) is not among them: it is the paper's own, and the
flipped adaptation sign is exactly it (``paper``), so counting it as a mutant would count the
headline finding as a planted defect."""

BASE_LAW = "sign-corrected"


def mutant_laws() -> tuple[AdaptationLaw, ...]:
    """The mutants, then the harness defects, as adaptation laws.

    A mutant is ``mutant-<name>`` on :data:`BASE_LAW`'s sign, a harness defect
    ``defect-<name>`` on the sign of the law it is planted under. They are what the entry point
    ``blf_harness.laws`` (:data:`controller.blf.LAW_PLUGINS`) adds to the laws every scenario,
    process and worker knows, with no import of this module needed.

    A defect's law carries no mutation code, so that ``controller/`` runs it as written; the
    fast path reads its code from :data:`DEFECT_CODES` by the law's name."""
    mutants = tuple(
        AdaptationLaw(
            m.law, LAWS[BASE_LAW].sign, f"mutant of {BASE_LAW}: {m.defect}", mutation=m.code
        )
        for m in MUTANTS
    )
    defects = tuple(
        AdaptationLaw(d.planted_law, LAWS[d.law].sign, f"harness defect under {d.law}: {d.defect}")
        for d in HARNESS_DEFECTS
    )
    return mutants + defects


@dataclass(frozen=True)
class HarnessDefect:
    """A defect of the fast path alone.

    It holds its name, the kernel's code, what it changes, and the law ``mutants`` plants it
    under (one whose check exercises it).
    """

    name: str
    code: int
    defect: str
    law: str = BASE_LAW

    @property
    def planted_law(self) -> str:
        """The law under which the defect runs (:func:`mutant_laws`).

        It is ``law`` in ``controller/``, ``law`` with the defect on the fast path.
        """
        return f"defect-{self.name}"


HARNESS_DEFECTS: tuple[HarnessDefect, ...] = (
    HarnessDefect("reference-phase", codes.REFERENCE_PHASE, "xd(t) with its phases mirrored"),
    HarnessDefect("plant-coriolis", codes.PLANT_CORIOLIS, "the plant's C qdot with the wrong sign"),
    HarnessDefect("gamma-slot", codes.GAMMA_SLOT, "theta_hat_2's rate reads Gamma_1"),
    HarnessDefect("kz-axis", codes.KZ_AXIS, "axis 2 of (20) reads kappa_z1"),
    HarnessDefect("limit-rate", codes.LIMIT_RATE, "kc_dot with the wrong sign in k_a_dot, k_b_dot"),
    HarnessDefect("coupling-shape", codes.COUPLING_SHAPE, "g = -xi / (k (1 - |xi|)), not (31)"),
    HarnessDefect(
        "reference-acceleration", codes.REFERENCE_ACCELERATION, "xd_ddot left out of alpha_dot"
    ),
    HarnessDefect("limits-nan", codes.LIMITS_NAN, "kc_1 computed as nan"),
    HarnessDefect(
        "half-horizon",
        codes.HALF_HORIZON,
        "the fast path integrates half the horizon and reports the run completed",
    ),
    HarnessDefect(
        "singular-plant",
        codes.SINGULAR_PLANT,
        "the plant's mass matrix inverted with determinant 0: ZeroDivisionError in the "
        "compiled integrator",
    ),
    # Under the printed law, whose violations the re-check is asked about.
    HarnessDefect(
        "near-barrier-slow",
        codes.NEAR_BARRIER_SLOW,
        f"the field slowed to half within {codes.NEAR_SLOW_GAP:g} of the barrier, where "
        "double precision cannot compare the implementations",
        "paper",
    ),
    HarnessDefect(
        "short-recheck",
        codes.SHORT_RECHECK,
        f"the barrier re-check's DOP853 stops at t = {codes.SHORT_RECHECK_END:g} s and reports "
        "the run completed",
        "paper",
    ),
)
"""The planted defects of the fast path; ``mutants`` expects ``harness defect`` of each."""


#: The fast path's code of each harness defect, by the name of its law: what the kernel plants
#: when it packs a scenario of that law.
DEFECT_CODES: dict[str, int] = {d.planted_law: d.code for d in HARNESS_DEFECTS}


#: The power ``2p`` of the crossable designs' shapes: steep enough that ``E`` grows the
#: ``BARRIER_GROWTH``-fold of :func:`controller.designs.check_design` between ``|xi| = 0.9``
#: and the barrier (``0.9^24 = 0.08``), so that they are offered as barriers.
CROSSABLE_POWER = 24
#: The weight of the ``xi^2`` term that keeps their ``E`` positive where ``xi^24`` underflows.
CROSSABLE_FLOOR = 0.01


class SteepPolynomial(TimeVaryingAsymmetricBarrier):
    """``E = 0.01 xi^2 + xi^24`` on the paper's limits: a "barrier" of height 1.01.

    Its force ``E' = 0.02 xi + 24 xi^23`` stays bounded, so that a start with more energy
    crosses it.
    """

    name = "mutant-steep-polynomial"
    summary = (
        "mutant design: E = 0.01 xi^2 + xi^24 on the paper's limits, a barrier of height 1.01 "
        "with a bounded force (|E'| <= 24.02): it can be crossed"
    )

    @staticmethod
    def shape(xi: Any) -> Any:
        """``E = 0.01 xi^2 + xi^24``."""
        return CROSSABLE_FLOOR * xi * xi + xi**CROSSABLE_POWER

    @staticmethod
    def shape_slope(xi: Any) -> Any:
        """``E' = 0.02 xi + 24 xi^23``."""
        return 2.0 * CROSSABLE_FLOOR * xi + CROSSABLE_POWER * xi ** (CROSSABLE_POWER - 1)

    @staticmethod
    def shape_at(xi: Any, gap: Any) -> Any:
        """``E``: a polynomial in ``xi`` needs no gap."""
        return CROSSABLE_FLOOR * xi * xi + xi**CROSSABLE_POWER

    @staticmethod
    def shape_slope_at(xi: Any, gap: Any) -> Any:
        """``E'``: a polynomial in ``xi`` needs no gap."""
        return 2.0 * CROSSABLE_FLOOR * xi + CROSSABLE_POWER * xi ** (CROSSABLE_POWER - 1)


class IntegrableBarrier(TimeVaryingAsymmetricBarrier):
    """``E = 0.01 xi^2 + 1 - sqrt(1 - xi^24)`` on the paper's limits: a barrier of finite work.

    Its force grows without bound at the barrier, like ``(1 - |xi|)^(-1/2)``, but does finite
    work there (a barrier of height 1.01), so that a start with more energy crosses it.
    """

    name = "mutant-integrable-barrier"
    summary = (
        "mutant design: E = 0.01 xi^2 + 1 - sqrt(1 - xi^24) on the paper's limits, a force "
        "unbounded at the barrier but of finite work (height 1.01): it can be crossed"
    )

    @staticmethod
    def shape(xi: Any) -> Any:
        """``E``, without cancellation where ``s = xi^24`` is below the rounding of 1.

        It uses ``1 - sqrt(1 - s) = s / (1 + sqrt(1 - s))``, ``s = xi^24``.
        """
        steep = xi**CROSSABLE_POWER
        return CROSSABLE_FLOOR * xi * xi + steep / (1.0 + np.sqrt(1.0 - steep))

    @staticmethod
    def shape_slope(xi: Any) -> Any:
        """``E' = 0.02 xi + 12 xi^23 / sqrt(1 - xi^24)``."""
        half = 0.5 * CROSSABLE_POWER
        steep = half * xi ** (CROSSABLE_POWER - 1) / np.sqrt(1.0 - xi**CROSSABLE_POWER)
        return 2.0 * CROSSABLE_FLOOR * xi + steep

    @staticmethod
    def shape_at(xi: Any, gap: Any) -> Any:
        """``E`` with ``1 - xi^24 = -expm1(24 log1p(-gap))``, exact however small ``gap``."""
        room = -np.expm1(CROSSABLE_POWER * np.log1p(-gap))
        return CROSSABLE_FLOOR * xi * xi + xi**CROSSABLE_POWER / (1.0 + np.sqrt(room))

    @staticmethod
    def shape_slope_at(xi: Any, gap: Any) -> Any:
        """``E'`` with ``1 - xi^24 = -expm1(24 log1p(-gap))``: infinite at the barrier."""
        room = -np.expm1(CROSSABLE_POWER * np.log1p(-gap))
        steep = 0.5 * CROSSABLE_POWER * xi ** (CROSSABLE_POWER - 1) / np.sqrt(room)
        return 2.0 * CROSSABLE_FLOOR * xi + steep


CROSSABLE_DESIGNS = (SteepPolynomial, IntegrableBarrier)
"""Designs whose barrier can be crossed (the kernel's ``coupling-capped`` and
``coupling-saturated`` laws bound the force on the fast path alone), one with a bounded force
and one with an unbounded force of finite work: the same shape runs in ``controller/`` and on
the fast path (a plug-in's), so that both implementations cross it and agree. The project's
own entry point in ``blf_harness.designs`` offers them; a start with more energy than the
height of their barrier must come out ``violated`` for ``barrier``, never ``holds`` or
``unresolvable``."""
