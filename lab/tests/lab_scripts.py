"""The lab's scripts (``lab/scripts/``, and the repository's ``scripts/``) imported as modules."""

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

LAB = Path(__file__).resolve().parents[1]
ROOT = LAB.parent


def load_script(name: str) -> ModuleType:
    """``lab/scripts/NAME.py`` (or ``scripts/NAME.py``) imported as a module."""
    path = LAB / "scripts" / f"{name}.py"
    if not path.exists():
        path = ROOT / "scripts" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    # Registered before it runs, as an import would: its dataclasses look their module up.
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
