"""The names the harness shows, importable without the compiled kernel, scipy or rerun.

The command line builds its help from these, so that ``python -m verification laws`` or
``--help`` start in a fraction of a second; the modules that use them re-export them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class Property:
    """One property the harness checks, as every table, help text and recording shows it.

    ``kind`` says what a check reads: a simulated run (``"trace"``) or sampled states of the
    closed loop (``"state"``). ``instant`` marks a claim at every instant, so that a violation
    on a prefix of the horizon is a violation of the run. ``unit`` is that of its margin (a
    recording's series names). The check is :mod:`verification.properties` function of the
    same name.
    """

    name: str
    claim: str
    kind: Literal["trace", "state"]
    unit: str
    instant: bool = False


#: Every property, in the order tables show them: adding one is a line here and its check in
#: :mod:`verification.properties`.
CATALOG: tuple[Property, ...] = (
    Property(
        "barrier", "Theorem 1 (i): |xi_i(t)| < 1, i.e. -ka_i < z_i < kb_i", "trace", "1", True
    ),
    Property("constraint", "Theorem 1 (ii): |x_i(t)| < kc_i(t)", "trace", "m", True),
    Property(
        "region",
        "a run that starts inside the region as stated (the box; the ellipse for (41)) stays in it",
        "trace",
        "m",
        True,
    ),
    Property(
        "bounded",
        "Theorem 1 (iii): signals finite, V1, v^T Mx v / 2, theta_tilde part <= V2(0)",
        "trace",
        "V2(0)",
    ),
    Property(
        "lyapunov", "(32): V2 non-increasing, dissipating at least rho + v^T Kv v", "trace", "V2(0)"
    ),
    Property(
        "convergence",
        "Theorem 1 (iv): z(t) -> 0 as t -> infinity (not testable on a finite horizon)",
        "trace",
        "1",
    ),
    Property(
        "alpha_c1",
        "(20): alpha and d alpha / dz continuous at z = 0 from both sides",
        "state",
        "tolerance",
    ),
    Property(
        "proof_steps",
        "(19), (21), (22), (27), (31), (32) at sampled states, against finite differences",
        "state",
        "allowance",
    ),
)
#: :data:`CATALOG` by name.
BY_NAME = {p.name: p for p in CATALOG}
TRACE_PROPERTIES = tuple(p.name for p in CATALOG if p.kind == "trace")
STATE_PROPERTIES = tuple(p.name for p in CATALOG if p.kind == "state")
PROPERTIES = TRACE_PROPERTIES + STATE_PROPERTIES
#: Claims at every instant: a violation on a prefix of the horizon is a violation of the run.
INSTANT_PROPERTIES = tuple(p.name for p in CATALOG if p.instant)
#: What each property checks, for tables and help texts.
CLAIMS = {p.name: p.claim for p in CATALOG}


#: What a property's status means, for summaries, tables and ``--help``.
STATUSES = {
    "holds": "no example of any search violated it, and at least half of the examples and "
    "of the i.i.d. draws were judged",
    "violated": "a violation was confirmed by an independent integrator (and, for trace "
    "properties, by the independent controller/ implementation)",
    "harness defect": "the fast path's violation was confirmed on its own equations but not by "
    "the independent controller/ implementation: a defect of the harness, not of the paper",
    "spurious-only": "every violating example was re-checked, and none was confirmed",
    "unresolved": "violations were seen and none was confirmed, but not every one was shown to "
    "be an artifact: some were not re-checked, or their re-check was unresolvable or "
    "inconclusive (see 'checked')",
    "inconclusive": "no violation, but fewer than half of the examples (or of the i.i.d. "
    "draws) could be judged: their runs ended early for another reason",
    "not testable": "no finite run can decide the claim (an asymptotic claim without a rate); "
    "the detail of each example reports the figures",
    "not applicable": "the design makes no such claim (barrier on a design without a barrier)",
    "interrupted": "its search was stopped before it finished; no example violated it",
    "not searched": "its search did not run (stopped at the first confirmed violation, or "
    "interrupted before), and no other search's example violated it",
}


#: Statuses that decide nothing: a property with one of them neither holds nor is violated,
#: and a check whose properties include one exits with :data:`UNDECIDED`. ``not testable``
#: and ``not applicable`` are by design (no finite run, or no such claim) and do not count.
UNDECIDED_STATUSES = ("unresolved", "inconclusive", "interrupted", "not searched")

#: The exit status of a check with an undecided property and no confirmed violation.
UNDECIDED = 5
#: The exit status when the output's reader closed it early (128 + SIGPIPE, as a shell reports).
CLOSED_OUTPUT = 141

#: Exit statuses of the command line, for every command.
EXIT_CODES = {
    0: "every checked property holds (or every violation the fast path saw was shown to be an "
    "artifact), or the command succeeded",
    1: "a violation was confirmed by an independent re-check",
    2: "bad usage or refused input (a scenario that breaks an assumption, a malformed file)",
    3: "internal error or defect of the harness (a traceback, or the fast path and controller/ "
    "disagreeing)",
    4: "mutants: a deliberately broken controller survived every property; pictures: the "
    "display tools (xvfb-run, a Vulkan driver) are missing",
    UNDECIDED: "undecided: no violation was confirmed, but some checked property is "
    + ", ".join(UNDECIDED_STATUSES)
    + " (its violations could not be shown to be artifacts, or it could not be judged)",
    130: "interrupted (Ctrl-C or SIGTERM); a check leaves a summary of what it did",
    CLOSED_OUTPUT: "the reader of the output closed it (as `| head` does) before all of it "
    "was written",
}


def verdict_exit(statuses: list[str], interrupted: bool = False) -> int:
    """The exit status of a check (or campaign) whose properties have ``statuses``.

    3 for a harness defect, else 130 if interrupted, else 1 for a confirmed violation, else
    :data:`UNDECIDED` if some property is undecided (:data:`UNDECIDED_STATUSES`), else 0.
    """
    if "harness defect" in statuses:
        return 3
    if interrupted:
        return 130
    if "violated" in statuses:
        return 1
    return UNDECIDED if any(s in UNDECIDED_STATUSES for s in statuses) else 0


#: Outcomes of a re-check, and what each means.
OUTCOMES = {
    "confirmed": "the independent re-check violates the property too",
    "spurious": "the independent re-check does not violate it: a numerical artifact",
    "unresolvable": "barrier or constraint only: the re-check, in the gap coordinates, stopped "
    "at the barrier with no signal growing: the approach went deeper than those coordinates "
    "follow, and neither a crossing nor an artifact is shown",
    "inconclusive": "the re-check ended early for a reason that says nothing about the property",
}


#: Relative tolerances a run accepts. Below ``1e-13`` (about 500 ulps) the error control asks
#: for more than double precision can deliver and the step size collapses; above ``1e-2`` the
#: local error estimate no longer describes the error (the asymptotic regime is left).
RTOL_RANGE = (1e-13, 1e-2)
#: Absolute tolerances a run accepts, in the state's units (rad, rad/s, kg).
ATOL_RANGE = (1e-16, 1e-2)


def check_tolerances(rtol: float, atol: float) -> None:
    """Refuse tolerances outside :data:`RTOL_RANGE` and :data:`ATOL_RANGE`, naming the value.

    Raises
    ------
    ValueError
        Naming the tolerance, its value and the accepted range.
    """
    for name, value, (low, high) in (("rtol", rtol, RTOL_RANGE), ("atol", atol, ATOL_RANGE)):
        if not (isinstance(value, int | float) and low <= value <= high):
            raise ValueError(f"{name} = {value!r} is outside [{low:g}, {high:g}]")


# Deliberate defects of the controller, understood by the compiled kernel only (see
# verification.fastpath._mutants).
NO_MUTATION = 0
COUPLING_SIGN, COUPLING_DROPPED, BARRIER_SIDE, DAMPING_DROPPED = 1, 2, 3, 4
ALPHA_DOT_DROPPED, ALPHA_DOT_TERM, REGRESSOR_CORIOLIS, REGRESSOR_SWAP = 5, 6, 7, 8
KV_SIGN, CUBIC_SIGN, FEEDFORWARD_DROPPED, ADAPTATION_FROZEN = 9, 10, 11, 12
DAMPING_ONE_SIDED, DAMPING_RATE_SIGN, DAMPING_LAMBDA_ONLY = 14, 15, 16
COUPLING_CAPPED, COUPLING_SATURATED = 17, 18
# Defects of the fast path alone (verification.fastpath.HARNESS_DEFECTS): planted under a law
# controller/ runs as written, so that the two implementations differ.
REFERENCE_PHASE, PLANT_CORIOLIS, GAMMA_SLOT, KZ_AXIS = 20, 21, 22, 23
LIMIT_RATE, COUPLING_SHAPE, REFERENCE_ACCELERATION, LIMITS_NAN = 24, 25, 26, 27
# Defects of the harness's integrators, which say they covered an interval they did not: the
# fast path's run ends at half the horizon, the barrier re-check's DOP853 at SHORT_RECHECK_END.
HALF_HORIZON, SHORT_RECHECK = 28, 29
# A plant whose mass matrix the fast path inverts as singular: a division by zero inside the
# compiled integrator.
SINGULAR_PLANT = 30
# The field slowed to half where the state is within NEAR_SLOW_GAP of the barrier (1 - |xi|):
# a defect the double-precision audit cannot see, since it does not compare states there.
NEAR_BARRIER_SLOW, NEAR_SLOW_GAP = 31, 1e-12
#: Where the ``short-recheck`` defect's DOP853 stops, in s.
SHORT_RECHECK_END = 3e-3
#: The bound ``|g| <= COUPLING_CAP`` (1/m) of the ``coupling-capped`` mutant (``g`` clipped)
#: and the ``coupling-saturated`` one (``COUPLING_CAP tanh(g / COUPLING_CAP)``, smooth): barrier
#: forces that stay bounded, so that the barrier can be crossed.
COUPLING_CAP = 30.0


#: The actuators' limits a feasible-set series runs by default, in N m (both joints): from
#: hobby servos to industrial joints, for an arm of the paper's masses (1.5 kg and 1 kg).
TORQUE_SERIES = (5.0, 10.0, 20.0, 50.0, 100.0, 200.0)
