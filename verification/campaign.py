"""Campaigns: the matrix of checks (design x law x scenario x properties x seed) on Dask.

``torque_limits`` adds one more run of every cell per actuator limit (N m on both joints); the
claims table shows them as a column group per limit.

One cell is one :func:`verification.search.run_check` (searches, then the i.i.d. phase) of one
design, law, base scenario, property set and seed. Cells are independent, so they run as Dask
tasks: on a :class:`distributed.LocalCluster` of single-threaded workers bound to 127.0.0.1,
or on the workers of a running scheduler (``--scheduler ADDRESS``; ``tls://`` with Dask's
security settings). The same code path serves both: a :class:`distributed.Client` and
:func:`run_campaign`.

A worker checks into a private temporary folder and returns the cell's files as bytes, so
workers need no shared file system; the client writes them under ``DIR/cells/<cell-id>/``,
each atomically and ``summary.json`` last: a cell is finished when its ``summary.json`` says
``state: finished``. A second run therefore does only the cells not finished (``force``
redoes them). After every cell ``DIR/campaign.json`` is regenerated from what ``DIR/cells/``
holds, and the command line (``on_merged``) renders ``DIR/claims.md`` from it.

A worker refuses a cell when its copy of ``controller/`` and ``verification/`` differs from the
client's (:func:`source_digest`): results from another version of the harness must not mix,
and equal sources mean each worker loads the compiled kernel from numba's on-disk cache
(``cache=True``) rather than compiling it per cell.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import math
import tempfile
import time
import tomllib
import traceback
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from controller import SCENARIOS, Scenario, ScenarioError
from controller import laws as known_laws
from controller.designs import DESIGNS
from controller.designs import designs as known_designs
from verification.catalog import PROPERTIES, verdict_exit
from verification.files import write_atomic
from verification.scenarios import design_base
from verification.search import Summary

#: The matrix behind ``reports/claims.md``: every design, both paper scenarios, both laws, seed 1.
DEFAULTS: dict[str, Any] = {
    "designs": list(DESIGNS),
    "laws": ["paper", "sign-corrected"],
    "scenarios": list(SCENARIOS),
    "properties": list(PROPERTIES),
    "seeds": 1,
    "examples": 200,
    "iid": 0,
    "horizon": None,
    # Each cell also runs once per limit (N m on both joints): a column group of the claims.
    "torque_limits": [],
}

#: Keys a ``--config`` TOML file may hold (those of :data:`DEFAULTS`, and ``workers``).
CONFIG_KEYS = (*DEFAULTS, "workers")


class CampaignError(ValueError):
    """A campaign description that cannot run: the message names the field and the value."""


@dataclass(frozen=True)
class Cell:
    """One check of the matrix. ``horizon`` ``None`` keeps the scenario's own (30 s);
    ``torque_limit`` ``None`` is the ideal actuator, else the limit in N m on both joints."""

    design: str
    law: str
    scenario: str
    properties: tuple[str, ...]
    seed: int
    examples: int
    iid: int = 0
    horizon: float | None = None
    torque_limit: float | None = None

    @property
    def id(self) -> str:
        """``<design>-<scenario>-<law>-seed<seed>-<hash>``, the hash over every axis.

        Changing the size or the property set makes another cell: a resumed campaign never
        takes a cell of another size for a finished one.
        """
        digest = hashlib.sha256(json.dumps(self.axes(), sort_keys=True).encode()).hexdigest()
        limit = "" if self.torque_limit is None else f"-tau{self.torque_limit:g}"
        return f"{self.design}-{self.scenario}-{self.law}{limit}-seed{self.seed}-{digest[:8]}"

    def axes(self) -> dict[str, Any]:
        """The cell's axes as plain data."""
        out = asdict(self)
        out["properties"] = list(self.properties)
        if self.torque_limit is None:  # so that the ids of cells without one stay as they were
            del out["torque_limit"]
        return out

    def base(self) -> Scenario:
        """The base scenario of the cell, under its design, law, horizon and torque limit
        (:func:`verification.scenarios.design_base`: the constant barrier starts at ``xd(0)``).
        """
        changes: dict[str, Any] = {"law": self.law}
        if self.horizon is not None:
            changes["horizon"] = self.horizon
        if self.torque_limit is not None:
            changes["torque_limit"] = (self.torque_limit, self.torque_limit)
        return design_base(self.scenario, self.design, **changes)


