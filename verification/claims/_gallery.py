"""The gallery: every counterexample the summaries refer to, with its picture if one was rendered.

Read from the searches' files only (never re-run), once each, in the summaries' order.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from verification.claims._evidence import Search, relative
from verification.claims._model import _finite


@dataclass(frozen=True)
class GalleryItem:
    """A counterexample a summary refers to, with its picture if one was rendered.

    ``json`` and ``picture`` are paths relative to the report's folder; ``picture`` is the PNG
    with the recording's stem beside it (``python -m verification pictures FOLDER``), ``None``
    when there is none. ``kind`` and ``what_happened`` are the counterexample JSON's (empty in
    JSON files written before they existed); ``time`` is ``None`` for state properties.
    """

    json: str
    picture: str | None
    scenario: str
    law: str
    design: str
    property: str
    outcome: str
    kind: str
    what_happened: str
    time: float | None
    #: The file's certificate (``verification.rechecks.Certificate.to_json``), if it has one.
    certificate: dict[str, Any] | None = None

    def to_json(self) -> dict[str, Any]:
        """Its entry in ``claims.json`` (``certificate`` only where the file has one)."""
        out = dict(self.__dict__)
        if self.certificate is None:
            del out["certificate"]
        return out


def gallery(searches: Iterable[Search], base: Path) -> list[GalleryItem]:
    """Every counterexample JSON the summaries refer to, once each, in the summaries' order.

    These are each property's ``json`` and those of its ``checked`` re-checks.

    Raises
    ------
    ValueError
        If a referenced JSON file exists but is not a counterexample.
    """
    items, seen = [], set()
    for search in searches:
        for name, entry in search.summary.properties.items():
            for file in entry.files:
                if (search.folder / file) in seen:
                    continue
                path = search.folder / file
                seen.add(path)
                record: dict[str, Any] = {}
                if path.is_file():
                    try:
                        record = json.loads(path.read_text(encoding="utf-8"))
                    except ValueError as error:
                        raise ValueError(f"{path} is not a counterexample: {error}") from error
                    if not isinstance(record, dict):
                        raise ValueError(f"{path} is not a counterexample: not a JSON object")
                recording = record.get("recording")
                shown = path.parent / recording if isinstance(recording, str) else path
                picture = shown.with_suffix(".png")
                items.append(
                    GalleryItem(
                        json=relative(path, base),
                        picture=relative(picture, base) if picture.is_file() else None,
                        scenario=search.scenario,
                        law=search.law,
                        design=search.design,
                        property=str(record.get("property", name)),
                        outcome=str(record.get("outcome", "missing file" if not record else "")),
                        kind=str(record.get("kind", "")),
                        what_happened=str(record.get("what_happened", "")),
                        time=_finite(record.get("time")),
                        certificate=(
                            record["certificate"]
                            if isinstance(record.get("certificate"), dict)
                            else None
                        ),
                    )
                )
    return items
