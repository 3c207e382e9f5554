"""controller/'s code on sympy symbols, and the identity check, against doubles and by hand."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from flint import arb
from numpy.testing import assert_allclose

from controller import Robot, paper_static
from verification.proofs import (
    Symbolic,
    Undecided,
    evaluate_expression,
    inertia_invariants,
    objects,
    precision,
    trig_variables,
    vanishes,
)
from verification.properties import random_workspace

q1, q2, x = sp.symbols("q1 q2 x", real=True)


def test_an_identity_in_angles_vanishes_and_a_non_identity_does_not() -> None:
    assert vanishes(sp.sin(q1) ** 2 + sp.cos(q1) ** 2 - 1, [q1, q2])[0]
    sum_rule = sp.sin(q1 + q2) - sp.sin(q1) * sp.cos(q2) - sp.cos(q1) * sp.sin(q2)
    assert vanishes(sum_rule, [q1, q2])[0]
    assert not vanishes(sp.sin(q1) ** 2 - sp.cos(q1) ** 2, [q1, q2])[0]
    zero, denominator = vanishes(
        sp.cos(q1) / sp.sin(q2) - sp.cos(q1) * sp.sin(q2) / (1 - sp.cos(q2) ** 2), [q1, q2]
    )
    assert zero and denominator.has(sp.sin(q2))


def test_a_double_enters_as_the_rational_it_is() -> None:
    assert Symbolic(0.1).expr == sp.Rational(0.1) != sp.Rational(1, 10)
    assert (Symbolic(x) * 0.5).expr == x / 2


def test_a_comparison_is_decided_on_the_whole_domain_or_refused() -> None:
    inside = Symbolic(x, (x, sp.Interval.open(-1, 1)))
    assert abs(inside) < 1.0 and not abs(inside) >= 1.0
    with pytest.raises(Undecided):
        _ = abs(inside) >= 0.9
    with pytest.raises(Undecided):
        _ = Symbolic(x) < 1


def test_controllers_task_inertia_on_symbols_is_its_double_evaluation() -> None:
    """The sympy expression controller/'s code builds, evaluated at a state, against the same
    code on doubles: the symbolic route computes what the controller computes."""
    robot, q = Robot(), np.array([0.4, 1.1])
    mx = robot.task_inertia(objects([Symbolic(q1), Symbolic(q2)]))
    at = {q1: sp.Float(q[0], 30), q2: sp.Float(q[1], 30)}
    value = np.array([[float(mx[i, j].expr.evalf(30, subs=at)) for j in (0, 1)] for i in (0, 1)])
    assert_allclose(value, robot.task_inertia(q), rtol=1e-13)


def test_the_reduced_invariants_are_controllers_trace_and_determinant() -> None:
    """tr Mx and det Mx as sympy reduced them, in balls, against numpy on controller/'s Mx at
    400 states of the workspace: a second derivation of what the inertia proof bounds."""
    robot = Robot()
    space = random_workspace(paper_static(), n=400, seed=3)
    trace, det, denominator = inertia_invariants(robot)
    (s1, c1), (s2, c2) = trig_variables(sp.symbols("q1 q2", real=True))
    mx = robot.task_inertia(space.q)
    with precision(128):
        for k in range(len(space.q)):
            a, b = space.q[k]
            values = {
                s1: arb(np.sin(a)),
                c1: arb(np.cos(a)),
                s2: arb(np.sin(b)),
                c2: arb(np.cos(b)),
            }
            got = [float(evaluate_expression(e, values).mid()) for e in (trace, det)]
            assert_allclose(got, [np.trace(mx[k]), np.linalg.det(mx[k])], rtol=1e-12)
            assert not evaluate_expression(denominator, values).contains(0)