def _names(value: Any, key: str, known: Sequence[str]) -> list[str]:
    if isinstance(value, str):
        value = [n.strip() for n in value.split(",") if n.strip()]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise CampaignError(f"{key} must be a non-empty list of names, got {value!r}")
    unknown = sorted(set(value) - set(known))
    if unknown:
        raise CampaignError(f"unknown {key} {unknown}; known: {', '.join(known)}")
    return list(dict.fromkeys(value))


def _count(value: Any, key: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise CampaignError(f"{key} must be an integer of at least {low}, got {value!r}")
    return value


def matrix(settings: dict[str, Any]) -> list[Cell]:
    """The cells of a campaign described by ``settings`` (keys of :data:`DEFAULTS`).

    Missing keys take :data:`DEFAULTS`; ``seeds`` ``N`` means seeds ``1 .. N``.

    Raises
    ------
    CampaignError
        Naming the first key whose value cannot run.
    """
    unknown = sorted(set(settings) - set(CONFIG_KEYS))
    if unknown:
        raise CampaignError(f"unknown campaign keys {unknown}; known: {', '.join(CONFIG_KEYS)}")
    given = {**DEFAULTS, **{k: v for k, v in settings.items() if v is not None}}
    designs = _names(given["designs"], "designs", list(known_designs()))
    laws = _names(given["laws"], "laws", list(known_laws()))
    scenarios = _names(given["scenarios"], "scenarios", list(SCENARIOS))
    chosen = set(_names(given["properties"], "properties", PROPERTIES))
    names = tuple(p for p in PROPERTIES if p in chosen)
    seeds = _count(given["seeds"], "seeds", 1)
    examples = _count(given["examples"], "examples", 1)
    iid = _count(given["iid"], "iid", 0)
    horizon = given["horizon"]
    if horizon is not None and not (
        isinstance(horizon, int | float) and not isinstance(horizon, bool) and horizon > 0
    ):
        raise CampaignError(f"horizon must be a positive number of seconds, got {horizon!r}")
    if horizon is not None and not math.isfinite(horizon):
        raise CampaignError(f"horizon must be finite, got {horizon!r}")
    limits = _limits(given["torque_limits"])
    for limit in limits:  # refused here, with the scenario's reason, rather than in a worker
        try:
            Cell(designs[0], laws[0], scenarios[0], names, 1, examples, iid, horizon, limit).base()
        except ScenarioError as error:
            raise CampaignError(f"torque_limits: {limit:g} N m cannot run: {error}") from error
    return [
        Cell(design, law, scenario, names, seed, examples, iid, horizon, limit)
        for limit in [None, *limits]
        for design in designs
        for scenario in scenarios
        for law in laws
        for seed in range(1, seeds + 1)
    ]


def _limits(value: Any) -> list[float]:
    """``torque_limits``: numbers of N m (a list, or ``"5,50"``), sorted; a scenario judges
    their values."""
    if isinstance(value, str):
        try:
            value = [float(v) for v in value.split(",") if v.strip()]
        except ValueError:
            raise CampaignError(f"torque_limits must be numbers N,N,..., got {value!r}") from None
    numbers = isinstance(value, list) and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    )
    if not numbers:
        raise CampaignError(f"torque_limits must be a list of numbers of N m, got {value!r}")
    return sorted({float(v) for v in value})


