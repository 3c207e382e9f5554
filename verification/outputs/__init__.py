"""The outputs people read: the paper's figures, the claims report and the feasible-set maps.

The only layer besides the recordings that imports matplotlib; everything it draws is computed
by the layers below it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.outputs._feasible_maps import PROGRESS_EVERY as PROGRESS_EVERY
    from verification.outputs._feasible_maps import draw_map as draw_map
    from verification.outputs._feasible_maps import write_feasible as write_feasible
    from verification.outputs._report import ERRATA as ERRATA
    from verification.outputs._report import PAPER_FIGURES as PAPER_FIGURES
    from verification.outputs._report import PLOTS as PLOTS
    from verification.outputs._report import write_claims as write_claims
    from verification.outputs._report import write_report as write_report
    from verification.outputs._torque import draw_torque_need as draw_torque_need
    from verification.outputs._torque import draw_torque_series as draw_torque_series
    from verification.outputs._torque import write_torque_series as write_torque_series

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
