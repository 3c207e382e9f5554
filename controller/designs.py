"""Controller designs: the paper's barrier and two baselines, each a unit with one interface.

A :class:`Design` is everything of Section III that changes from one controller to another:
the limits the barrier variable is measured against, the energy ``V1`` and its slope, the
coupling ``g = -dV1/dz`` that the control law (29) feeds back, the damping of the stabilising
function, the condition an initial state must meet for the design's theorem to apply, and the
properties that apply to it. The backstepping of Step 2 (``v = xdot - alpha``, ``V2`` of (24),
``f`` of (29), the adaptation law) and the plant are shared. :data:`DESIGNS` is the registry,
read by :class:`~controller.scenarios.Scenario`, the command line and the reports.

Every design here has the same shape, so one derivation serves them all. Per axis, with an
*active limit* ``k_i`` (the side ``z_i`` is on) and ``xi_i = z_i / k_i``, the energy is
``V1 = sum_i E(xi_i)`` for a shape ``E`` with ``E(0) = 0`` and ``xi E'(xi) >= 0``; ``alpha_i =
-kappa_z z_i^3 / k_i^2 + xd_dot_i - z_i S_i`` (20) with a damping ``S_i + k_dot_i / k_i >= 0``
(21) gives (19) and (22), and the coupling ``g_i = -dV1/dz_i = -E'(xi_i) / k_i`` cancels the
coupling term of (27), so that under the sign-corrected adaptation law
``V2_dot <= -sum rho_i - v^T Kv v``, ``rho_i = kappa_z xi_i^3 E'(xi_i)`` (32).
``tv-asymmetric-blf`` is the paper's log barrier on the limits (12)-(13); ``constant-barrier``
the same barrier on constant limits from the worst case over the horizon (the paper's refs.
[11]-[12]); ``quadratic`` the barrier design with the barrier taken away, which keeps the
signals bounded but not ``x`` in the region.

Derivation: docs/explanation/designs.md.
"""

from __future__ import annotations

import abc
import functools
from typing import ClassVar, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from controller.blf import BarrierLimits, barrier_limits, damping_rate
from controller.constraints import Constraint, ConstraintSample, time_grid
from controller.errors import ScenarioError
from controller.references import Reference, ReferenceSample

Array = NDArray[np.float64]

DEFAULT = "tv-asymmetric-blf"


class Setting(Protocol):
    """What a design's start box depends on: the region, the reference and the horizon.

    A :class:`~controller.Scenario` is one; so is anything with these three, before the
    scenario it will be part of is built.
    """

    @property
    def constraint(self) -> Constraint: ...

    @property
    def reference(self) -> Reference: ...

    @property
    def horizon(self) -> float: ...


class Placed(Setting, Protocol):
    """A :class:`Setting` with the initial position a design's start box is checked against."""

    @property
    def initial_position(self) -> tuple[float, float]: ...


class Named(Protocol):
    """Anything that names its design, as ``Scenario.design`` does."""

    @property
    def design(self) -> str: ...


class Parts(NamedTuple):
    """A :class:`Setting` from its three parts, before the scenario they go into is built."""

    constraint: Constraint
    reference: Reference
    horizon: float


