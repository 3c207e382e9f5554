"""The steps (19)-(32) of the proof of Theorem 1 at sampled states, against finite differences.

The rates of ``V1``, ``V2`` and ``alpha`` along the flow come from one evaluation of a nine-point
stencil per sample (:func:`_flow_rates`); each step of the derivation is then an identity or an
inequality between them and the terms of Section III (:func:`_proof_checks`), with the coupling
(31) checked by differences in space (:func:`_coupling_check`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, TypeVar, cast

import numpy as np
from numpy.typing import NDArray

from controller import Scenario
from controller.designs import design_of
from controller.robot import matvec
from verification.properties._closed_loop import KERNEL, Implementation, _moved, _pairs
from verification.properties._tolerances import FD_STEP, FD_TOLERANCE, ROUNDING, position_size
from verification.properties._verdict import Verdict, _worst_sample
from verification.scenarios import SampledStates

Array = NDArray[np.float64]
_T = TypeVar("_T", bound=np.generic)


#: The offsets ``k`` of the stencil points ``(t + k h, y + k h f)`` of :func:`_flow_rates`.
_OFFSETS = range(-4, 5)


@dataclass(frozen=True)
class _Stencil:
    """The closed loop's signals at the stencil points of every sample, by offset ``k``.

    ``rows[k]`` holds every signal at offset ``k``; ``parts[i][k]`` is ``V1_i(xi_i)`` and
    ``sides[i][k]`` whether ``z_i > 0`` there, for axis ``i`` (``"1"``, ``"2"``): once for both
    steps ``h`` and ``2h``.
    """

    count: int
    step: float
    rows: dict[int, dict[str, Array]]
    parts: dict[str, dict[int, Array]]
    sides: dict[str, dict[int, NDArray[np.bool_]]]


def _split(values: NDArray[_T], count: int) -> dict[int, NDArray[_T]]:
    """Values stacked offset by offset (``count`` rows each), by offset."""
    return {k: values[j * count : (j + 1) * count] for j, k in enumerate(_OFFSETS)}


def _stencil(
    scenario: Scenario,
    states: SampledStates,
    field_: Array,
    step: float,
    implementation: Implementation,
) -> _Stencil:
    """The signals at every stencil point of every sample, along the field ``field_``."""
    design = design_of(scenario)
    # One evaluation of every stencil point: the signals are row by row, so the same values
    # as one call per offset, without nine calls' overhead.
    count = len(states.t)
    stacked = implementation.signals(
        scenario,
        np.concatenate([states.t + k * step for k in _OFFSETS]),
        np.concatenate([states.y + k * step * field_ for k in _OFFSETS]),
    )
    columns = {name: _split(values, count) for name, values in stacked.items()}
    rows = {k: {name: column[k] for name, column in columns.items()} for k in _OFFSETS}
    parts = {axis: _split(design.shape(stacked["xi" + axis]), count) for axis in ("1", "2")}
    sides = {axis: _split(stacked["z" + axis] > 0, count) for axis in ("1", "2")}
    return _Stencil(count, step, rows, parts, sides)


def _central(values: dict[int, Array], m: int, step: float) -> Array:
    """The central difference of ``values`` (by offset) with step ``m h``."""
    out: Array = (values[m] - values[-m]) / (2 * m * step)
    return out


def _keeps(side: dict[int, NDArray[np.bool_]], span: tuple[int, ...]) -> Array:
    """Where ``z_i`` is on one side of 0 at every offset of ``span``."""
    out: Array = np.all([side[k] == side[span[0]] for k in span], axis=0)
    return out


def _v1_rate(stencil: _Stencil, m: int) -> Array:
    """``V1_dot`` with step ``m h``.

    Per axis it is central where ``z_i`` keeps its side over the stencil, else forward or backward
    on the side it keeps (central if neither does).
    """
    step = stencil.step
    total = np.zeros(stencil.count)
    for axis in ("1", "2"):
        part, side = stencil.parts[axis], stencil.sides[axis]
        forward = (-3 * part[0] + 4 * part[m] - part[2 * m]) / (2 * m * step)
        backward = (3 * part[0] - 4 * part[-m] + part[-2 * m]) / (2 * m * step)
        total += np.where(
            _keeps(side, (-m, 0, m)),
            _central(part, m, step),
            np.where(
                _keeps(side, (0, m, 2 * m)),
                forward,
                np.where(_keeps(side, (-2 * m, -m, 0)), backward, _central(part, m, step)),
            ),
        )
    return total


def _smooth_rates(stencil: _Stencil, m: int) -> tuple[Array, Array]:
    """The rates of ``V2 - V1`` and of ``alpha`` with step ``m h``.

    They are central differences: both are C2 at ``z = 0``.
    """
    rows, step = stencil.rows, stencil.step
    rest = _central({k: rows[k]["V2"] - rows[k]["V1"] for k in _OFFSETS}, m, step)
    alpha = np.column_stack(
        [_central({k: rows[k]["alpha" + axis] for k in _OFFSETS}, m, step) for axis in ("1", "2")]
    )
    return rest, alpha


def _inherited_rounding(scenario: Scenario, stencil: _Stencil) -> Array:
    """The rounding ``V1`` inherits from ``z``, in units of ``ROUNDING``.

    ``V1 ~ z^2 / 2k^2`` inherits the rounding of ``z = x - xd``, ``ROUNDING position_size``,
    times ``dV1/dz ~ |z| / k^2`` at each point of the stencil: near ``z = 0`` that, not
    ``ROUNDING |V1|``, is ``V1``'s own rounding (at the centre ``z`` may be 0 while the points
    around it are not).
    """
    rows = stencil.rows
    centre = rows[0]
    size = position_size(scenario, np.column_stack((centre["xd1"], centre["xd2"])))
    # cast: sum() of arrays is typed Any | 0; over two axes it is an array.
    return cast(
        Array,
        sum(
            np.max([np.abs(rows[k]["z" + a]) for k in _OFFSETS], axis=0)
            / np.minimum(centre["ka" + a], centre["kb" + a]) ** 2
            * size[:, i]
            for i, a in enumerate(("1", "2"))
        ),
    )


def _flow_rates(
    scenario: Scenario,
    states: SampledStates,
    field_: Array,
    step: float,
    implementation: Implementation,
) -> tuple[dict[str, Array], dict[str, Array]]:
    """``V1_dot``, ``V2_dot`` and ``alpha_dot`` along the flow, and their estimated errors.

    Second-order differences with steps ``h`` and ``2h``; the error returned is ``|D(h) - D(2h)|``
    (three times the Richardson estimate of ``D(h)``'s truncation error) plus the rounding
    ``ROUNDING |f| / h`` of differencing values of size ``|f|`` (for ``V1`` also the rounding
    it inherits from ``z``, which dominates near ``z = 0``). ``V1 = sum_i V1_i(xi_i)``
    is only C1 where ``z_i`` changes sign (its second derivative jumps from ``1/ka_i^2`` to
    ``1/kb_i^2``), so each ``V1_i`` uses the central stencil when ``z_i`` keeps its side over it,
    else a one-sided stencil that stays on one side (:func:`_v1_rate`). ``V2 - V1`` and
    ``alpha`` are C2 at ``z = 0`` and use the central stencil (:func:`_smooth_rates`).
    """
    stencil = _stencil(scenario, states, field_, step, implementation)
    fine, coarse = _v1_rate(stencil, 1), _v1_rate(stencil, 2)
    (rest_fine, alpha_fine), (rest_coarse, alpha_coarse) = (
        _smooth_rates(stencil, 1),
        _smooth_rates(stencil, 2),
    )
    rates = {"V1": fine, "V2": fine + rest_fine, "alpha": alpha_fine}
    noise = ROUNDING / step
    centre = stencil.rows[0]
    alpha_0 = np.column_stack((centre["alpha1"], centre["alpha2"]))
    v1_noise = noise * (np.abs(centre["V1"]) + _inherited_rounding(scenario, stencil))
    errors = {
        "V1": np.abs(fine - coarse) + v1_noise,
        "V2": np.abs(fine + rest_fine - coarse - rest_coarse)
        + noise * np.abs(centre["V2"])
        + v1_noise,
        "alpha": np.abs(alpha_fine - alpha_coarse) + noise * np.abs(alpha_0),
    }
    return rates, errors


def _proof_checks(
    scenario: Scenario, states: SampledStates, step: float, implementation: Implementation
) -> dict[str, tuple[Array, Array, Array]]:
    """Each step of the proof at each sample: ``(excess, scale, error)`` (see proof_steps)."""
    robot, gains = scenario.robot, scenario.gains
    count = len(states.t)
    field_ = implementation.field(scenario, states.t, states.y)
    centre = implementation.signals(scenario, states.t, states.y)
    rates, errors = _flow_rates(scenario, states, field_, step, implementation)
    v1_dot, v2_dot, alpha_dot = rates["V1"], rates["V2"], rates["alpha"]
    e1, e2 = errors["V1"], errors["V2"]

    reference, limits_ = scenario.signals_at(states.t)
    design = design_of(scenario)
    limits = design.limits(scenario, limits_, reference)
    z, v, alpha = _pairs(centre, "z"), _pairs(centre, "v"), _pairs(centre, "alpha")
    q, qdot, theta_hat = states.y[:, 0:2], states.y[:, 2:4], states.y[:, 4:6]
    jac = robot.jacobian(q)
    xdot = matvec(jac, qdot)
    k = np.where(z > 0, limits.k_b, limits.k_a)
    k_dot = np.where(z > 0, limits.k_b_dot, limits.k_a_dot)
    xi = z / k
    weight = design.slope(z, limits)
    kz = np.asarray(gains.Kz)
    checks: dict[str, tuple[Array, Array, Array]] = {}

    eq19 = np.sum(weight * (xdot - reference.xd_dot - z * k_dot / k), axis=1)
    # z = x - xd carries a rounding error ~ ROUNDING position_size, which (19) and (22) divide by
    # k^2: near z = 0 that, not the finite differences, sets what can be told apart from zero.
    speeds = np.abs(xdot) + np.abs(reference.xd_dot) + np.abs(z * k_dot / k)
    floor = np.sum(ROUNDING * position_size(scenario, reference.xd) / k**2 * speeds, axis=1)
    checks["(19)"] = (np.abs(v1_dot - eq19), np.abs(v1_dot) + np.abs(eq19), e1 + floor)
    # (21) as the controller uses it: with alpha of (20) as run, each axis' share of V1_dot
    # without v, w (alpha - xd_dot - z k_dot / k) + kz xi^4 / (1 - xi^2), equals
    # -xi^2 (S + k_dot / k) / (1 - xi^2), which (21) makes non-positive.
    rho_axes = design.dissipation(xi, kz)
    share = weight * (alpha - reference.xd_dot - z * k_dot / k) + rho_axes
    size = np.abs(weight) * (np.abs(alpha) + np.abs(reference.xd_dot) + np.abs(z * k_dot / k))
    size += rho_axes
    # Rounding: alpha carries ~ROUNDING |xd_dot| (alpha ~ xd_dot near z = 0), and z = x - xd
    # carries ROUNDING position_size, which the weight divides by k^2 as in (19).
    rounding = ROUNDING * (
        np.abs(weight) * (np.abs(alpha) + np.abs(reference.xd_dot))
        + position_size(scenario, reference.xd)
        / k**2
        * (np.abs(alpha - reference.xd_dot) + np.abs(z * k_dot / k))
    )
    worst = np.argmax(share / (FD_TOLERANCE * size + 2 * rounding + 1e-300), axis=1)
    pick = np.arange(count), worst
    checks["(21)"] = (share[pick], size[pick], rounding[pick])
    rho = np.sum(rho_axes, axis=1)
    cross = np.sum(weight * v, axis=1)
    checks["(22)"] = (v1_dot - (-rho + cross), np.abs(v1_dot) + rho + np.abs(cross), e1 + floor)
    theta = np.broadcast_to(robot.theta, q.shape)
    psi_theta = matvec(robot.regressor(alpha_dot, alpha, q, qdot), theta)
    psi_error = matvec(robot.regressor(errors["alpha"], 0 * alpha, q, qdot), theta)
    f = np.linalg.solve(np.swapaxes(jac, -1, -2), _pairs(centre, "tau")[..., None])[..., 0]
    adapt = np.sum((theta_hat - robot.theta) * field_[:, 4:6] / np.asarray(gains.Gamma), axis=1)
    eq27 = np.sum(v * (f - psi_theta), axis=1) + adapt + v1_dot
    scale27 = np.sum(np.abs(v * f) + np.abs(v * psi_theta), axis=1) + np.abs(adapt) + np.abs(v1_dot)
    error27 = e2 + e1 + np.sum(np.abs(v * psi_error), axis=1)
    checks["(27)"] = (np.abs(v2_dot - eq27), scale27 + np.abs(v2_dot), error27)
    damping = np.sum(np.asarray(gains.Kv) * v**2, axis=1)
    checks["(32)"] = (v2_dot + rho + damping, np.abs(v2_dot) + rho + damping, e2)
    checks["(31)"] = _coupling_check(scenario, states, centre, implementation)
    return checks


#: Step of the differences of ``V1`` in ``z_i`` for (31), as a share of the room ``z_i`` has on
#: its side (``k_i - |z_i|``, at most ``k_i``): the stencil ``+-2h`` stays inside the barrier.
COUPLING_STEP = 1e-4


def _coupling_check(
    scenario: Scenario,
    states: SampledStates,
    centre: dict[str, Array],
    implementation: Implementation,
) -> tuple[Array, Array, Array]:
    """(31), ``g_i = -dV1/dz_i``, for the coupling the kernel feeds back, per sample.

    The end-effector is moved along each axis by ``+-h`` and ``+-2h`` at fixed time
    (``h = COUPLING_STEP (k_i - |z_i|)``), and ``dV1/dz_i`` is the central difference over the
    ``z_i`` the kernel then sees. Its error is ``|D(h) - D(2h)|`` (truncation, and the kink
    of ``V1''`` at ``z_i = 0``, which makes ``D`` first-order there) plus the rounding of
    ``V1`` and of ``z`` (``ROUNDING |V1| / h`` and ``ROUNDING sum_j position_size_j |g_j| / h``:
    moving one axis through the kinematics moves the other by its rounding) and
    what ``g`` inherits from the rounding of ``z`` (``ROUNDING position_size |dg/dz|``, which
    dominates at ``z = 0``, as in (19)). The axis with the larger excess is reported.
    """
    x, z = _pairs(centre, "x"), _pairs(centre, "z")
    k = np.where(z > 0, _pairs(centre, "kb"), _pairs(centre, "ka"))
    g = _pairs(centre, "g")
    size = position_size(scenario, _pairs(centre, "xd"))
    excess, scale, error = (np.zeros_like(z) for _ in range(3))
    steps = [COUPLING_STEP * np.minimum(k[:, a] - np.abs(z[:, a]), k[:, a]) for a in (0, 1)]
    shifts = [(axis, m) for axis in (0, 1) for m in (-2, -1, 1, 2)]
    positions = []
    for axis, m in shifts:
        position = x.copy()
        position[:, axis] += m * steps[axis]
        positions.append(position)
    moved = dict(zip(shifts, _moved(scenario, states, positions, implementation), strict=True))
    for axis in (0, 1):
        h = steps[axis]
        values = {
            m: (
                moved[axis, m]["V1"],
                moved[axis, m][f"z{axis + 1}"],
                moved[axis, m][f"g{axis + 1}"],
            )
            for m in (-2, -1, 1, 2)
        }

        fine, coarse = (
            (values[m][0] - values[-m][0]) / (values[m][1] - values[-m][1]) for m in (1, 2)
        )
        # g itself inherits z's rounding through its own slope dg/dz (1/k^2 at z = 0).
        g_slope = np.abs(values[1][2] - values[-1][2]) / np.abs(values[1][1] - values[-1][1])
        noise = ROUNDING * (
            (np.abs(centre["V1"]) + np.sum(size * np.abs(g), axis=1)) / h + size[:, axis] * g_slope
        )
        excess[:, axis] = np.abs(g[:, axis] + fine)
        scale[:, axis] = np.abs(g[:, axis]) + np.abs(fine)
        error[:, axis] = np.abs(fine - coarse) + noise
    worst = np.argmax(excess / (FD_TOLERANCE * scale + 2 * error + 1e-300), axis=1)
    pick = np.arange(len(states.t)), worst
    return excess[pick], scale[pick], error[pick]


class _Last:
    """The inputs and result of the last :func:`_margins`.

    The i.i.d. phase asks for a draw's margins twice, for its verdict (:func:`proof_steps`) and for
    its tally per step (:func:`proof_margins`), and they are a pure function of the same objects.
    """

    key: ClassVar[tuple[object, ...] | None] = None
    value: ClassVar[dict[str, tuple[Array, Array, Array]]] = {}


def _margins(
    scenario: Scenario, states: SampledStates, step: float, implementation: Implementation
) -> dict[str, tuple[Array, Array, Array]]:
    """``(margin, excess, scale)`` of each step of the proof at each sample."""
    key = (scenario, states, step, implementation)  # the states by identity: arrays inside
    if _Last.key is not None and all(a is b for a, b in zip(_Last.key, key, strict=True)):
        return _Last.value
    out = {}
    checks = _proof_checks(scenario, states, step, implementation)
    for name, (excess, scale, error) in checks.items():
        tolerance = FD_TOLERANCE * scale + 2 * error + 1e-300
        out[name] = (np.maximum((tolerance - excess) / tolerance, -1e6), excess, scale)
    _Last.key, _Last.value = key, out
    return out


def proof_margins(
    scenario: Scenario,
    states: SampledStates,
    step: float = FD_STEP,
    implementation: Implementation = KERNEL,
) -> dict[str, Array]:
    """The margin of each step of the proof (``"(19)"``, ``"(21)"``, ...) at each sample."""
    found = _margins(scenario, states, step, implementation)
    return {name: margin for name, (margin, _, _) in found.items()}


def proof_steps(
    scenario: Scenario,
    states: SampledStates,
    step: float = FD_STEP,
    implementation: Implementation = KERNEL,
) -> Verdict:
    """Section III's derivation at sampled states, against finite differences along the flow.

    ``V1_dot`` and ``V2_dot`` are central differences of ``V1`` and ``V2`` along the closed-loop
    vector field of the law as run; against them: the identity (19), the inequality (21) as the
    controller's ``alpha`` uses it, the bound (22), the identity (27) (with the true rate of
    ``alpha`` and ``psi theta = Mx alpha_dot + Cx alpha``) and the bound (32). And (31): the
    coupling ``g`` the control law feeds back is ``-dV1/dz`` of the design's own ``V1``
    (:func:`_coupling_check`), which is what cancels the cross term of (22) in (27). Each allows
    ``FD_TOLERANCE`` of the size of the terms it compares plus twice their estimated error;
    margins are in units of that allowance.
    """
    candidates: list[tuple[Array, Callable[[int], str]]] = []
    for name, (margin, excess, scale) in _margins(scenario, states, step, implementation).items():

        def describe(j: int, name: str = name, excess: Array = excess, scale: Array = scale) -> str:
            return (
                f"{name} at sample {j} (t = {states.t[j]:.4g}): "
                f"excess {excess[j]:.3e}, scale {scale[j]:.3e}"
            )

        candidates.append((margin, describe))
    return _worst_sample("proof_steps", candidates, states.t)
