"""Shared test set-up: no window, no sound, and the reduced-versus-full switch for slow checks."""

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

# Slow checks run a reduced count by default (what CI runs); TENNIS2D_FULL=1 runs the full count.
FULL = os.environ.get("TENNIS2D_FULL", "") == "1"
