"""The designs of controller/designs.py: their energies, couplings, bounds and start conditions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from controller import (
    Circle,
    EllipseConstraint,
    Lissajous,
    Scenario,
    ScenarioError,
    closed_loop,
    designs,
    vector_field,
)
from controller.designs import DESIGNS, Quadratic, worst_case_bound

NAMES = list(DESIGNS)


def start_for(design: str, **changes: object) -> Scenario:
    """A scenario of ``design`` started at rest at ``xd(0)``, which every design admits."""
    reference = changes.get("reference", Circle())
    xd0 = reference.sample(np.array([0.0])).xd[0]  # type: ignore[attr-defined]
    return Scenario(
        law="sign-corrected",
        design=design,
        initial_position=(float(xd0[0]), float(xd0[1])),
        **changes,  # type: ignore[arg-type]
    )


SETTINGS = {
    "static": {},
    "ellipse": {"constraint": EllipseConstraint()},
    "lissajous": {
        "reference": Lissajous(amplitude=(0.09, 0.07), rate=(0.7, 1.3), phase=(0.2, 1.0)),
        "constraint": EllipseConstraint(),
    },
}


def states_in_domain(
    scenario: Scenario, rng: np.random.Generator, count: int
) -> tuple[np.ndarray, np.ndarray]:
    """Random times and joint states whose end-effector lies inside the design's limits."""
    t = rng.uniform(0, scenario.horizon, count)
    reference, constraint = scenario.signals_at(t)
    limits = designs.design_of(scenario).limits(scenario, constraint, reference)
    share = rng.uniform(-0.95, 0.95, (count, 2))
    above = np.minimum(limits.k_b, constraint.kc - reference.xd)  # within the region
    below = np.minimum(limits.k_a, constraint.kc + reference.xd)
    x = reference.xd + np.where(share > 0, share * above, share * below)
    q = scenario.robot.inverse_kinematics(x, scenario.elbow)
    qdot = rng.normal(0, 1.0, (count, 2))
    theta_hat = rng.normal(1.0, 1.0, (count, 2))
    return t, np.column_stack((q, qdot, theta_hat))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("setting", list(SETTINGS))
def test_coupling_is_minus_the_slope_of_v1_by_finite_differences(
    name: str, setting: str, rng: np.random.Generator
) -> None:
    """``g_i = -dV1/dz_i``: central differences of ``V1`` in ``z_i`` at fixed time.

    Step ``h = 1e-6 k``: truncation ``h^2 |V1'''| / 6`` is ~1e-12 of ``|g|`` for ``|xi| <= 0.95``
    (``V1''' ~ 1/(k^3 (1 - xi)^3)``), rounding ``1e-16 |V1| / h`` ~1e-10 of ``|g|``; ``rtol =
    1e-6`` covers both by four decades.
    """
    scenario = start_for(name, **SETTINGS[setting])  # type: ignore[arg-type]
    design = designs.design_of(scenario)
    t = rng.uniform(0, scenario.horizon, 200)
    reference, constraint = scenario.signals_at(t)
    limits = design.limits(scenario, constraint, reference)
    share = rng.uniform(-0.95, 0.95, (t.size, 2))
    z = np.where(share > 0, share * limits.k_b, share * limits.k_a)
    g = design.coupling(z, limits)
    for axis in (0, 1):
        k = np.where(z[:, axis] > 0, limits.k_b[:, axis], limits.k_a[:, axis])
        h = 1e-6 * k
        step = np.zeros_like(z)
        step[:, axis] = h
        slope = (design.energy(z + step, limits) - design.energy(z - step, limits)) / (2 * h)
        assert_allclose(g[:, axis], -slope, rtol=1e-6, atol=1e-9 * np.abs(g).max())


def test_the_paper_design_is_the_code_of_section_three() -> None:
    """The registry's default evaluates (11), (31) exactly as controller/blf.py does."""
    from controller import blf

    scenario = Scenario()
    t = np.linspace(0, 30, 50)
    reference, constraint = scenario.signals_at(t)
    limits = designs.design_of(scenario).limits(scenario, constraint, reference)
    z = 0.5 * np.where(np.arange(50)[:, None] % 2, limits.k_b, -limits.k_a)
    design = DESIGNS[designs.DEFAULT]
    assert scenario.design == designs.DEFAULT
    assert_allclose(design.coupling(z, limits), blf.coupling(z, limits), rtol=1e-14)
    assert_allclose(design.energy(z, limits), blf.barrier_energy(z, limits), rtol=1e-14)


def test_worst_case_bound_on_the_paper_box_is_the_analytic_value() -> None:
    """``K_i = min_t (0.15 - 0.14 |cos|, |sin|) = 0.01`` m on Section IV-A."""
    assert_allclose(worst_case_bound(Scenario()), [0.01, 0.01], rtol=0, atol=1e-15)