class Design(abc.ABC):
    """One controller design: its limits, its energy ``V1`` and the properties that apply.

    Subclasses give :meth:`limits`, :meth:`shape`, :meth:`shape_slope` and :meth:`start_box`;
    every other signal follows from them as docs/explanation/designs.md derives.
    """

    #: The name :data:`DESIGNS` and ``Scenario.design`` know it by.
    name: ClassVar[str]
    #: One line: what the design is and where it comes from.
    summary: ClassVar[str]
    #: The design's condition on the initial position, as a :class:`ScenarioError` names it.
    condition: ClassVar[str]
    #: Whether ``V1`` is a barrier: infinite at ``|xi_i| = 1``, outside which it is undefined.
    has_barrier: ClassVar[bool]
    #: Whether its barrier ``|xi_i| = 1`` is the constraint ``|x_i| = kc_i`` itself, so that a
    #: run stopped at the barrier has reached the constraint.
    barrier_is_constraint: ClassVar[bool]
    #: Properties of the harness that do not apply to the design.
    not_applicable: ClassVar[frozenset[str]] = frozenset()

    @abc.abstractmethod
    def limits(
        self, scenario: Setting, constraint: ConstraintSample, reference: ReferenceSample
    ) -> BarrierLimits:
        """The limits ``k_a`` (below) and ``k_b`` (above) ``z`` is measured against, with rates."""

    @abc.abstractmethod
    def shape(self, xi: Array) -> Array:
        """``E(xi)``: one axis' share of ``V1`` (``inf`` outside a barrier's domain)."""

    @abc.abstractmethod
    def shape_slope(self, xi: Array) -> Array:
        """``E'(xi)``."""

    @abc.abstractmethod
    def start_box(self, setting: Setting) -> tuple[Array, Array]:
        """``(centre, half_width)`` of the open box of initial positions the theorem admits."""

    def constants(self, scenario: Setting) -> tuple[float, float]:
        """The design's constant limits per axis, for the fast path (zero when it has none)."""
        return (0.0, 0.0)

    def barrier_variable(self, z: Array, limits: BarrierLimits) -> Array:
        """``xi = z / k_b`` if ``z > 0`` else ``z / k_a``, (16)-(17)."""
        out: Array = np.where(z > 0, z / limits.k_b, z / limits.k_a)
        return out

    def active_limit(self, z: Array, limits: BarrierLimits) -> tuple[Array, Array]:
        """The limit on ``z``'s side and its rate: ``k_b``'s if ``z > 0``, else ``k_a``'s."""
        k = np.where(z > 0, limits.k_b, limits.k_a)
        k_dot = np.where(z > 0, limits.k_b_dot, limits.k_a_dot)
        return k, k_dot

    def inside(self, xi: Array) -> NDArray[np.bool_]:
        """Whether the controller is defined at ``xi`` (every axis inside a barrier's domain)."""
        # |xi| < inf rather than np.isfinite: the same test evaluates ball arithmetic.
        inside: NDArray[np.bool_] = np.all(
            np.abs(xi) < (1.0 if self.has_barrier else np.inf), axis=-1
        )
        return inside

    def energy(self, z: Array, limits: BarrierLimits) -> Array:
        """``V1 = sum_i E(xi_i)``, summed over the two axes."""
        out: Array = np.sum(self.shape(self.barrier_variable(z, limits)), axis=-1)
        return out

    def slope(self, z: Array, limits: BarrierLimits) -> Array:
        """``dV1/dz_i = E'(xi_i) / k_i`` at fixed time."""
        k, _ = self.active_limit(z, limits)
        out: Array = self.shape_slope(z / k) / k
        return out

    def coupling(self, z: Array, limits: BarrierLimits) -> Array:
        """``g = -dV1/dz``, the term of the control law (29); (31) for the paper's design."""
        return -self.slope(z, limits)

    def damping(self, limits: BarrierLimits, lam: float) -> Array:
        """``S`` of ``alpha``: ``sqrt((k_a_dot/k_a)^2 + (k_b_dot/k_b)^2 + lambda)``.

        For constant limits the rates vanish and ``S = sqrt(lambda)``.
        """
        return damping_rate(limits, lam)

    def dissipation(self, xi: Array, kz: Array, gap: Array | None = None) -> Array:
        """``rho_i = kappa_z xi_i^3 E'(xi_i)``, per axis: what (32) guarantees ``V2`` loses.

        ``gap = 1 - |xi|`` where it is known more exactly than ``xi`` can hold it (next to the
        barrier, where ``E'`` of a barrier grows like ``1 / (1 - xi^2)``).
        """
        slope = self.shape_slope(xi) if gap is None else self.shape_slope_at(xi, gap)
        with np.errstate(over="ignore", invalid="ignore"):  # past the double range: inf
            out: Array = kz * xi**3 * slope
        return out

    def shape_slope_at(self, xi: Array, gap: Array) -> Array:
        """``E'(xi)`` with ``gap = 1 - |xi|`` known more exactly than ``xi``.

        As :meth:`shape_slope` unless a design gives a form that uses ``gap``.
        """
        return self.shape_slope(xi)

    def shape_at(self, xi: Array, gap: Array) -> Array:
        """``E(xi)`` with ``gap = 1 - |xi|`` known more exactly than ``xi``.

        As :meth:`shape` unless a design gives a form that uses ``gap``.
        """
        return self.shape(xi)

    def check_start(self, scenario: Placed) -> None:
        """Refuse an initial position outside :meth:`start_box`.

        Raises
        ------
        ScenarioError
            Naming :attr:`condition`, the axis, its value and the bound.
        """
        centre, half = self.start_box(scenario)
        offset = np.asarray(scenario.initial_position, dtype=float) - centre
        if np.all(np.abs(offset) < half):
            return
        axis = int(np.argmin(half - np.abs(offset)))
        raise ScenarioError(self.condition, self._refusal(axis, float(offset[axis]), half[axis]))

    def _refusal(self, axis: int, offset: float, half: float) -> str:
        """The detail of a refused start: axis ``axis`` is ``offset`` from the box's centre."""
        i = axis + 1
        return f"|x_{i}(0)| = {abs(offset):.6g} is not below kc_{i}(0) = {half:.6g}"


