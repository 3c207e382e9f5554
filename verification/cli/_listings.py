"""The ``laws``, ``scenarios`` and ``designs`` listings.

They list what ``--law``, ``--scenario`` and ``--design`` accept, one per line, name first.
"""

from __future__ import annotations

import argparse

from verification.cli._options import (
    DEFAULT_DESIGN,
    _all_designs,
    _all_laws,
    _known_scenarios,
    _refused_plugins,
)


def _laws(args: argparse.Namespace) -> int:
    for name, law in _all_laws().items():
        print(f"{name}\t{law.summary}")
    return 0


def _scenarios(args: argparse.Namespace) -> int:
    for name, (_, summary) in _known_scenarios().items():
        print(f"{name}\t{summary}")
    return 0


def _designs(args: argparse.Namespace) -> int:
    for name, design in _all_designs().items():
        default = " (default)" if name == DEFAULT_DESIGN else ""
        print(f"{name}{default}\t{design.summary}")
    for name, why in _refused_plugins().items():
        print(f"{name} (refused)\t{why}")
    return 0