def test_worst_case_bound_under_the_ellipse_matches_a_dense_search() -> None:
    """Against ``kc - |xd|`` at 2e6 times over one period of the circle.

    There the grid spacing is ``h = 4 pi / 2e6 = 6.3e-6`` s, so a smooth minimum is missed by at
    most ``h^2 / 8 max|f''|`` with ``|f''| < 1`` m/s^2 here: below 1e-11 m.
    """
    scenario = Scenario(constraint=EllipseConstraint(), horizon=4 * math.pi)
    t = np.linspace(0, 4 * math.pi, 2_000_001)
    reference = scenario.reference.sample(t)
    dense = np.min(scenario.constraint.limits(t, reference).kc - np.abs(reference.xd), axis=0)
    found = worst_case_bound(scenario)
    assert np.all(found <= dense + 1e-15)
    assert_allclose(found, dense, rtol=0, atol=1e-11)
    # Axis 2 is tightest where xd_1 = 0: kc_2 = 0.15, |xd_2| = 0.14.
    assert_allclose(found[1], 0.01, atol=1e-12)


def test_constant_barrier_refuses_the_papers_start_with_its_condition() -> None:
    with pytest.raises(
        ScenarioError, match=r"\|z_1\(0\)\| = 0.14 m is not below K_1 = 0.01 m"
    ) as e:
        Scenario(design="constant-barrier")
    assert e.value.assumption == "constant-barrier condition |z_i(0)| < K_i"
    Scenario(design="constant-barrier", initial_position=(0.149, 0.009))  # |z| < K: admitted


@pytest.mark.parametrize("name", ["tv-asymmetric-blf", "quadratic"])
def test_the_other_designs_refuse_a_start_outside_the_region(name: str) -> None:
    with pytest.raises(ScenarioError, match=r"condition \(33\): \|x_2\(0\)\| = 0.151"):
        Scenario(design=name, initial_position=(0.0, 0.151))


def test_unknown_designs_and_mutants_of_other_designs_are_refused() -> None:
    from verification.fastpath import MUTANTS

    with pytest.raises(ScenarioError, match="unknown design 'lqr'; known: tv-asymmetric-blf"):
        Scenario(design="lqr")
    with pytest.raises(ScenarioError, match="is a mutant of the tv-asymmetric-blf design"):
        start_for("quadratic").replace(law=MUTANTS[0].law)


@pytest.mark.parametrize("name", NAMES)
def test_alpha_is_the_derived_one_with_the_designs_damping(
    name: str, rng: np.random.Generator
) -> None:
    """``alpha = -kappa_z z^3 / k^2 + xd_dot - z S`` with ``S`` the design's damping, which is
    ``sqrt(lambda)`` for constant limits, as the closed loop evaluates it."""
    scenario = start_for(name, **SETTINGS["lissajous"])  # type: ignore[arg-type]
    t, y = states_in_domain(scenario, rng, 50)
    s = closed_loop.evaluate(scenario, t, y[:, 0:2], y[:, 2:4], y[:, 4:6])
    design = designs.design_of(scenario)
    k, _ = design.active_limit(s.z, s.limits)
    damping = design.damping(s.limits, scenario.gains.lam)
    if name != designs.DEFAULT:
        assert_allclose(damping, math.sqrt(scenario.gains.lam), rtol=1e-15)
    kz = np.asarray(scenario.gains.Kz)
    expected = -kz * s.z**3 / k**2 + s.xd_dot - s.z * damping
    assert_allclose(s.alpha, expected, rtol=1e-12, atol=1e-15)


def closed_loop_rates(
    scenario: Scenario, t: np.ndarray, y: np.ndarray, step: float
) -> tuple[np.ndarray, np.ndarray]:
    """``V1_dot``, ``V2_dot`` by central differences along the closed loop's tangent at ``y``.

    ``V(t + h, y + h f) - V(t - h, y - h f)``: the tangent leaves the trajectory by ``O(h^2)``
    symmetrically, so the quotient is ``V_dot + O(h^2)``.
    """
    field = vector_field(scenario, t, y)

    def energies(sign: float) -> tuple[np.ndarray, np.ndarray]:
        moved = y + sign * step * field
        s = closed_loop.evaluate(
            scenario, t + sign * step, moved[:, 0:2], moved[:, 2:4], moved[:, 4:6]
        )
        return s.V1, s.V2

    (v1p, v2p), (v1m, v2m) = energies(1.0), energies(-1.0)
    return (v1p - v1m) / (2 * step), (v2p - v2m) / (2 * step)


def derived_rates(scenario: Scenario, t: np.ndarray, y: np.ndarray) -> dict[str, np.ndarray]:
    """``V1_dot`` and ``V2_dot`` of a design with constant limits (docs/explanation/designs.md)."""
    design = designs.design_of(scenario)
    s = closed_loop.evaluate(scenario, t, y[:, 0:2], y[:, 2:4], y[:, 4:6])
    kz, kv = np.asarray(scenario.gains.Kz), np.asarray(scenario.gains.Kv)
    rho = design.dissipation(s.xi, kz)
    damping = design.damping(s.limits, scenario.gains.lam) * s.xi * design.shape_slope(s.xi)
    slope = design.slope(s.z, s.limits)
    v1_dot = np.sum(-rho - damping + slope * s.v, axis=1)
    v2_dot = np.sum(-rho - damping - kv * s.v**2, axis=1)
    return {"V1": v1_dot, "V2": v2_dot, "scale": np.sum(rho + damping + kv * s.v**2, axis=1)}