def _log_barrier(xi: Array) -> Array:
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = -0.5 * np.log1p(-(xi**2))
    # Past the barrier V1 is infinite; an undefined xi (nan, unequal to itself) stays
    # undefined. (xi != xi rather than np.isnan: the same function evaluates ball arithmetic.)
    out: Array = np.where(np.abs(xi) < 1.0, terms, np.where(xi != xi, np.nan, np.inf))
    return out


def _log_barrier_slope(xi: Array) -> Array:
    # At the barrier itself (|xi| = 1) the slope is infinite, as V1 is: not a warning.
    with np.errstate(divide="ignore"):
        out: Array = xi / (1.0 - xi**2)
    return out


def _log_barrier_slope_at(xi: Array, gap: Array) -> Array:
    """``xi / (1 - xi^2)`` with ``1 - xi^2 = gap (2 - gap)``, exact however small ``gap`` is."""
    with np.errstate(divide="ignore", over="ignore"):
        out: Array = xi / (gap * (2.0 - gap))
    return out


def _box_at_start(setting: Setting) -> tuple[Array, Array]:
    """``(0, kc(0))``: the box of (33), ``|x_i(0)| < kc_i(0)``."""
    t = np.array([0.0])
    kc0 = setting.constraint.limits(t, setting.reference.sample(t)).kc[0]
    return np.zeros(2), kc0


class TimeVaryingAsymmetricBarrier(Design):
    """The paper's design: the asymmetric time-varying log barrier of (11)-(13), (20), (31)."""

    name = DEFAULT
    summary = (
        "the paper's: asymmetric log barrier with time-varying limits k_a = kc + xd, "
        "k_b = kc - xd (11)-(13), alpha (20), g (31)"
    )
    condition = "condition (33)"
    has_barrier = True
    barrier_is_constraint = True

    def limits(
        self, scenario: Setting, constraint: ConstraintSample, reference: ReferenceSample
    ) -> BarrierLimits:
        """``k_a = kc + xd`` (12) and ``k_b = kc - xd`` (13), differentiated twice."""
        return barrier_limits(constraint, reference)

    def shape(self, xi: Array) -> Array:
        """``E = -1/2 log(1 - xi^2)``, (18)."""
        return _log_barrier(xi)

    def shape_slope(self, xi: Array) -> Array:
        """``E' = xi / (1 - xi^2)``."""
        return _log_barrier_slope(xi)

    def shape_slope_at(self, xi: Array, gap: Array) -> Array:
        """``E' = xi / (gap (2 - gap))``, ``gap = 1 - |xi|``."""
        return _log_barrier_slope_at(xi, gap)

    def start_box(self, setting: Setting) -> tuple[Array, Array]:
        """``|x_i(0)| < kc_i(0)``, (33)."""
        return _box_at_start(setting)


def _constant(k: Array, like: Array) -> BarrierLimits:
    value = np.broadcast_to(k, like.shape).astype(float)
    zero = np.zeros_like(value)
    return BarrierLimits(value, value, zero, zero, zero, zero)


