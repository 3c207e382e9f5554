"""The Rerun recording of a counterexample, and its picture rendered by the headless viewer.

The only layer besides the outputs that imports Rerun; a search hands its recordings to a
process of their own (:func:`recordings_aside`, :func:`write_aside`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from verification._lazy import attach

if TYPE_CHECKING:
    from verification.recordings._aside import POLL as POLL
    from verification.recordings._aside import recordings_aside as recordings_aside
    from verification.recordings._aside import write_aside as write_aside
    from verification.recordings._pictures import COLOURS as COLOURS
    from verification.recordings._pictures import INSTALL as INSTALL
    from verification.recordings._pictures import SETTLE as SETTLE
    from verification.recordings._pictures import VULKAN_ICDS as VULKAN_ICDS
    from verification.recordings._pictures import WIDTH as WIDTH
    from verification.recordings._pictures import WINDOW as WINDOW
    from verification.recordings._pictures import ToolsMissing as ToolsMissing
    from verification.recordings._pictures import missing_tools as missing_tools
    from verification.recordings._pictures import render as render
    from verification.recordings._pictures import render_folder as render_folder
    from verification.recordings._pictures import viewer_binary as viewer_binary
    from verification.recordings._pictures import violation_time as violation_time
    from verification.recordings._recording import LEGIBLE_SHARE as LEGIBLE_SHARE
    from verification.recordings._recording import MARGIN_UNITS as MARGIN_UNITS
    from verification.recordings._recording import MAX_STEPS as MAX_STEPS
    from verification.recordings._recording import TAIL as TAIL
    from verification.recordings._recording import Scale as Scale
    from verification.recordings._recording import readable_range as readable_range
    from verification.recordings._recording import task_space as task_space
    from verification.recordings._recording import thinned as thinned
    from verification.recordings._recording import violation_window as violation_window
    from verification.recordings._recording import write_recording as write_recording

if not TYPE_CHECKING:  # a type checker reads the imports above, and refuses any other name
    __getattr__, __dir__, __all__ = attach(__name__, __file__)
