"""Errors raised by the harness when a scenario breaks an assumption of the paper."""

from __future__ import annotations


class BlfHarnessError(Exception):
    """Base class of every error the harness raises on purpose."""


class ScenarioError(BlfHarnessError, ValueError):
    """A scenario breaks an assumption of the paper, or holds a value no run can use.

    Raised while the scenario is built, before anything is simulated. The message names the
    assumption (for example ``Assumption 2`` or ``condition (33)``) and the offending value.

    Parameters
    ----------
    assumption
        The paper's assumption or condition that is broken, e.g. ``"Assumption 1"``.
    detail
        What is wrong, with the offending values.
    """

    def __init__(self, assumption: str, detail: str) -> None:
        self.assumption = assumption
        self.detail = detail
        super().__init__(f"{assumption}: {detail}")