def load_config(path: Path) -> dict[str, Any]:
    """The settings of a ``--config`` TOML file (keys of :data:`CONFIG_KEYS`).

    Raises
    ------
    CampaignError
        If the file cannot be read, is not TOML, or holds an unknown key.
    """
    try:
        settings = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise CampaignError(f"cannot read the campaign config {path}: {error}") from error
    unknown = sorted(set(settings) - set(CONFIG_KEYS))
    if unknown:
        raise CampaignError(f"{path}: unknown keys {unknown}; known: {', '.join(CONFIG_KEYS)}")
    return settings


@functools.cache
def source_digest() -> str:
    """SHA-256 over the sources of ``controller/`` and ``verification/`` (paths and bytes).

    Read once per process, when it first runs a cell: what the process imported, not what
    the files hold after an edit.
    """
    digest = hashlib.sha256()
    for name, path in source_files():
        digest.update(f"{name}\0".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def source_files() -> list[tuple[str, Path]]:
    """Every module of ``controller/`` and ``verification/``, subpackages included, by its
    name relative to the folder that holds both (``verification/search/_check.py``)."""
    import controller
    import verification

    out = []
    for package in (controller, verification):
        root = Path(str(package.__file__)).parent
        out += [
            (path.relative_to(root.parent).as_posix(), path) for path in sorted(root.rglob("*.py"))
        ]
    return out


@dataclass(frozen=True)
class CellResult:
    """What a worker sends back: the cell's ``summary.json`` content and its files' bytes."""

    cell: Cell
    summary: dict[str, Any]
    files: dict[str, bytes] = field(repr=False)


#: The Dask event topic on which workers report a cell's progress (phase, examples so far).
PROGRESS_TOPIC = "blf-harness-progress"


def _reporter(cell: Cell, every: float = 1.0) -> Callable[[str, int, dict[str, float]], None]:
    """A ``run_check`` progress callback that logs a Dask event at most once per ``every`` s.

    Outside a Dask worker (a cell run in the client's process) it reports nothing.
    """
    from distributed import get_worker

    last_time, last_phase = -math.inf, ""

    def report(phase: str, count: int, margins: dict[str, float]) -> None:
        nonlocal last_time, last_phase
        now = time.monotonic()
        if phase == last_phase and now - last_time < every:
            return
        last_time, last_phase = now, phase
        with contextlib.suppress(ValueError):  # not on a worker
            message = {"cell": cell.id, "phase": phase, "examples": count}
            get_worker().log_event(PROGRESS_TOPIC, message)

    return report


def run_cell(cell: Cell, digest: str) -> CellResult:
    """Run one cell (on a worker): check into a private folder, return everything it wrote.

    While it runs, the worker logs its progress as Dask events on :data:`PROGRESS_TOPIC`.

    Raises
    ------
    RuntimeError
        If this worker's harness sources differ from the client's (``digest``).
    """
    import socket

    from verification.search import run_check

    mine = source_digest()
    if mine != digest:
        raise RuntimeError(
            f"worker {socket.gethostname()} imports other harness sources than the client "
            f"(digest {mine[:12]} != {digest[:12]}): install the same version on every worker"
        )
    with tempfile.TemporaryDirectory(prefix="blf-cell-") as folder, warnings.catch_warnings():
        # The worker's own threads touch the global ``random`` module while Hypothesis draws;
        # the strategies do not use it, so Hypothesis's warning about it says nothing here.
        warnings.filterwarnings("ignore", message="Do not use the `random` module")
        out = Path(folder)
        summary = run_check(
            cell.base(),
            scenario_name=cell.scenario,
            law=cell.law,
            examples=cell.examples,
            seed=cell.seed,
            out=out,
            names=cell.properties,
            iid=cell.iid,
            progress=_reporter(cell),
        )
        files = {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.is_file()}
    document = summary.to_json()
    document["cell"] = {"id": cell.id, **cell.axes()}
    document["worker"] = socket.gethostname()
    return CellResult(cell, document, files)


def warm_up() -> float:
    """Load what every cell needs into this process; return the seconds it took.

    What every cell needs is Hypothesis, the compiled kernel from its on-disk cache, and Rerun.

    Run once per worker (``client.run(warm_up)``) before the cells, it is a worker's start-up
    cost, paid once per campaign, which then falls on no cell.
    """
    start = time.perf_counter()
    import rerun  # noqa: F401  (recordings of counterexamples)

    from controller import paper_static
    from verification.simulation import simulate

    simulate(paper_static(horizon=0.01))
    return time.perf_counter() - start


def _summary(folder: Path) -> Summary | None:
    """The summary in ``folder``, ``None`` if there is none or it is not one."""
    try:
        return Summary.read(folder / "summary.json")
    except (OSError, ValueError):
        return None


def cell_summary(out: Path, cell: Cell) -> Summary | None:
    """The summary of ``cell`` under the campaign folder ``out``, ``None`` if it has none."""
    return _summary(out / "cells" / cell.id)


def finished(out: Path, cell: Cell) -> bool:
    """Whether ``out`` holds the finished summary of ``cell``."""
    summary = cell_summary(out, cell)
    return summary is not None and summary.finished


def measured_seconds(out: Path, cell: Cell) -> float | None:
    """How long ``cell`` took when it last ran under ``out``, if its summary says."""
    summary = cell_summary(out, cell)
    return None if summary is None else summary.seconds


def base_evaluations(cell: Cell) -> float:
    """Right-hand-side evaluations of one simulation of the cell's base scenario.

    This is the cost of a run of the cell, by which :func:`submission_order` ranks cells never
    run (a constant-barrier cell's run rings at 100 rad/s and takes about 10 times a quadratic
    one's).
    """
    from verification.simulation import simulate

    return float(simulate(cell.base()).evaluations)


def submission_order(
    cells: Sequence[Cell], out: Path, cost: Callable[[Cell], float] | None = None
) -> list[Cell]:
    """The cells longest first, by the seconds each took when it last ran under ``out``.

    A campaign's makespan is set by its longest cells: started last, one of them runs alone
    while the other workers idle (how much cells differ: docs/explanation/performance.md).
    Cells never run come before the measured ones, since nothing says they are short; among
    them the costliest first by ``cost`` (:func:`base_evaluations`), if given, else in their
    order.
    """
    seconds = {c.id: measured_seconds(out, c) for c in cells}
    unknown = [c for c in cells if seconds[c.id] is None]
    if cost is not None and len(unknown) > 1:
        costs = {c.id: cost(c) for c in unknown}
        unknown.sort(key=lambda c: -costs[c.id])
    known = [c for c in cells if seconds[c.id] is not None]
    return unknown + sorted(known, key=lambda c: -(seconds[c.id] or 0.0))


def _save(out: Path, result: CellResult) -> None:
    """The cell's files, each atomically, ``summary.json`` last (it marks the cell finished).

    A redone cell's previous files go first, its summary before the rest, so that the folder
    never holds a finished summary beside files of another run.
    """
    folder = out / "cells" / result.cell.id
    (folder / "summary.json").unlink(missing_ok=True)
    if folder.is_dir():
        for stale in folder.iterdir():
            if stale.is_file() and stale.name not in result.files:
                stale.unlink()
    for name, data in result.files.items():
        write_atomic(folder / name, data)
    write_atomic(folder / "summary.json", (json.dumps(result.summary, indent=2) + "\n").encode())


def _entry(folder: Path) -> dict[str, Any] | None:
    """A cell's entry of ``campaign.json`` from its folder, ``None`` if it holds no cell."""
    crash = folder / "crash.txt"
    summary = _summary(folder)
    if summary is not None and summary.cell is not None:
        return {
            **summary.cell,
            "state": summary.state,
            "seconds": summary.raw["seconds"],
            "examples_simulated": summary.raw["examples"],
            "properties": {
                name: {"status": entry.status, "iid": entry.iid}
                for name, entry in summary.properties.items()
            },
        }
    if crash.is_file():
        return {"id": folder.name, "state": "crashed", "error": crash.read_text("utf-8")}
    return None


def write_merged(out: Path) -> Path:
    """``DIR/campaign.json`` from what ``DIR/cells/`` holds now."""
    folders = sorted(p for p in (out / "cells").glob("*") if p.is_dir())
    entries = [e for e in (_entry(p) for p in folders) if e is not None]
    path = out / "campaign.json"
    write_atomic(path, (json.dumps({"cells": entries}, indent=2) + "\n").encode())
    return path


#: Beside the campaign's tables: the digest of everything they were rendered from.
TABLE_INPUTS = "claims.inputs"


def tables_digest(out: Path) -> str:
    """A digest of what ``DIR/claims.md`` is rendered from.

    That is every file under ``DIR/cells/`` but the recordings and pictures (the summaries and
    counterexamples), the text of every module of ``controller/`` and ``verification/`` (which
    render the tables and compute the numerical checks), and the versions of the packages those
    checks run on.
    """
    import hashlib
    import importlib.metadata

    digest = hashlib.sha256()
    cells = sorted(p for p in (out / "cells").rglob("*") if p.suffix in (".json",))
    files = [(p.relative_to(out).as_posix(), p) for p in cells] + source_files()
    for name, path in files:
        digest.update(name.encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    for package in ("numpy", "scipy", "numba", "hypothesis"):
        digest.update(f"{package}=={importlib.metadata.version(package)}\0".encode())
    return digest.hexdigest()


def write_claims_table(out: Path) -> None:
    """Render ``DIR/claims.md`` and ``claims.json`` from the finished cells in ``DIR/cells/``.

    They are rendered if there is a finished cell; this is what the command line passes as
    ``on_merged``. Not rendered again when both are there and :func:`tables_digest` of what
    they were rendered from is unchanged (``DIR/claims.inputs``): the same inputs render the
    same bytes.
    """
    from verification.outputs import write_claims

    entries = json.loads((out / "campaign.json").read_text("utf-8"))["cells"]
    if not any(e.get("state") == "finished" for e in entries):
        return
    stamp = out / TABLE_INPUTS
    digest = tables_digest(out)
    rendered = (out / "claims.md").exists() and (out / "claims.json").exists()
    if rendered and stamp.exists() and stamp.read_text("utf-8").strip() == digest:
        return
    write_claims(out / "cells", out / "claims.md")
    write_atomic(stamp, (digest + "\n").encode())


@dataclass(frozen=True)
class CampaignOutcome:
    """Which cells ran, which were already finished, which crashed (id: traceback)."""

    ran: tuple[str, ...]
    skipped: tuple[str, ...]
    crashed: dict[str, str]
    interrupted: bool
    seconds: float


def run_campaign(
    cells: Sequence[Cell],
    out: Path,
    client: Any,
    *,
    force: bool = False,
    on_cell: Callable[[Cell, CellResult | None, str | None], None] | None = None,
    on_progress: Callable[[str, str, int], None] | None = None,
    on_merged: Callable[[Path], None] | None = None,
) -> CampaignOutcome:
    """Run the cells not finished under ``out`` on the workers of ``client``.

    Parameters
    ----------
    cells
        The matrix (:func:`matrix`).
    out
        The campaign's folder.
    client
        A :class:`distributed.Client`, local or remote.
    force
        Redo finished cells too.
    on_cell
        Called as each cell ends with the cell and its result, or the traceback of its crash.
    on_progress
        Called (in the client's event-loop thread) with a running cell's id, its phase and the
        distinct examples it has simulated so far, as its worker reports them.
    on_merged
        Called with ``out`` each time ``out/campaign.json`` has been rewritten (after each cell
        and at the end): the place to render tables from what the cells hold.

    Notes
    -----
    A ``KeyboardInterrupt`` cancels the cells still running; what finished stays written.
    """
    from distributed import as_completed

    start = time.perf_counter()
    todo = [c for c in cells if force or not finished(out, c)]
    skipped = tuple(c.id for c in cells if c not in todo)
    digest = source_digest()

    def merged(out: Path) -> None:
        write_merged(out)
        if on_merged is not None:
            on_merged(out)

    if on_progress is not None:
        shown = on_progress

        def relay(event: tuple[float, dict[str, Any]]) -> None:
            message = event[1]
            shown(str(message["cell"]), str(message["phase"]), int(message["examples"]))

        client.subscribe_topic(PROGRESS_TOPIC, relay)
    # Dask runs higher priorities first: the order of submission_order.
    ordered = submission_order(todo, out, base_evaluations)
    futures = {
        client.submit(
            run_cell, c, digest, pure=False, key=f"cell-{c.id}", priority=len(ordered) - i
        ): c
        for i, c in enumerate(ordered)
    }
    ran: list[str] = []
    crashed: dict[str, str] = {}
    interrupted = False
    try:
        for future in as_completed(futures):  # type: ignore[no-untyped-call]
            cell = futures[future]
            try:
                result: CellResult = future.result()
            except Exception as error:
                text = "".join(traceback.format_exception(error))
                crashed[cell.id] = text
                write_atomic(out / "cells" / cell.id / "crash.txt", text.encode())
                merged(out)
                if on_cell is not None:
                    on_cell(cell, None, text)
                continue
            _save(out, result)
            ran.append(cell.id)
            merged(out)
            if on_cell is not None:
                on_cell(cell, result, None)
    except KeyboardInterrupt:
        interrupted = True
        client.cancel(list(futures))
    finally:
        if on_progress is not None:
            client.unsubscribe_topic(PROGRESS_TOPIC)
    merged(out)
    return CampaignOutcome(tuple(ran), skipped, crashed, interrupted, time.perf_counter() - start)


@contextlib.contextmanager
def connect(
    scheduler: str | None,
    workers: int,
    security: Any = None,
) -> Iterator[Any]:
    """A Dask client: on a local cluster of ``workers`` single-threaded workers, or a scheduler.

    The local cluster listens on 127.0.0.1 only (its scheduler's HTTP endpoints too): a Dask
    scheduler runs whatever a client sends it. ``scheduler`` connects to a running one instead; a ``tls://``
    address uses ``security`` (a :class:`distributed.Security`), by default Dask's own
    configuration (``distributed.comm.tls.*``).
    """
    import dask
    from distributed import Client, LocalCluster, Security

    if scheduler is None:
        with (
            # The worker's statistical profiler samples the running thread's stack every
            # 10 ms for a dashboard this cluster does not serve.
            dask.config.set({"distributed.worker.profile.enabled": False}),
            LocalCluster(  # type: ignore[no-untyped-call]
                n_workers=workers,
                threads_per_worker=1,
                host="127.0.0.1",
                dashboard_address=None,
                processes=True,
            ) as cluster,
            Client(cluster) as client,  # type: ignore[no-untyped-call]
        ):
            yield client
        return
    chosen = security or Security()  # type: ignore[no-untyped-call]
    with Client(scheduler, security=chosen, timeout=30) as client:  # type: ignore[no-untyped-call]
        yield client


def exit_status(cells: Sequence[Cell], out: Path, outcome: CampaignOutcome) -> int:
    """The exit status of a campaign, as ``check``'s (:data:`verification.catalog.EXIT_CODES`).

    3 if a cell crashed or some property is a ``harness defect``, else 130 if interrupted,
    else 1 if some cell has a confirmed violation, else 5 if some property is undecided, else 0.
    """
    statuses = [status for cell in cells for status in _statuses(out, cell).values()]
    if outcome.crashed:
        return 3
    return verdict_exit(statuses, outcome.interrupted)


def _statuses(out: Path, cell: Cell) -> dict[str, str]:
    summary = cell_summary(out, cell)
    return {} if summary is None else summary.statuses()
