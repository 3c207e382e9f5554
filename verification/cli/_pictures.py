"""``pictures``: each recording under a folder rendered to a PNG beside it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from verification.cli._options import _horizon, _UsageError


def _pictures(args: argparse.Namespace) -> int:
    from verification import recordings as pictures

    folder = Path(args.folder)
    if not folder.is_dir():
        raise _UsageError(f"{folder} is not a folder")
    failed = seen = 0
    try:
        for recording, what, failure in pictures.render_folder(folder, args.force, args.timeout):
            print(f"{recording}: {what}", file=sys.stderr if failure else sys.stdout)
            failed += failure
            seen += 1
    except pictures.ToolsMissing as error:
        print(f"error: {error}", file=sys.stderr)
        return 4
    if not seen:
        print(f"no recordings (.rrd) under {folder}: nothing to render", file=sys.stderr)
    return 3 if failed else 0


def _pictures_arguments(pictures: argparse.ArgumentParser) -> None:
    pictures.add_argument("folder", type=Path, help="folder searched for .rrd files")
    pictures.add_argument(
        "--force", action="store_true", help="redraw pictures newer than their recordings"
    )
    pictures.add_argument(
        "--timeout", type=_horizon, default=90.0, help="seconds allowed per recording"
    )
