"""The branch-and-bound: proved, refuted at a certified point, stuck at the minimum width."""

from __future__ import annotations

import numpy as np
from flint import arb

from verification.proofs import (
    NOT_PROVED,
    PROVED,
    REFUTED,
    CounterPoint,
    Examined,
    Interval,
    Proof,
    ball,
    bisect,
)


def examine_square_above_two(box: np.ndarray) -> Examined:
    x = ball(box[0, 0], box[0, 1])
    value = x * x - 2
    return Examined(bool(value > 0), reason=value.str(radius=True))


def refute_square_above_two(box: np.ndarray) -> CounterPoint | None:
    for u in box[0]:
        value = arb(float(u)) ** 2 - 2
        if value <= 0:
            where = (Interval("x", float(u), float(u)),)
            return CounterPoint(where, "x^2 - 2", "> 0", value.str(radius=True))
    return None


def test_a_true_claim_is_proved_on_every_box() -> None:
    found = bisect(
        [np.array([[1.5, 3.0]])], examine_square_above_two, refute_square_above_two, 1e-6
    )
    assert found.status == PROVED and found.box is None and found.boxes >= 1


def test_a_false_claim_is_refuted_at_a_point_whose_ball_has_the_wrong_sign() -> None:
    found = bisect(
        [np.array([[1.0, 3.0]])], examine_square_above_two, refute_square_above_two, 1e-3
    )
    assert found.status == REFUTED and found.counterpoint is not None
    u = found.counterpoint.where[0].low
    assert (
        arb(u) ** 2 - 2 <= 0 and found.box is not None and found.box[0, 1] - found.box[0, 0] <= 1e-3
    )


def test_a_tight_claim_sticks_on_a_box_at_the_minimum_width() -> None:
    """x^2 >= 0 holds but its ball about 0 reaches below 0: not proved, never refuted."""

    def examine(box: np.ndarray) -> Examined:
        x = ball(box[0, 0], box[0, 1])
        return Examined(bool(x * x - 1e-30 >= 0))

    found = bisect([np.array([[-1.0, 1.0]])], examine, lambda box: None, 1e-4)
    assert found.status == NOT_PROVED and found.box is not None
    assert found.box[0, 0] <= 0 <= found.box[0, 1] and found.box[0, 1] - found.box[0, 0] <= 1e-4


def test_the_budget_ends_a_search_as_not_proved() -> None:
    found = bisect(
        [np.array([[-1.0, 1.0]])], lambda box: Examined(False), lambda box: None, 1e-12, max_boxes=7
    )
    assert found.status == NOT_PROVED and "budget" in found.reason and found.boxes == 7


def test_a_proved_box_with_a_loose_bound_is_split_down_to_the_minimum_width() -> None:
    widths = []

    def examine(box: np.ndarray) -> Examined:
        widths.append(box[0, 1] - box[0, 0])
        return Examined(True, bound=float(box[0, 0]), refine=True)

    found = bisect([np.array([[0.0, 1.0]])], examine, lambda box: None, 0.25)
    assert found.status == PROVED and found.bound == 0.0 and min(widths) == 0.25


def test_a_proof_carries_a_counterpoint_exactly_when_refuted() -> None:
    where = (Interval("x", 0.0, 0.0),)
    point = CounterPoint(where, "x", "> 0", "0")
    for status, counterpoint in ((REFUTED, None), (PROVED, point)):
        try:
            Proof("c", status, where, "m", 1, None, 0.0, "d", counterpoint=counterpoint)
        except ValueError:
            continue
        raise AssertionError(f"{status} with counterpoint {counterpoint} was accepted")
