"""The machine a figure was measured on: its CPU model, recorded beside every evaluation and run.

The same seed trains a different agent on another CPU (training differs in the last float bits
between CPU models, and a trained policy can differ a lot after that), so a file a reader may
quote names the CPU it came from.
"""

from __future__ import annotations

import contextlib
import platform
from pathlib import Path

__all__ = ["cpu_model"]


def cpu_model() -> str:
    """This machine's CPU model, as the kernel names it (``platform.processor()`` elsewhere)."""
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"
