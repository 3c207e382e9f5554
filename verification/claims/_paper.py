"""The paper's claims as data: :data:`PAPER_CLAIMS`, one :class:`Claim` per statement, in order.

Each names its source, its checks and the space they cover; none carries a status, which
:func:`verification.claims.build_registry` derives from evidence.
"""

from __future__ import annotations

from controller.designs import DESIGNS
from verification.claims._model import CONSTANT_BARRIER, Claim, Source, Space
from verification.search import PAPER_DESIGN

_BOTH = ("paper-static", "paper-dynamic")
_STATIC, _DYNAMIC = ("paper-static",), ("paper-dynamic",)
#: The example design plug-in (examples/rational-barrier), installed where the reports are
#: made and the tests run; where it is not, its shape's evidence is ``not measured``.
EXAMPLE_PLUGIN = "rational-blf"
#: The designs whose shapes Lemma 1's premises are proved for: the built-in three and the
#: example plug-in.
_SHAPED = (*DESIGNS, EXAMPLE_PLUGIN)

#: Every claim of the paper, in the paper's order.
PAPER_CLAIMS: tuple[Claim, ...] = (
    Claim(
        "property-1",
        Source("Section II", "Property 1, eq. (4)"),
        "the task-space inertia Mx = J^-T M J^-1 is symmetric positive definite",
        ("property-1", "proof:property-1"),
        Space(_BOTH, laws=(), kind="workspace"),
    ),
    Claim(
        "property-2",
        Source("Section II", "Property 2, eq. (4)"),
        "Mx_dot - 2 Cx is skew-symmetric",
        ("property-2", "proof:property-2"),
        Space(_BOTH, laws=(), kind="workspace"),
    ),
    Claim(
        "property-3",
        Source("Section II", "Property 3, eq. (5)"),
        "Mx phi1 + Cx phi2 (+ Gx + Fx, zero here) = psi(phi1, phi2, x, xdot) theta for any "
        "phi1, phi2",
        ("property-3", "proof:property-3"),
        Space(_BOTH, laws=(), kind="workspace"),
    ),
    Claim(
        "lemma-1",
        Source("Section II", "Lemma 1, eqs. (7)-(10)"),
        "if V_dot <= 0 (10) while xi is in Z and xi(0) is in Z, then xi(t) stays in Z",
        ("lyapunov", "bounded", "barrier"),
        Space(_BOTH),
        derivation="lemma",
    ),
    Claim(
        "lemma-1-premises",
        Source("Section II", "Lemma 1, eqs. (11), (18)"),
        "each design's V1 = sum E(xi_i) meets Lemma 1's premises: E(0) = 0, E > 0 and "
        "xi E'(xi) > 0 for xi != 0, E' = dE/dxi, and E -> inf as |xi| -> 1 where it claims a "
        "barrier",
        ("design-check", "proof:lemma-1-premises"),
        Space(_BOTH, laws=(), designs=_SHAPED, kind="shape"),
    ),
    Claim(
        "eq-19",
        Source("Section III", "eq. (19)"),
        "the time derivative of V1 is (19)",
        ("proof_steps", "run:(19)", "proof:(19)"),
        Space(_BOTH),
        step="(19)",
    ),
    Claim(
        "alpha-c1",
        Source("Section III", "eq. (20)"),
        "alpha_i and d alpha_i / d z_i are continuous at z_i = 0, so alpha is C1",
        ("alpha_c1", "proof:(20)"),
        Space(_BOTH),
    ),
    Claim(
        "eq-21",
        Source("Section III", "eq. (21)"),
        "sqrt((ka_dot/ka)^2 + (kb_dot/kb)^2 + lambda) + p kb_dot/kb + (1-p) ka_dot/ka >= 0, so "
        "the last term of (20) dominates -z k_dot/k in (19)",
        ("proof_steps", "run:(21)", "proof:(21)"),
        Space(_BOTH),
        step="(21)",
    ),
    Claim(
        "eq-22",
        Source("Section III", "eq. (22)"),
        "with alpha of (20), V1_dot <= -sum kz xi^4 / (1 - xi^2) + the coupling term in v",
        ("proof_steps", "run:(22)", "proof:(22)"),
        Space(_BOTH),
        step="(22)",
    ),
    Claim(
        "eq-27",
        Source("Section III", "eq. (27)"),
        "V2_dot = v^T (-psi(alpha_dot, alpha, x, xdot) theta + f) + theta_tilde^T Gamma^-1 "
        "theta_hat_dot + V1_dot",
        ("proof_steps", "run:(27)", "proof:(27)"),
        Space(_BOTH),
        step="(27)",
    ),
    Claim(
        "eq-32",
        Source("Section III", "eq. (32)"),
        "under (28)-(31), V2_dot <= -rho - v^T Kv v: V2 never increases",
        ("lyapunov", "proof_steps", "run:(32)", "proof:(32)"),
        Space(_BOTH),
        step="(32)",
    ),
    Claim(
        "theorem-1-i",
        Source("Section III", "Theorem 1 (i), eq. (34)"),
        "from (33), -ka_i(t) < z_i(t) < kb_i(t) for all t > 0",
        ("barrier",),
        Space(_BOTH),
    ),
    Claim(
        "theorem-1-ii",
        Source("Section III", "Theorem 1 (ii)"),
        "from (33), |x_i(t)| < kc_i(t) for all t > 0: the constraint is never violated",
        ("constraint",),
        Space(_BOTH),
    ),
    Claim(
        "theorem-1-iii",
        Source("Section III", "Theorem 1 (iii)"),
        "all closed-loop signals are bounded (V2(t) <= V2(0))",
        ("bounded",),
        Space(_BOTH),
    ),
    Claim(
        "theorem-1-iv",
        Source("Section III", "Theorem 1 (iv)"),
        "z(t) -> 0 as t -> infinity: x(t) -> xd(t)",
        ("convergence",),
        Space(_BOTH),
    ),
    Claim(
        "figure-1",
        Source("Section IV-A", "", "Fig. 1"),
        "starting from the origin, the end-effector always remains in the static rectangular "
        "region",
        ("run:constraint", "run:region"),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "figure-1-tracking",
        Source("Section IV-A", "", "Fig. 1"),
        "starting from the origin, the end-effector tracks the circle (40)",
        ("run:tracking",),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "figure-2",
        Source("Section IV-A", "", "Fig. 2"),
        "|x1(t)| < 0.15 and |x2(t)| < 0.15 for all t > 0",
        ("run:constraint",),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "figure-3",
        Source("Section IV-A", "", "Fig. 3"),
        "the tracking errors never transgress the barriers -ka_i < z_i < kb_i",
        ("run:barrier",),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "figure-3-tracking",
        Source("Section IV-A", "", "Fig. 3"),
        "the tracking errors converge to zero",
        ("run:tracking",),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "figure-4",
        Source("Section IV-A", "", "Fig. 4"),
        "the parameter estimates theta_hat and the input torque tau are bounded",
        ("run:signals",),
        Space(_STATIC, kind="run"),
    ),
    Claim(
        "torque-need",
        Source("Section IV-A", "Section IV-B", "Fig. 4"),
        "the torque the paper's own runs ask of the actuators stays finite; its peak per joint "
        "is what an actuator must deliver (the paper shows it bounded and gives no figure; the "
        "other designs are shown beside the paper's)",
        ("run:torque",),
        Space(_BOTH, designs=(PAPER_DESIGN, CONSTANT_BARRIER, "quadratic"), kind="run"),
    ),
    Claim(
        "section-iv-a-region",
        Source("Section IV-A", "Section V"),
        "the end-effector never transgresses the rectangular region, despite the transients of "
        "online parameter estimation",
        ("constraint", "region"),
        Space(_STATIC),
    ),
    Claim(
        "figure-5",
        Source("Section IV-B", "eq. (41)", "Fig. 5"),
        "the end-effector stays within the elliptic region",
        ("run:region",),
        Space(_DYNAMIC, kind="run"),
    ),
    Claim(
        "figure-5-tracking",
        Source("Section IV-B", "eq. (41)", "Fig. 5"),
        "the end-effector converges to the desired trajectory",
        ("run:tracking",),
        Space(_DYNAMIC, kind="run"),
    ),
    Claim(
        "figure-6",
        Source("Section IV-B", "eq. (41)", "Fig. 6"),
        "the tracking errors under the dynamic constraints stay between the barriers",
        ("run:barrier",),
        Space(_DYNAMIC, kind="run"),
    ),
    Claim(
        "figure-6-tracking",
        Source("Section IV-B", "eq. (41)", "Fig. 6"),
        "the tracking errors under the dynamic constraints converge",
        ("run:tracking",),
        Space(_DYNAMIC, kind="run"),
    ),
    Claim(
        "section-iv-b-region",
        Source("Section IV-B", "eq. (41), Section V"),
        "the end-effector stays within the elliptic region, withstanding any perturbing effects "
        "of online parameter adaptation",
        ("constraint", "region"),
        Space(_DYNAMIC),
    ),
    Claim(
        "headline",
        Source("Abstract", "Sections I, IV-A and V"),
        "letting the asymmetric barrier limits vary with the desired trajectory, instead of fixing "
        "them from a worst-case constant bound, significantly enlarges the set of feasible "
        "initial positions",
        ("feasible-set",),
        Space(_BOTH, laws=(), designs=(PAPER_DESIGN, CONSTANT_BARRIER), kind="feasible set"),
        derivation="headline",
    ),
)
