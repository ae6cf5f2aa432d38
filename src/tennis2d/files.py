"""Files a reader may trust: one atomic writer for all of them, and safe loading of ours.

Every checkpoint, model, dataset, log, report, result and video is written by :func:`atomic`:
to a temporary file next to its target, flushed to disk, then renamed over it, so a kill at any
moment leaves the old file or the new one, never half of one. Loading uses
``torch.load(weights_only=True)``: tensors and plain values, never pickled code.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = [
    "atomic",
    "atomic_path",
    "load_checkpoint",
    "save_atomic",
    "write_json_atomic",
    "write_text_atomic",
]


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path to write ``path``'s new content to (by any library); renamed over
    ``path`` when the block ends without error, removed when it raises. The temporary name
    keeps the suffix, for writers that pick their format by it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        yield tmp
        with open(tmp, "rb+") as f:  # flush what the library wrote to disk before the rename
            os.fsync(f.fileno())
        tmp.replace(path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


@contextlib.contextmanager
def atomic(path: str | Path, mode: str = "w") -> Iterator[IO[Any]]:
    """An open file (``"w"`` text, ``"wb"`` binary) whose content replaces ``path`` atomically."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic() writes with mode 'w' or 'wb', not {mode!r}")
    with atomic_path(path) as tmp, open(tmp, mode) as f:
        yield f
        f.flush()


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic(path) as f:
        f.write(text)


def write_json_atomic(path: str | Path, obj: Any) -> None:
    """``obj`` as indented, key-sorted JSON with a final newline."""
    write_text_atomic(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def save_atomic(obj: Any, path: str | Path) -> None:
    """``torch.save`` of ``obj``, atomically."""
    import torch

    with atomic(path, "wb") as f:
        torch.save(obj, f)


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load a checkpoint or policy file safely (tensors and plain values only)."""
    import torch

    path = Path(path)
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise
    except Exception as e:
        raise ValueError(
            f"{path} is not a readable tennis2d checkpoint ({type(e).__name__}: {e}); "
            "delete it to start the run over"
        ) from None
