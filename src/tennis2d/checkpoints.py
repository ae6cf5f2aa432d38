"""Files that must never be left half-written, and safe loading of the ones we write.

Every checkpoint, model and log rewrite goes to a temporary file next to its target, is flushed
to disk, then renamed over it: a kill at any moment leaves the old file or the new one.
Loading uses ``torch.load(weights_only=True)``: tensors and plain values, never pickled code.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

__all__ = ["load_checkpoint", "save_atomic", "write_text_atomic"]


def save_atomic(obj: Any, path: Path) -> None:
    """``torch.save`` to a temporary file, flushed to disk, then renamed over ``path``."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        torch.save(obj, f)
        f.flush()
        os.fsync(f.fileno())
    tmp.replace(path)


def write_text_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load a checkpoint or policy file safely (tensors and plain values only)."""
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