@functools.lru_cache(maxsize=256)
def _worst_case(constraint: Constraint, reference: Reference, horizon: float) -> tuple[float, ...]:
    from scipy.optimize import minimize_scalar  # only the constant barrier needs it

    def margin(t: Array) -> Array:
        sample = reference.sample(t)
        out: Array = constraint.limits(t, sample).kc - np.abs(sample.xd)
        return out

    t = time_grid(reference, constraint, horizon)
    grid = margin(t)
    out = []
    for axis in (0, 1):
        k = int(np.argmin(grid[:, axis]))
        best = float(grid[k, axis])
        low, high = t[max(k - 1, 0)], t[min(k + 1, t.size - 1)]
        if high > low:
            found = minimize_scalar(
                lambda s, axis=axis: float(margin(np.array([s]))[0, axis]),
                bounds=(low, high),
                method="bounded",
                options={"xatol": 1e-12 * max(1.0, horizon)},
            )
            best = min(best, float(found.fun))
        out.append(best)
    return tuple(out)


def worst_case_bound(scenario: Setting) -> Array:
    """``K_i = min_t (kc_i(t) - |xd_i(t)|)`` over ``[0, horizon]``, per axis, in m.

    The minimum on the scenario's time grid (:meth:`Scenario.time_grid`, 400 samples per
    period of its fastest rate), refined by a bounded scalar minimiser between the grid's
    neighbours of the smallest sample: exact to the minimiser's tolerance wherever the minimum
    is a smooth one inside a grid cell, and never above the grid's minimum.
    """
    parts = (scenario.constraint, scenario.reference, scenario.horizon)
    try:
        return np.array(_worst_case(*parts))
    except TypeError:  # a shape that cannot be hashed is computed afresh each time
        return np.array(_worst_case.__wrapped__(*parts))


class ConstantBarrier(Design):
    """The symmetric log barrier with constant worst-case limits (the paper's refs. [11]-[12])."""

    name = "constant-barrier"
    summary = (
        "symmetric log barrier on z with constant limits K_i = min_t (kc_i(t) - |xd_i(t)|), "
        "the earlier approach the paper improves on"
    )
    condition = "constant-barrier condition |z_i(0)| < K_i"
    has_barrier = True
    barrier_is_constraint = False

    def limits(
        self, scenario: Setting, constraint: ConstraintSample, reference: ReferenceSample
    ) -> BarrierLimits:
        """``k_a = k_b = K``, constant: every rate is zero."""
        return _constant(worst_case_bound(scenario), reference.xd)

    def constants(self, scenario: Setting) -> tuple[float, float]:
        """``K`` per axis."""
        k = worst_case_bound(scenario)
        return (float(k[0]), float(k[1]))

    def shape(self, xi: Array) -> Array:
        """``E = -1/2 log(1 - xi^2) = 1/2 log(K^2 / (K^2 - z^2))``."""
        return _log_barrier(xi)

    def shape_slope(self, xi: Array) -> Array:
        """``E' = xi / (1 - xi^2)``."""
        return _log_barrier_slope(xi)

    def shape_slope_at(self, xi: Array, gap: Array) -> Array:
        """``E' = xi / (gap (2 - gap))``, ``gap = 1 - |xi|``."""
        return _log_barrier_slope_at(xi, gap)

    def start_box(self, setting: Setting) -> tuple[Array, Array]:
        """``|x_i(0) - xd_i(0)| < K_i``."""
        xd0 = setting.reference.sample(np.array([0.0])).xd[0]
        return xd0, worst_case_bound(setting)

    def _refusal(self, axis: int, offset: float, half: float) -> str:
        i = axis + 1
        return (
            f"|z_{i}(0)| = {abs(offset):.6g} m is not below K_{i} = {half:.6g} m "
            f"= min_t (kc_{i}(t) - |xd_{i}(t)|)"
        )


class Quadratic(Design):
    """The same adaptive backstepping with ``V1 = 1/2 sum (z_i / s_i)^2``: no barrier."""

    name = "quadratic"
    summary = (
        "quadratic V1 = 1/2 sum (z_i / s_i)^2 with s_i = kc_i(0), no barrier: the same "
        "backstepping and adaptation"
    )
    condition = "condition (33)"
    has_barrier = False
    barrier_is_constraint = False
    not_applicable = frozenset({"barrier"})

    def limits(
        self, scenario: Setting, constraint: ConstraintSample, reference: ReferenceSample
    ) -> BarrierLimits:
        """``k_a = k_b = s``, the fixed scale ``kc(0)``."""
        return _constant(np.asarray(self.constants(scenario)), reference.xd)

    def constants(self, scenario: Setting) -> tuple[float, float]:
        """The scale ``s_i = kc_i(0)``."""
        kc0 = _box_at_start(scenario)[1]
        return (float(kc0[0]), float(kc0[1]))

    def shape(self, xi: Array) -> Array:
        """``E = xi^2 / 2``."""
        out: Array = 0.5 * xi**2
        return out

    def shape_slope(self, xi: Array) -> Array:
        """``E' = xi``."""
        return xi

    def start_box(self, setting: Setting) -> tuple[Array, Array]:
        """``|x_i(0)| < kc_i(0)``, (33): the region Assumption 1 covers."""
        return _box_at_start(setting)


