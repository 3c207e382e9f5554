"""``campaign``: the matrix of checks on Dask, from the options and a TOML file."""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from verification.cli._options import (
    _horizon,
    _non_negative_int,
    _positive_int,
    _UsageError,
    _writable,
)
from verification.files import FolderBusy, exclusive

if TYPE_CHECKING:
    from rich.console import Console

    from verification.campaign import CampaignOutcome, Cell, CellResult


def _campaign(args: argparse.Namespace) -> int:
    from verification import campaign

    settings: dict[str, Any] = {}
    if args.config is not None:
        try:
            settings = campaign.load_config(args.config)
        except campaign.CampaignError as error:
            raise _UsageError(str(error)) from error
    given = {
        "designs": args.designs,
        "laws": args.laws,
        "scenarios": args.scenarios,
        "properties": ",".join(args.properties) if args.properties else None,
        "seeds": args.seeds,
        "examples": args.examples,
        "iid": args.iid,
        "horizon": args.horizon,
        "torque_limits": args.torque_limits,
    }
    settings.update({k: v for k, v in given.items() if v is not None})
    workers = args.workers or settings.pop("workers", None) or os.cpu_count() or 1
    settings.pop("workers", None)
    try:
        cells = campaign.matrix(settings)
    except campaign.CampaignError as error:
        raise _UsageError(str(error)) from error
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise _UsageError(f"workers must be a positive integer, got {workers!r}")
    security = None
    if args.tls_ca_file or args.tls_cert or args.tls_key:
        if not (args.tls_ca_file and args.tls_cert and args.tls_key):
            raise _UsageError("--tls-ca-file, --tls-cert and --tls-key go together")
        from distributed import Security

        security = Security(  # type: ignore[no-untyped-call]
            tls_ca_file=str(args.tls_ca_file),
            tls_client_cert=str(args.tls_cert),
            tls_client_key=str(args.tls_key),
            require_encryption=True,
        )
    out = _writable(Path(args.out))
    try:
        with exclusive(out):
            return _run_and_show(cells, out, args.scheduler, workers, security, args.force)
    except FolderBusy as error:
        raise _UsageError(str(error)) from error


def _row(cell: Cell, out: Path) -> list[str]:
    """One row of the final table.

    It holds the cell's axes, and per property status and i.i.d. figure.
    """
    from verification.campaign import cell_summary
    from verification.iid import describe

    summary = cell_summary(out, cell)
    if summary is None:
        return [cell.design, cell.scenario, cell.law, str(cell.seed), "not finished"]
    parts = []
    for name, entry in summary.properties.items():
        text = f"{name}: {entry.status}"
        if entry.iid is not None and entry.iid.get("n"):
            text += f" ({describe(entry.iid)})"
        parts.append(text)
    return [cell.design, cell.scenario, cell.law, str(cell.seed), "\n".join(parts)]


def _run_and_show(
    cells: Sequence[Cell],
    out: Path,
    scheduler: str | None,
    workers: int,
    security: Any,
    force: bool,
) -> int:
    """Run a campaign with a progress bar over its cells and a final table; its exit status."""
    from rich.console import Console

    from verification.campaign import (
        CampaignOutcome,
        exit_status,
        finished,
        write_claims_table,
        write_merged,
    )

    console = Console(stderr=True)
    where = scheduler or f"a local cluster of {workers} workers on 127.0.0.1"
    todo = [c for c in cells if force or not finished(out, c)]
    if todo:
        console.print(f"campaign of {len(cells)} cells on {where}; results in {out}/cells/")
        outcome = _run_shown(cells, len(todo), out, scheduler, workers, security, force, console)
    else:
        console.print(f"campaign of {len(cells)} cells, all finished under {out}/cells/")
        # Every cell is finished: no cluster to start, no scheduler to reach; the index and
        # the tables are rebuilt from the cells as after a run.
        start = time.perf_counter()
        write_merged(out)
        write_claims_table(out)
        skipped = tuple(c.id for c in cells)
        outcome = CampaignOutcome((), skipped, {}, False, time.perf_counter() - start)
    _show(cells, out, outcome)
    return exit_status(cells, out, outcome)


