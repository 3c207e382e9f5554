"""A claim's proofs as evidence: Properties 1-3, Lemma 1's premises per design, the proof's steps.

Each ``proof:`` check runs a proof of :mod:`verification.proofs` and gives one
:class:`~verification.claims._model.Evidence` per scenario (per design for Lemma 1's premises):
``proved``, ``violated`` where the proof refuted the claim at a certified counter-point, or,
where it did not go through, ``not measured`` that does not count (the sampled checks beside it
decide the cell). The detail is the proof's own line: region, method, boxes, time, verdict.
``design-check`` is the sampled check beside Lemma 1's premises
(:func:`controller.designs.check_design`).
"""

from __future__ import annotations

import functools

from controller import SCENARIOS
from controller.designs import check_design, designs
from controller.errors import ScenarioError
from verification.claims._model import DESIGN_CHECK, Claim, Evidence
from verification.search import PAPER_DESIGN

#: The proofs a claim may name, and what each proves.
PROOF_CHECKS = {
    "proof:property-1": "Mx symmetric (a sympy identity of controller's task_inertia) and "
    "positive definite on the box |x_i| <= C_i of the scenario's workspace (branch-and-bound "
    "in arb balls of sympy's reduced tr Mx, det Mx)",
    "proof:property-2": "Mx_dot - 2 Cx + (Mx_dot - 2 Cx)^T = 0, a sympy identity of "
    "controller's functions for every m1, m2, l1, l2",
    "proof:property-3": "Mx phi1 + Cx phi2 = psi theta, a sympy identity of controller's "
    "functions for every phi1, phi2 and m1, m2, l1, l2",
    "proof:lemma-1-premises": "E(0) = 0, E > 0 and xi E' > 0 off 0, E' = dE/dxi and, with a "
    "barrier, E -> inf at |xi| = 1, on the open interval (branch-and-bound on jets; the ends "
    "by the rational form of E')",
    "proof:(19)": "(19) an identity of controller's V1 and its slope on symbols, each side of "
    "z = 0",
    "proof:(20)": "(20) alpha and d alpha/dz polynomials in z on each side, equal at z = 0",
    "proof:(21)": "(21) S^2 - (k_dot/k)^2 > 0 by sympy's assumptions, and S >= 0",
    "proof:(22)": "(22) an identity to -sum xi E' (S + k_dot/k), <= 0 by Lemma 1's premises "
    "and (21)",
    "proof:(27)": "(27) d/dt (v^T Mx v / 2) = v^T (f - psi theta) along the plant, an identity",
    "proof:(32)": "(32) V2_dot + rho + v^T Kv v equals what (22) leaves, an identity under the "
    "law; else a counter-state certified in balls",
    DESIGN_CHECK: "controller.designs.check_design: the premises at 2,001 points of xi",
}
#: The scenario column of evidence that no scenario bears on (a design's shape).
ANY_SCENARIO = "any scenario"


def proof_evidence(claim: Claim, check: str, column: str) -> list[Evidence]:
    """``check`` (a key of :data:`PROOF_CHECKS`) for ``claim`` under ``column``.

    Raises
    ------
    ValueError
        For a check that is not one.
    """
    if check not in PROOF_CHECKS:
        raise ValueError(f"unknown proof {check!r}; known: {', '.join(PROOF_CHECKS)}")
    if check in ("proof:lemma-1-premises", DESIGN_CHECK):
        return [_of_design(check, name, column) for name in claim.space.designs]
    return [_of_scenario(check, scenario, column) for scenario in claim.space.scenarios]


def _proof(
    check: str, scenario: str, column: str, design: str, status: str, detail: str
) -> Evidence:
    """The evidence of a proof's ``status``: ``proved``, ``violated`` (refuted), or ``not
    measured`` that does not count (not proved)."""
    kind = {"proved": "proved", "refuted": "violated"}.get(status, "not measured")
    return Evidence(check, scenario, column, design, kind, detail, counts=kind != "not measured")


@functools.cache
def _of_scenario(check: str, scenario: str, column: str) -> Evidence:
    from verification import proofs

    base = SCENARIOS[scenario].make()
    what = check.removeprefix("proof:")
    if what == "property-1":
        proof = proofs.prove_property_1(base)
    elif what == "property-2":
        proof = proofs.prove_property_2(base.robot)
    elif what == "property-3":
        proof = proofs.prove_property_3(base.robot)
    else:
        proof = proofs.prove_step(what, base.replace(law=column))
    return _proof(check, scenario, column, PAPER_DESIGN, proof.status, str(proof))


@functools.cache
def _of_design(check: str, name: str, column: str) -> Evidence:
    offered = designs()
    if name not in offered:
        return Evidence(check, ANY_SCENARIO, column, name, "not measured", "design not installed")
    design = offered[name]
    if check == DESIGN_CHECK:
        try:
            check_design(design)
        except ScenarioError as error:
            return Evidence(check, ANY_SCENARIO, column, name, "violated", str(error))
        return Evidence(check, ANY_SCENARIO, column, name, "holds", "no point breaks a premise")
    from verification import proofs

    found = proofs.prove_shape(design)
    statuses = [p.status for p in found]
    status = "refuted" if "refuted" in statuses else "proved"
    if status == "proved" and any(s != "proved" for s in statuses):
        status = "not proved"
    detail = " | ".join(str(p) for p in found)
    return _proof(check, ANY_SCENARIO, column, name, status, detail)