DESIGNS: dict[str, Design] = {
    d.name: d for d in (TimeVaryingAsymmetricBarrier(), ConstantBarrier(), Quadratic())
}
"""Controller designs by name; ``tv-asymmetric-blf`` (the paper's) is the default."""


#: The entry-point group through which an installed package adds a design: each entry
#: (``NAME = "module:attr"``) names a :class:`Design` subclass or instance, which must meet
#: the conditions of :func:`check_design` to be offered.
DESIGN_PLUGINS = "blf_harness.designs"

#: Where :func:`check_design` evaluates a shape: ``|xi| <= 0.999`` for a barrier, ``|xi| <= 3``
#: without one, 2,001 points each.
CHECK_POINTS = 2001
#: The finite-difference step of the slope check, relative to ``max(1, |xi|)``: the central
#: difference's truncation error (``h^2 |E^(3)| / 6``) and its rounding (``~ eps |E| / h``)
#: balance near ``h ~ eps^(1/3) ~ 6e-6``.
SLOPE_STEP = 6e-6
#: How much a barrier's shape must grow between ``|xi| = 0.9`` and ``1 - 1e-12`` (the log
#: barrier grows 16-fold; a shape bounded at the barrier, such as ``xi^2 / 2``, 1.2-fold).
BARRIER_GROWTH = 10.0


