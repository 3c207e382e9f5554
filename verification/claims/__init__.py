"""The paper's claims as data, and their statuses derived from the evidence.

:data:`PAPER_CLAIMS` states every claim with its source in the paper and the checks that bear
on it; :func:`build_registry` reads the searches' summaries, the numerical checks and the
feasible sets and derives each claim's status per law, a pure function of that evidence. The
headline and the gallery of counterexamples come from the same evidence.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.claims._evidence import NUMERICAL_CHECKS as NUMERICAL_CHECKS
    from verification.claims._evidence import RUN_SAMPLES as RUN_SAMPLES
    from verification.claims._evidence import Search as Search
    from verification.claims._evidence import headline as headline
    from verification.claims._evidence import numerical_check as numerical_check
    from verification.claims._evidence import paper_run as paper_run
    from verification.claims._evidence import read_searches as read_searches
    from verification.claims._evidence import read_summary as read_summary
    from verification.claims._evidence import relative as relative
    from verification.claims._evidence import signals as signals
    from verification.claims._evidence import tracking as tracking
    from verification.claims._evidence import workspace_check as workspace_check
    from verification.claims._gallery import GalleryItem as GalleryItem
    from verification.claims._gallery import gallery as gallery
    from verification.claims._model import ANY_LAW as ANY_LAW
    from verification.claims._model import CLAIM_STATUSES as CLAIM_STATUSES
    from verification.claims._model import CONSTANT_BARRIER as CONSTANT_BARRIER
    from verification.claims._model import JUDGED_LAWS as JUDGED_LAWS
    from verification.claims._model import SPACE_KINDS as SPACE_KINDS
    from verification.claims._model import Claim as Claim
    from verification.claims._model import ClaimCell as ClaimCell
    from verification.claims._model import ClaimStatus as ClaimStatus
    from verification.claims._model import Evidence as Evidence
    from verification.claims._model import Source as Source
    from verification.claims._model import Space as Space
    from verification.claims._model import TorqueLimit as TorqueLimit
    from verification.claims._model import column_label as column_label
    from verification.claims._model import lemma_status as lemma_status
    from verification.claims._model import limit_text as limit_text
    from verification.claims._model import worst as worst
    from verification.claims._paper import EXAMPLE_PLUGIN as EXAMPLE_PLUGIN
    from verification.claims._paper import PAPER_CLAIMS as PAPER_CLAIMS
    from verification.claims._proved import ANY_SCENARIO as ANY_SCENARIO
    from verification.claims._proved import PROOF_CHECKS as PROOF_CHECKS
    from verification.claims._proved import proof_evidence as proof_evidence
    from verification.claims._registry import Registry as Registry
    from verification.claims._registry import Replay as Replay
    from verification.claims._registry import build_registry as build_registry
    from verification.claims._registry import columns_of as columns_of
    from verification.claims._registry import differences as differences
    from verification.claims._registry import proved_or_worst as proved_or_worst
    from verification.claims._registry import replay_evidence as replay_evidence
    from verification.claims._registry import requirement_claims as requirement_claims
    from verification.properties import MX_DOT_STEP as MX_DOT_STEP
    from verification.properties import ROUNDING_SAFETY as ROUNDING_SAFETY
    from verification.properties import SPEEDS as SPEEDS
    from verification.properties import UNIT_ROUNDOFF as UNIT_ROUNDOFF
    from verification.properties import WORKSPACE_CHECKS as WORKSPACE_CHECKS
    from verification.properties import WORKSPACE_DRAWS as WORKSPACE_DRAWS
    from verification.properties import WORKSPACE_GRID as WORKSPACE_GRID
    from verification.properties import WORKSPACE_SPEED as WORKSPACE_SPEED
    from verification.properties import NumericalResult as NumericalResult
    from verification.properties import Workspace as Workspace
    from verification.properties import property_1 as property_1
    from verification.properties import property_2 as property_2
    from verification.properties import property_3 as property_3
    from verification.properties import random_workspace as random_workspace
    from verification.properties import workspace as workspace

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
