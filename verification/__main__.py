"""Entry point of ``python -m verification``."""

import signal
import sys
from types import FrameType

from verification.cli import main


def _terminate(signum: int, frame: FrameType | None) -> None:
    # A killed run ends like an interrupted one: the check writes what it found and exits 130.
    raise KeyboardInterrupt


if __name__ == "__main__":  # not when a spawned process (verification.recordings._aside) imports it
    signal.signal(signal.SIGTERM, _terminate)
    sys.exit(main())
