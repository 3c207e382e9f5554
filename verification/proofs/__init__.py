"""The paper's pointwise claims proved on their stated region, or refuted at a certified point.

``controller/``'s own functions evaluated on python-flint's ``arb`` balls (:class:`Jet`:
outward rounding by the library, comparisons decided on a whole ball or refused), and an
interval branch-and-bound over boxes (:func:`bisect`). A claim's outcome is a :class:`Proof`:
``proved`` on its region, ``refuted`` with a :class:`CounterPoint` whose ball excludes the
claim, or ``not proved`` with the box where the method stuck.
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
    from verification.proofs._result import NOT_PROVED as NOT_PROVED
    from verification.proofs._result import PROOF_STATUSES as PROOF_STATUSES
    from verification.proofs._result import PROVED as PROVED
    from verification.proofs._result import REFUTED as REFUTED
    from verification.proofs._result import CounterPoint as CounterPoint
    from verification.proofs._result import Interval as Interval
    from verification.proofs._result import Proof as Proof

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
