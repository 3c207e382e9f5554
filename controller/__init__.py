"""The paper's plant and controller: a two-link arm under an asymmetric time-varying BLF controller.

Public names are re-exported here; equation numbers refer to the paper.
"""

from controller.blf import LAWS, AdaptationLaw, BarrierLimits, Gains, law_named, laws
from controller.closed_loop import ClosedLoopSignals, evaluate, initial_state, vector_field
from controller.constraints import (
    BreathingBox,
    Constraint,
    ConstraintSample,
    EllipseConstraint,
    StaticBox,
)
from controller.errors import BlfHarnessError, ScenarioError
from controller.references import Circle, Lissajous, Reference, ReferenceSample
from controller.robot import Robot
from controller.scenarios import SCENARIOS, Scenario, paper_dynamic, paper_static, saturated

__all__ = [
    "LAWS",
    "SCENARIOS",
    "AdaptationLaw",
    "BarrierLimits",
    "BlfHarnessError",
    "BreathingBox",
    "Circle",
    "ClosedLoopSignals",
    "Constraint",
    "ConstraintSample",
    "EllipseConstraint",
    "Gains",
    "Lissajous",
    "Reference",
    "ReferenceSample",
    "Robot",
    "Scenario",
    "ScenarioError",
    "StaticBox",
    "evaluate",
    "initial_state",
    "law_named",
    "laws",
    "paper_dynamic",
    "paper_static",
    "saturated",
    "vector_field",
]
