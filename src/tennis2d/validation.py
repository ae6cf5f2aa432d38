"""The one check every configuration reader shares: keys it does not know are refused.

A typo in a config key must not pass silently (the run would quietly use a default), so every
reader of a mapping — run configs, agent and model-training configs, physical parameters — calls
:func:`refuse_unknown`, which names the unknown keys and lists the known ones.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any

__all__ = ["field_names", "refuse_unknown"]


def refuse_unknown(given: Iterable[str], known: Iterable[str], what: str) -> None:
    """Raise ``ValueError("unknown <what> [...]; known: [...]")`` if ``given`` has a key not in
    ``known``; ``what`` names the keys, e.g. ``"run config key(s)"``."""
    known = sorted(known)
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise ValueError(f"unknown {what} {unknown}; known: {known}")


def field_names(cls: Any) -> list[str]:
    """The field names of a dataclass (the keys its ``from_dict`` accepts)."""
    return [f.name for f in dataclasses.fields(cls)]
