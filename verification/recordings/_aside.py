"""Recordings written by a second process, started before the work that precedes them.

Loading Rerun costs about as much as a short ``check``'s search to its first counterexample
(docs/explanation/performance.md), so the two overlap. Inside :func:`recordings_aside`, a
process started at once loads :mod:`verification.recordings._recording` while this one
searches; :func:`write_aside` then hands it each recording and waits until the file is in
place, so that the files appear in the same order, and each is written exactly as
:func:`~verification.recordings.write_recording` writes it in this process. Outside the
context, or once that process has gone, :func:`write_aside` writes here.

The job carries everything the file shows: the trace, the verdict with its series
(:func:`~verification.properties.with_series`, completed here, where the process's STL
requirements and plug-in designs are registered), the scenario as JSON and the panel.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import traceback
from collections.abc import Iterator
from multiprocessing.connection import Connection
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # this module is imported before the search loads them
    from verification.panel import Panel
    from verification.properties import Verdict
    from verification.simulation import Trace

#: Seconds between two looks at whether the writing process is still alive while waiting.
POLL = 0.5

_WRITER: list[tuple[multiprocessing.process.BaseProcess, Connection]] = []


def _serve(connection: Connection) -> None:
    """The second process: load Rerun, then write each recording sent until the pipe closes.

    It also ends when :func:`recordings_aside` stops it.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # an interrupt is the search's to handle
    from verification.recordings import _recording as recording

    while True:
        try:
            job = connection.recv()
        except EOFError:
            return
        try:
            reply: tuple[str, Any] = ("written", recording.write_recording(*job))
        except Exception as error:  # reported to the caller, who raises it
            reply = ("failed", RuntimeError(f"{error!r}\n{traceback.format_exc()}"))
        connection.send(reply)


@contextlib.contextmanager
def recordings_aside() -> Iterator[None]:
    """Within the context, :func:`write_aside` hands recordings to a process started now.

    The process is started by ``spawn`` (a fresh interpreter: nothing of this process's
    threads or locks is copied) and ignores interrupts. On leaving, no recording is in
    progress (:func:`write_aside` waits for each), so the process is stopped at once.
    """
    context = multiprocessing.get_context("spawn")
    ours, theirs = context.Pipe()
    process = context.Process(target=_serve, args=(theirs,), daemon=True, name="recordings")
    process.start()
    theirs.close()
    _WRITER.append((process, ours))
    try:
        yield
    finally:
        if (process, ours) in _WRITER:
            _WRITER.remove((process, ours))
        ours.close()
        process.terminate()
        process.join()


def write_aside(
    path: Path, trace: Trace, verdict: Verdict, scenario_json: dict[str, Any], panel: Panel
) -> Path:
    """Write the recording of ``trace`` failing ``verdict`` to ``path``, atomically.

    It is written by the process of :func:`recordings_aside` if one is running, else here;
    ``path`` is returned.

    Raises
    ------
    RuntimeError
        If the writing process failed to write it (with its traceback).
    """
    from verification import properties

    verdict = properties.with_series(trace, verdict)
    job = (path, trace, verdict, scenario_json, panel)
    if _WRITER:
        process, connection = _WRITER[-1]
        try:
            connection.send(job)
            while not connection.poll(POLL):
                if not process.is_alive():
                    raise EOFError
            status, value = connection.recv()
        except (EOFError, OSError):
            _WRITER.remove((process, connection))  # gone: write here from now on
        else:
            if status == "failed":
                raise value
            return Path(value)
    from verification.recordings._recording import write_recording  # loads rerun

    return write_recording(*job)
