"""The work done over a sweep's runs, in its bar: a count, the recent rate and an ETA."""

from __future__ import annotations

import json
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

__all__ = ["WorkWatch"]


class WorkWatch:
    """The work done over a sweep's runs (e.g. agent steps), in its bar's postfix with the
    recent rate and an ETA at that rate: the bar of runs moves only when a run ends, and a
    rally run takes hours. ``work(run, directory) -> (done, total)`` is read for each unfinished
    run every ``every`` seconds, in a thread, and once more when it has finished (its final
    count). ``total`` may be a projection, or None where a run has nothing to project from
    yet (not started): such a run takes the mean total of the runs of its kind (its config
    but the seed) that have one, and is left out of the ETA, said so, where none has.

    The rate is the work of the last ``window`` seconds (since the start before then): a
    sweep paused for a benchmark would otherwise read slow for the rest of its hours."""

    def __init__(self, runs: Sequence[Any], out_dir: Path, work: Callable[[Any, Path], tuple],
                 results: dict[str, dict], bar: Any, unit: str, every: float = 30.0,
                 window: float = 1800.0) -> None:  # fmt: skip
        self.runs, self.out_dir, self.work, self.results = runs, out_dir, work, results
        self.bar, self.unit, self.every, self.window = bar, unit, every, window
        self.readings: dict[str, tuple[int, int | None]] = {}
        self.final: set[str] = set()  # finished runs read since they finished
        self.unknown = 0  # runs of the last count with no total of their own or their kind's
        self.kinds = {run.id: json.dumps({k: v for k, v in run.config.items() if k != "seed"},
                                         sort_keys=True, default=str) for run in runs}  # fmt: skip
        # (time, done) readings, oldest first; the rate's base is the last one from at least
        # ``window`` ago (the first reading while the sweep is younger)
        self.samples: deque[tuple[float, int]] = deque([(time.monotonic(), self.count()[0])])
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, name="work-watch", daemon=True)

    def _read(self, run: Any) -> tuple[int, int | None]:
        finished = run.id in self.results
        if run.id in self.final:
            return self.readings[run.id]
        try:
            d, t = self.work(run, self.out_dir / "runs" / run.id)
            d, t = max(0, int(d)), None if t is None else max(0, int(t))
        except Exception:  # a log being rewritten, an odd config: the bar never stops a sweep
            d, t = self.readings.get(run.id, (0, None))
        if finished:
            self.final.add(run.id)
            d = t = max(d, t or 0)  # a finished run has done all of its work
        self.readings[run.id] = (d, t)
        return d, t

    def count(self) -> tuple[int, int]:
        """``(done, total)`` over the runs, now (the total without the runs left unknown)."""
        readings = {run.id: self._read(run) for run in self.runs}
        by_kind: dict[str, list[int]] = {}
        kinds = self.kinds
        for run in self.runs:
            if (t := readings[run.id][1]) is not None:
                by_kind.setdefault(kinds[run.id], []).append(t)
        done = total = self.unknown = 0
        for run in self.runs:
            d, t = readings[run.id]
            if t is None and (same := by_kind.get(kinds[run.id])):
                t = round(sum(same) / len(same))
            if t is None:
                self.unknown += 1
                continue
            done, total = done + min(d, t), total + t
        return done, total

    def text(self) -> str:
        done, total = self.count()
        now = time.monotonic()
        while len(self.samples) > 1 and self.samples[1][0] <= now - self.window:
            self.samples.popleft()
        since, base = self.samples[0]
        self.samples.append((now, done))
        minutes = (now - since) / 60
        rate = (done - base) / minutes if minutes > 0 else 0.0
        line = f"{done:,}/{total:,} {self.unit}"
        if rate > 0:
            eta = (total - done) / rate
            span = f"{minutes * 60:.0f} s" if minutes < 2 else f"{minutes:.0f} min"
            line += (f", {rate:,.1f} {self.unit}/min over {span}, "
                     f"ETA {'≥ ' if self.unknown else ''}{int(eta // 60)}h{int(eta % 60):02d}m "
                     "at this rate")  # fmt: skip
        if self.unknown:
            line += f" (+{self.unknown} run{'s' if self.unknown > 1 else ''} not estimated yet)"
        return line

    def _poll(self) -> None:
        while not self._stop.wait(self.every):
            self.bar.set_postfix_str(self.text())

    def __enter__(self) -> WorkWatch:
        self.bar.set_postfix_str(self.text())
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.bar.set_postfix_str(self.text())  # the bar's last line: the sweep's final count