def check_design(design: Design) -> None:
    """Refuse a design that the derivation of this module does not cover, naming the condition.

    Every design is checked on :data:`CHECK_POINTS` values of ``xi`` for: ``E(0) = 0``;
    ``E(xi) > 0`` for ``xi != 0``; ``xi E'(xi) >= 0`` (so that ``rho`` of (32) is
    dissipated); ``E'`` the derivative of ``E``, against central differences of step
    :data:`SLOPE_STEP` whose error is estimated by the differences at twice the step (a
    design whose coupling ``g = -E'/k`` is not ``-dV1/dz`` does not cancel the term of (27));
    its forms that take the exact gap ``1 - |xi|`` (``shape_at``, ``shape_slope_at``) the same
    functions (:func:`_check_exact_forms`); and, if it claims a barrier, a shape that grows
    :data:`BARRIER_GROWTH`-fold toward it.

    Raises
    ------
    ScenarioError
        Naming the design, the condition, the ``xi`` and the values that break it.
    """
    name = getattr(design, "name", None)
    if not isinstance(name, str) or not name or any(c.isspace() for c in name):
        raise ScenarioError("design name", f"{name!r} is not a name (one word, no spaces)")
    where = f"design {name!r}"
    edge = 0.999 if design.has_barrier else 3.0
    xi = np.linspace(-edge, edge, CHECK_POINTS)
    with np.errstate(all="ignore"):
        shape = np.asarray(design.shape(xi), dtype=float)
        slope = np.asarray(design.shape_slope(xi), dtype=float)
        zero = float(np.asarray(design.shape(np.zeros(1)), dtype=float)[0])
    if shape.shape != xi.shape or slope.shape != xi.shape:
        raise ScenarioError("design shape", f"{where}: E and E' must map an array to its shape")
    bad = ~(np.isfinite(shape) & np.isfinite(slope))
    if bad.any():
        at = float(xi[np.argmax(bad)])
        raise ScenarioError("design shape", f"{where}: E or E' is not finite at xi = {at:.6g}")
    if abs(zero) > 1e-12:
        raise ScenarioError("design condition E(0) = 0", f"{where}: E(0) = {zero:.6g}")
    positive = (shape > 0) | (xi == 0)
    if not positive.all():
        k = int(np.argmin(positive))
        raise ScenarioError(
            "design condition E(xi) > 0 for xi != 0", f"{where}: E({xi[k]:.6g}) = {shape[k]:.6g}"
        )
    if np.any(xi * slope < 0):
        k = int(np.argmax(xi * slope < 0))
        raise ScenarioError(
            "design condition xi E'(xi) >= 0", f"{where}: E'({xi[k]:.6g}) = {slope[k]:.6g}"
        )
    inner = np.abs(xi) <= edge - 4 * SLOPE_STEP * max(1.0, edge)
    x, value = xi[inner], slope[inner]
    h = SLOPE_STEP * np.maximum(1.0, np.abs(x))
    with np.errstate(all="ignore"):
        stencil = [np.asarray(design.shape(x + k * h), dtype=float) for k in (1, -1, 2, -2)]
        one = (stencil[0] - stencil[1]) / (2 * h)
        two = (stencil[2] - stencil[3]) / (4 * h)
    eps = float(np.finfo(float).eps)
    # The truncation error of `one` is a quarter of that of `two`, so |one - two| is three
    # times it. Each difference rounds by about eps times the values it differences, over its
    # width: at most 2 eps max|E| / h over the stencil's points (not E at the centre, which
    # next to xi = 0 may be 1e10 times smaller than E at xi +- h); E' itself by eps |E'|.
    largest = np.max(np.abs(stencil), axis=0)
    rounding = 4 * eps * largest / h + 4 * eps * np.abs(value)
    allowed = 10.0 * (np.abs(one - two) + rounding)
    miss = ~(np.abs(value - one) <= allowed)
    if miss.any():
        k = int(np.argmax(miss))
        raise ScenarioError(
            "design condition E' = dE/dxi",
            f"{where}: E'({x[k]:.6g}) = {value[k]:.6g} but dE/dxi = {one[k]:.6g} "
            f"(central differences; allowed {allowed[k]:.2g})",
        )
    _check_exact_forms(design, where, xi, shape, slope)
    if design.has_barrier:
        grown = np.asarray(design.shape(np.array([0.9, 1 - 1e-12])), dtype=float)
        if not grown[1] >= BARRIER_GROWTH * grown[0]:
            raise ScenarioError(
                "design condition: a barrier at |xi| = 1",
                f"{where}: E(0.9) = {grown[0]:.6g}, E(1 - 1e-12) = {grown[1]:.6g}: it does not "
                f"grow {BARRIER_GROWTH:g}-fold toward the barrier it claims",
            )


#: The largest power of ``1 - xi^2`` a shape's forms are checked for (:func:`check_design`):
#: the rational barrier's slope ``2 xi / (1 - xi^2)^2`` has two.
FORM_POWER = 8
#: The rounding depth allowed to the rest of a shape's formula, in units of ``eps``.
FORM_DEPTH = 16


def _check_exact_forms(design: Design, where: str, xi: Array, shape: Array, slope: Array) -> None:
    """A form that uses the exact gap must be the same function as the form of ``xi``.

    That is, ``shape_at(xi, 1 - |xi|) = shape(xi)`` and ``shape_slope_at(xi, 1 - |xi|) =
    shape_slope(xi)`` to rounding.

    The two forms differ by how ``w = 1 - xi^2`` is formed: from ``xi`` it rounds by ``eps
    xi^2`` before the subtraction, from ``gap (2 - gap)`` (``gap = 1 - |xi|`` exact by
    Sterbenz's lemma for ``|xi| >= 1/2``) by ``2 eps w``: at most ``3 eps`` in all (``w, xi^2
    <= 1``), ``3 eps / w`` relative. Through ``dE/dw = -E'(xi) / (2 xi)`` that moves ``E`` by
    at most ``1.5 eps |E' / xi|``; a slope that is ``xi`` times a power ``p`` of ``w`` (the log
    barrier's ``p = -1``, the rational's ``-2``; :data:`FORM_POWER` at most) moves by ``3 eps
    |p| / w`` of itself. The rest of each formula rounds by at most :data:`FORM_DEPTH` ``eps``
    of its value.
    """
    gap = 1.0 - np.abs(xi)
    eps = float(np.finfo(float).eps)
    with np.errstate(all="ignore"):
        per_xi = np.where(xi != 0, np.abs(slope / xi), 0.0)
        allowed_shape = eps * (2.0 * per_xi + 2 * FORM_DEPTH * np.abs(shape))
        allowed_slope = eps * (3.0 * FORM_POWER / np.abs(1.0 - xi**2) + 2 * FORM_DEPTH)
        pairs = (
            ("shape_at", "E", np.asarray(design.shape_at(xi, gap), float), shape, allowed_shape),
            (
                "shape_slope_at",
                "E'",
                np.asarray(design.shape_slope_at(xi, gap), float),
                slope,
                allowed_slope * np.abs(slope),
            ),
        )
    for method, symbol, exact, plain, allowed in pairs:
        miss = ~(np.abs(exact - plain) <= allowed)
        if miss.any():
            k = int(np.argmax(miss))
            raise ScenarioError(
                f"design condition {method}(xi, 1 - |xi|) = {symbol}(xi)",
                f"{where}: {method}({xi[k]:.6g}, {gap[k]:.6g}) = {exact[k]:.10g} but "
                f"{symbol}({xi[k]:.6g}) = {plain[k]:.10g}, more than rounding apart "
                f"({allowed[k]:.2g}; a {method} inherited from another shape?)",
            )


