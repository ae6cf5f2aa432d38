"""The one check every configuration reader shares: keys it does not know are refused.

A typo in a config key must not pass silently (the run would quietly use a default), so every
reader of a mapping — run configs, agent and model-training configs, physical parameters — calls
:func:`refuse_unknown`, which names the unknown keys and lists the known ones.
:func:`field_docs` reads the comments a config dataclass documents its fields with (so the CLI's
flags are made from the fields, their types and their comments, not written by hand).
"""

from __future__ import annotations

import dataclasses
import inspect
import io
import math
import tokenize
from collections.abc import Iterable
from typing import Any

__all__ = ["field_docs", "field_names", "refuse_unknown"]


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


def field_docs(cls: Any) -> dict[str, str]:
    """Each field's comment in the source of dataclass ``cls`` and its bases: the comment on
    the field's line, else the block of comment lines right above it (``""`` where none)."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass) or klass is object:
            continue
        try:
            source = inspect.getsource(klass)
        except (OSError, TypeError):
            continue
        names = {f.name for f in dataclasses.fields(klass)}
        above: list[str] = []
        trailing: dict[int, str] = {}
        for tok in tokenize.generate_tokens(io.StringIO(source).readline):
            if tok.type == tokenize.COMMENT:
                trailing[tok.start[0]] = tok.string.lstrip("#").strip()
        for number, line in enumerate(source.splitlines(), start=1):
            stripped = line.strip()
            if stripped.startswith("#"):
                above.append(stripped.lstrip("#").strip())
                continue
            name = stripped.split(":", 1)[0].strip() if ":" in stripped else ""
            if name in names and not stripped.startswith(("def ", "@")):
                docs[name] = trailing.get(number, "") or " ".join(above)
            above = []
    return docs


def check_finite(where: str, **values: Any) -> None:
    """``ValueError`` naming the first of ``values`` (numbers, or sequences of numbers) that is
    not a finite number."""
    for name, value in values.items():
        items = value if isinstance(value, tuple | list) else (value,)
        for item in items:
            number = isinstance(item, int | float) and not isinstance(item, bool)
            if not number or not math.isfinite(item):
                raise ValueError(f"{where}: {name} must be finite numbers, got {value!r}")