def identity_excess(scenario: Scenario, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``|V_dot (differences) - V_dot (derived)| / allowance`` for V1 and V2; above 1 fails.

    Step ``h = 1e-5`` s: truncation ``h^2 |V'''| / 6`` and rounding ``1e-16 |V| / h``, each
    below 1e-9 of ``|V|`` here; the allowance is ``1e-6`` of the size of the terms compared plus
    ``1e-9 (1 + |V2|)``.
    """
    v1_fd, v2_fd = closed_loop_rates(scenario, t, y, 1e-5)
    derived = derived_rates(scenario, t, y)
    s = closed_loop.evaluate(scenario, t, y[:, 0:2], y[:, 2:4], y[:, 4:6])
    allowance = 1e-6 * (derived["scale"] + np.abs(v1_fd) + np.abs(v2_fd)) + 1e-9 * (1 + s.V2)
    return np.maximum(
        np.abs(v1_fd - derived["V1"]) / allowance, np.abs(v2_fd - derived["V2"]) / allowance
    )


def along_motion(name: str) -> tuple[Scenario, np.ndarray, np.ndarray]:
    """States along a simulated run of the design (paper-static, sign-corrected, from xd(0)
    pushed off it so that z and v are not small)."""
    from verification import simulate

    scenario = start_for(name, horizon=6.0)
    x0 = np.asarray(scenario.initial_position) + np.array([-0.006, 0.004])
    scenario = scenario.replace(initial_position=(float(x0[0]), float(x0[1])))
    trace = simulate(scenario)
    assert trace.status.completed
    pick = np.linspace(1, len(trace.t) - 2, 60).astype(int)
    y = np.column_stack((trace.q, trace.qdot, trace.theta_hat))[pick]
    return scenario, trace.t[pick], y


@pytest.mark.parametrize("name", ["constant-barrier", "quadratic"])
def test_baseline_energy_rates_are_the_derived_ones_along_its_own_motion(name: str) -> None:
    """(19)/(22) and (32) of each baseline hold with equality (docs/explanation/designs.md)."""
    scenario, t, y = along_motion(name)
    assert np.all(identity_excess(scenario, t, y) <= 1.0)


def test_the_identity_fails_when_quadratic_gets_the_barriers_coupling(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The check above can fail: with the log barrier's ``g`` in the quadratic design's control
    law, ``V2_dot`` gains ``v^T (g_barrier - g)`` and the identity breaks."""
    scenario, t, y = along_motion("quadratic")

    def barrier_coupling(self: Quadratic, z: np.ndarray, limits: object) -> np.ndarray:
        k = np.where(z > 0, limits.k_b, limits.k_a)  # type: ignore[attr-defined]
        xi = z / k
        out: np.ndarray = -xi / (k * (1 - xi**2))
        return out

    monkeypatch.setattr(Quadratic, "coupling", barrier_coupling)
    assert np.max(identity_excess(scenario, t, y)) > 10.0


@pytest.mark.parametrize("name", NAMES)
def test_states_outside_a_barrier_are_outside_the_vector_fields_domain(
    name: str, rng: np.random.Generator
) -> None:
    """Past ``|xi| = 1`` a barrier design is undefined (``nan``); the quadratic design is not."""
    scenario = start_for(name)
    t, y = states_in_domain(scenario, rng, 5)
    assert np.all(np.isfinite(vector_field(scenario, t, y)))
    reference, constraint = scenario.signals_at(t)
    limits = designs.design_of(scenario).limits(scenario, constraint, reference)
    x = reference.xd + 1.001 * limits.k_b
    x = np.clip(x, -0.2, 0.2)  # stays reachable for the paper's arm
    y[:, 0:2] = scenario.robot.inverse_kinematics(x, scenario.elbow)
    outside = np.isnan(vector_field(scenario, t, y)).all(axis=1)
    assert outside.all() if DESIGNS[name].has_barrier else not outside.any()


def test_worst_case_bound_of_a_shape_that_cannot_be_hashed() -> None:
    from controller import StaticBox

    class Unhashable(StaticBox):
        __hash__ = None  # type: ignore[assignment]

    scenario = Scenario(constraint=Unhashable())
    with pytest.raises(TypeError):
        hash(scenario.constraint)
    assert_allclose(worst_case_bound(scenario), [0.01, 0.01], atol=1e-15)


def test_the_log_barriers_slope_at_the_barrier_is_infinite_without_a_warning() -> None:
    """A run stopped at the barrier ends on ``|xi| = 1``; its last signals are computed there,
    where ``E'(xi) = xi / (1 - xi^2)`` is infinite, as ``V1`` is, and nothing is warned."""
    import warnings

    shape = DESIGNS["tv-asymmetric-blf"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        slope = shape.shape_slope(np.array([-1.0, 0.5, 1.0]))
    assert slope[0] == -math.inf and slope[2] == math.inf
    assert slope[1] == pytest.approx(0.5 / 0.75)
