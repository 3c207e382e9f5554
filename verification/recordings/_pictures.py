"""Pictures: each recording as the Rerun viewer lays it out, as a small PNG beside it.

The viewer shipped with rerun-sdk runs headless (``--headless``, its gRPC server bound to
127.0.0.1 on a free port) under ``xvfb-run``, rendering with Mesa's software Vulkan driver
(lavapipe). The harness opens the recording in it, waits until it has loaded, puts the time
cursor on the violation (paused), takes a screenshot, and stops the viewer; the screenshot is
downscaled and quantised (Pillow) and written atomically. Every recording has a time limit,
so a viewer that hangs is stopped rather than waited for.
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from verification.files import atomic_target

#: What to install where the display tools are missing.
INSTALL = "apt-get install -y mesa-vulkan-drivers xvfb"

#: Where Vulkan drivers register themselves (the Vulkan loader's search path).
VULKAN_ICDS = (Path("/usr/share/vulkan/icd.d"), Path("/etc/vulkan/icd.d"))

#: Size of the viewer's window, in logical points.
WINDOW = (1600, 1000)

#: Width of a picture in pixels: the window at one pixel per point, legible and ~200 KB.
WIDTH = 1600

#: Colours of a picture: the viewer's dark theme uses few, and 128 keep text smooth.
COLOURS = 128


#: Seconds between the first frames and the picture, for the plots to fit their scales.
SETTLE = 1.0


class ToolsMissing(Exception):
    """The viewer cannot render here: ``xvfb-run`` or a Vulkan driver is missing."""


def missing_tools() -> str:
    """What is missing to render pictures, or ``""``: names the command that installs it."""
    missing = []
    if shutil.which("xvfb-run") is None:
        missing.append("xvfb-run")
    if not any(folder.is_dir() and any(folder.glob("*.json")) for folder in VULKAN_ICDS):
        missing.append("a Vulkan driver")
    if not missing:
        return ""
    return f"{' and '.join(missing)} not found: install them with `{INSTALL}`"


def viewer_binary() -> Path:
    """The viewer binary shipped in rerun-sdk (the ``rerun`` command is a Python shim over it)."""
    spec = importlib.util.find_spec("rerun_cli")
    if spec is None or spec.origin is None:
        raise ToolsMissing("rerun-sdk's viewer (the rerun_cli package) is not installed")
    binary = Path(spec.origin).parent / "rerun"
    if not binary.is_file():
        raise ToolsMissing(f"rerun-sdk's viewer binary is missing ({binary})")
    return binary


def violation_time(recording: Path) -> float | None:
    """The ``sim_time`` in seconds the recording marks its violation at, from its properties.

    ``violation_time`` where the recording has it, else a finite ``time`` (recordings written
    before it), else ``None``.
    """
    from rerun.chunk import RrdReader

    found: dict[str, float] = {}
    for chunk in RrdReader(recording).store().stream():
        if chunk.entity_path == "/__properties/counterexample":
            for name, values in chunk.to_record_batch().to_pydict().items():
                field = name.rsplit(":", 1)[-1]
                if field in ("violation_time", "time") and values and values[0]:
                    found[field] = float(values[0][0])
    for name in ("violation_time", "time"):
        if math.isfinite(found.get(name, math.nan)):
            return found[name]
    return None


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


@contextlib.contextmanager
def _headless_viewer(port: int, log: Path) -> Iterator[subprocess.Popen[bytes]]:
    """A headless viewer on 127.0.0.1:``port`` under ``xvfb-run``, stopped when the block ends.

    It runs in its own process group (with its X server), which is what is stopped.
    """
    width, height = WINDOW
    command = [
        "xvfb-run",
        "--auto-servernum",
        str(viewer_binary()),
        "--headless",
        "--bind",
        "127.0.0.1",
        "--port",
        str(port),
        "--window-size",
        f"{width}x{height}",
        "--hide-welcome-screen",
    ]
    environment = {**os.environ, "XDG_RUNTIME_DIR": str(log.parent)}
    with open(log, "wb") as output:
        viewer = subprocess.Popen(
            command,
            stdout=output,
            stderr=subprocess.STDOUT,
            env=environment,
            start_new_session=True,
        )
    try:
        yield viewer
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(viewer.pid, signal.SIGTERM)
        try:
            viewer.wait(timeout=5)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(viewer.pid, signal.SIGKILL)
            viewer.wait(timeout=5)


def _client(url: str) -> Any:
    """A client driving the viewer at ``url``.

    It is ``rerun.Viewer`` (rerun-sdk 0.46 on), else the same interface as
    ``rerun.experimental.ViewerClient`` (0.41 to 0.45).
    """
    import rerun as rr

    client = getattr(rr, "Viewer", None)
    if client is None:
        client = importlib.import_module("rerun.experimental").ViewerClient
    return client(url)


def _screenshot(recording: Path, shot: Path, moment: float | None, timeout: float) -> None:
    """Open ``recording`` in a headless viewer, pause on ``moment`` (if any), save the screen."""
    deadline = time.monotonic() + timeout
    with tempfile.TemporaryDirectory(prefix="blf-pictures-") as scratch:
        log = Path(scratch) / "viewer.log"
        port = _free_port()
        with _headless_viewer(port, log) as process:
            viewer = None
            while viewer is None:
                if process.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"the viewer did not start: {_tail(log)}")
                try:
                    viewer = _client(f"rerun+http://127.0.0.1:{port}/proxy")
                    viewer.get_state()
                except (ConnectionError, RuntimeError, TimeoutError):
                    viewer = None
                    time.sleep(0.2)
            if hasattr(viewer, "set_settings"):  # 0.46 on: no toasts over the views
                viewer.set_settings({"show_notification_toasts": False})
            viewer.open(str(recording.resolve()))
            while viewer.get_state().loading:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"{recording} did not load within {timeout:g} s")
                time.sleep(0.2)
            if moment is not None:
                viewer.set_time("sim_time", duration=moment, play_state="paused")
            # The plots fit their scales to the data over the first frames: a first shot
            # renders them, the second is the picture.
            viewer.save_screenshot(str(shot))
            time.sleep(SETTLE)
            viewer.save_screenshot(str(shot))


def _tail(log: Path) -> str:
    text = log.read_text(errors="replace") if log.exists() else ""
    return " | ".join(text.strip().splitlines()[-3:]) or "no output"


def render(recording: Path, picture: Path, timeout: float = 90.0) -> Path:
    """Render ``recording`` to ``picture`` (PNG, :data:`WIDTH` wide) and return ``picture``.

    Raises
    ------
    ToolsMissing
        If ``xvfb-run``, a Vulkan driver or the viewer binary is missing.
    TimeoutError
        If the viewer does not load the recording within ``timeout`` seconds.
    """
    from PIL import Image

    problem = missing_tools()
    if problem:
        raise ToolsMissing(problem)
    moment = violation_time(recording)
    with tempfile.TemporaryDirectory(prefix="blf-shot-") as scratch:
        shot = Path(scratch) / "shot.png"
        _screenshot(recording, shot, moment, timeout)
        with Image.open(shot) as image:
            height = math.ceil(image.height * WIDTH / image.width)
            small = image.convert("RGB").resize((WIDTH, height), Image.Resampling.LANCZOS)
        quantised = small.quantize(colors=COLOURS, method=Image.Quantize.MEDIANCUT)
        with atomic_target(picture, suffix=".png") as temporary:
            quantised.save(temporary, format="PNG", optimize=True)
    return picture


def render_folder(
    folder: Path, force: bool = False, timeout: float = 90.0
) -> Iterator[tuple[Path, str, bool]]:
    """Render every ``.rrd`` under ``folder`` to a PNG beside it (same stem).

    Yields ``(recording, what happened, whether it failed)`` for each, in order. A recording
    whose picture is newer than it is skipped unless ``force``; one that fails (a viewer that
    does not start or load within ``timeout`` seconds, a file that is not a counterexample
    recording) is reported and the next one tried.

    Raises
    ------
    ToolsMissing
        Before any work, if the display tools are missing.
    """
    problem = missing_tools()
    if problem:
        raise ToolsMissing(problem)
    for recording in sorted(folder.rglob("*.rrd")):
        picture = recording.with_suffix(".png")
        fresh = picture.exists() and picture.stat().st_mtime >= recording.stat().st_mtime
        if fresh and not force:
            yield recording, f"{picture.name} is up to date (--force redraws it)", False
            continue
        try:
            render(recording, picture, timeout)
        except (OSError, RuntimeError, ValueError) as error:
            yield recording, f"failed: {error}", True
            continue
        yield recording, f"wrote {picture.name} ({picture.stat().st_size // 1024} KB)", False