@functools.cache
def _plugins() -> tuple[dict[str, Design], dict[str, str]]:
    from importlib.metadata import entry_points

    offered: dict[str, Design] = {}
    refused: dict[str, str] = {}
    # By name: the order of installed distributions differs from one environment to the next.
    for entry in sorted(entry_points(group=DESIGN_PLUGINS), key=lambda e: (e.name, e.value)):
        try:
            loaded = entry.load()
            design = loaded() if isinstance(loaded, type) else loaded
            if not isinstance(design, Design):
                raise ScenarioError("design plug-in", f"{entry.value} is not a Design")
            check_design(design)
            if design.name in DESIGNS or design.name in offered:
                raise ScenarioError("design name", f"{design.name!r} is taken")
        except ScenarioError as error:
            refused[entry.name] = str(error)
            continue
        except Exception as error:  # a plug-in that cannot even load is refused, not fatal
            refused[entry.name] = f"{entry.value} could not be loaded: {error!r}"
            continue
        offered[design.name] = design
    return offered, refused


def register_design(design: Design) -> None:
    """Offer a design in this process as an installed plug-in's is offered.

    This is for a notebook or a benchmark; a package declares :data:`DESIGN_PLUGINS` so that
    every process knows it.

    Raises
    ------
    ScenarioError
        If it breaks a condition of :func:`check_design`, or its name is taken.
    """
    check_design(design)
    if design.name in designs():
        raise ScenarioError("design name", f"{design.name!r} is taken")
    _plugins()[0][design.name] = design


def designs() -> dict[str, Design]:
    """Every design a scenario may name: :data:`DESIGNS`, then the installed plug-ins'.

    Of the plug-ins' designs (:data:`DESIGN_PLUGINS`), only those that meet
    :func:`check_design` are named.
    """
    return {**DESIGNS, **_plugins()[0]}


def refused_designs() -> dict[str, str]:
    """The installed plug-ins refused, by entry-point name: why (the condition named)."""
    return dict(_plugins()[1])


def offered_design(name: str) -> Design:
    """The design a scenario may name ``name``.

    Raises
    ------
    ScenarioError
        For a refused plug-in (naming its condition) or an unknown name (naming the known).
    """
    offered = designs()
    if name in offered:
        return offered[name]
    refused = refused_designs()
    if name in refused:
        raise ScenarioError("controller design", f"{name!r} is refused: {refused[name]}")
    raise ScenarioError(
        "controller design", f"unknown design {name!r}; known: {', '.join(offered)}"
    )


def design_of(scenario: Named) -> Design:
    """The design a scenario runs (read once per right-hand side evaluation: no table built)."""
    return DESIGNS.get(scenario.design) or _plugins()[0][scenario.design]


__all__ = [
    "DEFAULT",
    "DESIGNS",
    "ConstantBarrier",
    "Design",
    "Quadratic",
    "TimeVaryingAsymmetricBarrier",
    "check_design",
    "design_of",
    "designs",
    "offered_design",
    "refused_designs",
    "register_design",
    "worst_case_bound",
]