def _run_shown(
    cells: Sequence[Cell],
    todo: int,
    out: Path,
    scheduler: str | None,
    workers: int,
    security: Any,
    force: bool,
    console: Console,
) -> CampaignOutcome:
    """:func:`verification.campaign.run_campaign` of the ``todo`` cells not finished.

    It shows a bar over them and a line per running cell: its phase and examples so far.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    from verification.campaign import connect, run_campaign, write_claims_table

    with (
        connect(scheduler, workers, security) as client,
        Progress(
            "[progress.description]{task.description}",
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=console,
        ) as progress,
    ):
        task = progress.add_task("cells", total=todo)
        running: dict[str, Any] = {}
        done: set[str] = set()
        lock = threading.Lock()  # events arrive on the client's event-loop thread

        def examples(cell_id: str, phase: str, count: int) -> None:
            with lock:
                if cell_id in done:
                    return
                if cell_id not in running:
                    running[cell_id] = progress.add_task("", total=None)
                text = f"{cell_id}: {phase}: {count} examples"
                progress.update(running[cell_id], description=text)

        def ended(cell: Cell, result: CellResult | None, crash: str | None) -> None:
            state = "crashed" if crash is not None else "finished"
            progress.console.print(f"{cell.id}: {state}")
            with lock:
                done.add(cell.id)
                if cell.id in running:
                    progress.remove_task(running.pop(cell.id))
            progress.advance(task)

        return run_campaign(
            cells, out, client, force=force, on_cell=ended, on_progress=examples,
            on_merged=write_claims_table,
        )  # fmt: skip


def _show(cells: Sequence[Cell], out: Path, outcome: CampaignOutcome) -> None:
    """The final table, one row per cell, the counts, and one line per crashed cell."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"campaign {out}")
    for column in ("design", "scenario", "law", "seed", "properties"):
        table.add_column(column)
    for cell in cells:
        table.add_row(*_row(cell, out))
    Console().print(table)
    print(
        f"{len(outcome.ran)} cells run, {len(outcome.skipped)} already finished, "
        f"{len(outcome.crashed)} crashed, in {outcome.seconds:.1f} s; "
        f"{out / 'campaign.json'}, {out / 'claims.md'}"
    )
    for name, text in outcome.crashed.items():
        last = text.strip().splitlines()[-1] if text.strip() else ""
        print(
            f"CRASHED: {name}: {last} (traceback in {out}/cells/{name}/crash.txt)", file=sys.stderr
        )


def _campaign_arguments(campaign: argparse.ArgumentParser) -> None:
    campaign.add_argument("--out", type=Path, required=True, help="folder of the campaign")
    campaign.add_argument("--config", type=Path, help="a TOML file with any of the keys below")
    campaign.add_argument("--designs", help="comma-separated designs; default tv-asymmetric-blf")
    campaign.add_argument("--laws", help="comma-separated laws; default paper,sign-corrected")
    campaign.add_argument("--scenarios", help="comma-separated; default both paper scenarios")
    campaign.add_argument(
        "--properties", action="append", metavar="NAMES", help="comma-separated; default all"
    )
    campaign.add_argument("--seeds", type=_positive_int, help="seeds 1..N; default 1")
    campaign.add_argument(
        "--examples", type=_positive_int, help="examples per property's search; default 200"
    )
    campaign.add_argument(
        "--iid", type=_non_negative_int, metavar="N", help="i.i.d. draws per cell; default 0"
    )
    campaign.add_argument(
        "--horizon", type=_horizon, help="simulated time per example in s; default 30"
    )
    campaign.add_argument(
        "--torque-limits",
        metavar="N,N,...",
        help="run every cell also with actuators limited to each of these torques in N m per "
        "joint (a column group per limit in the claims table); default: none",
    )
    campaign.add_argument(
        "--workers", type=_positive_int, help="local workers; default: the number of cores"
    )
    campaign.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="connect to a running Dask scheduler (tcp:// or tls://) instead of a local cluster",
    )
    campaign.add_argument("--tls-ca-file", type=Path, help="TLS: CA certificate (with tls://)")
    campaign.add_argument("--tls-cert", type=Path, help="TLS: this client's certificate")
    campaign.add_argument("--tls-key", type=Path, help="TLS: this client's private key")
    campaign.add_argument("--force", action="store_true", help="redo finished cells too")
