"""The paper's pointwise claims proved on their stated region, or refuted at a certified point.

Everything is computed from ``controller/``'s own functions: evaluated on python-flint's
``arb`` balls (:class:`Jet`: outward rounding by the library, comparisons decided on a whole
ball or refused) inside an interval branch-and-bound (:func:`bisect`), and on sympy symbols
(:class:`Symbolic`) for exact identities (:func:`vanishes`). Properties 1-3 of the plant:
:func:`prove_property_1`, :func:`prove_property_2`, :func:`prove_property_3`; Lemma 1's
premises for a design's shape: :func:`prove_shape`; the steps (19)-(32) of the proof of
Theorem 1, pointwise: :func:`prove_step`. A claim's outcome
is a :class:`Proof`: ``proved`` on its region, ``refuted`` with a :class:`CounterPoint` whose
ball excludes the claim, or ``not proved`` with the box where the method stuck. Planted false
claims (:data:`PLANTED_CLAIMS`), which the proofs must refute, are run by
:func:`refute_planted`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.proofs._balls import Jet as Jet
    from verification.proofs._balls import Undecided as Undecided
    from verification.proofs._balls import ball as ball
    from verification.proofs._balls import ball_robot as ball_robot
    from verification.proofs._balls import leaf as leaf
    from verification.proofs._balls import lower_float as lower_float
    from verification.proofs._balls import objects as objects
    from verification.proofs._balls import power as power
    from verification.proofs._balls import precision as precision
    from verification.proofs._balls import upper_float as upper_float
    from verification.proofs._bisect import MAX_BOXES as MAX_BOXES
    from verification.proofs._bisect import Bisection as Bisection
    from verification.proofs._bisect import Examined as Examined
    from verification.proofs._bisect import bisect as bisect
    from verification.proofs._plant import EIGENVALUE_TOLERANCE as EIGENVALUE_TOLERANCE
    from verification.proofs._plant import IDENTITY_POINTS as IDENTITY_POINTS
    from verification.proofs._plant import PLANT_PRECISION as PLANT_PRECISION
    from verification.proofs._plant import WORKSPACE_MIN_WIDTH as WORKSPACE_MIN_WIDTH
    from verification.proofs._plant import inertia_invariants as inertia_invariants
    from verification.proofs._plant import prove_inertia as prove_inertia
    from verification.proofs._plant import prove_property_1 as prove_property_1
    from verification.proofs._plant import prove_property_2 as prove_property_2
    from verification.proofs._plant import prove_property_3 as prove_property_3
    from verification.proofs._planted import CENTRED_ARM as CENTRED_ARM
    from verification.proofs._planted import PLANTED_CLAIMS as PLANTED_CLAIMS
    from verification.proofs._planted import SINGULAR_WORKSPACE as SINGULAR_WORKSPACE
    from verification.proofs._planted import WRONG_BAND as WRONG_BAND
    from verification.proofs._planted import PlantedClaim as PlantedClaim
    from verification.proofs._planted import Refutation as Refutation
    from verification.proofs._planted import WrongBandSlope as WrongBandSlope
    from verification.proofs._planted import WrongRegressor as WrongRegressor
    from verification.proofs._planted import refute_planted as refute_planted
    from verification.proofs._result import NOT_PROVED as NOT_PROVED
    from verification.proofs._result import PROOF_STATUSES as PROOF_STATUSES
    from verification.proofs._result import PROVED as PROVED
    from verification.proofs._result import REFUTED as REFUTED
    from verification.proofs._result import CounterPoint as CounterPoint
    from verification.proofs._result import Interval as Interval
    from verification.proofs._result import Proof as Proof
    from verification.proofs._shapes import BARRIER_END as BARRIER_END
    from verification.proofs._shapes import NO_BARRIER_RANGE as NO_BARRIER_RANGE
    from verification.proofs._shapes import SHAPE_MIN_WIDTH as SHAPE_MIN_WIDTH
    from verification.proofs._shapes import prove_shape as prove_shape
    from verification.proofs._steps import STEP_REGION as STEP_REGION
    from verification.proofs._steps import STEPS as STEPS
    from verification.proofs._steps import prove_step as prove_step
    from verification.proofs._symbolic import Symbolic as Symbolic
    from verification.proofs._symbolic import evaluate_expression as evaluate_expression
    from verification.proofs._symbolic import trig_variables as trig_variables
    from verification.proofs._symbolic import vanishes as vanishes

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
