"""What the benchmarks share: timing a call (each benchmark is run as a script, so this folder
is on its import path)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any


def seconds_per_call(fn: Callable[[], Any], n: int) -> float:
    """Mean wall-clock seconds of ``n`` calls of ``fn``."""
    start = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - start) / n
