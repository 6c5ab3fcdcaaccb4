"""A small progress bar on stderr: simulated time, steps per second, ETA.

On a terminal it redraws one line; into a file or pipe it writes a plain line every 10 s.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


def _clock(seconds: float) -> str:
    if not seconds < 1e7:
        return "--:--"
    s = int(seconds + 0.5)
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


class Progress:
    """Redraws one line at most every ``interval`` seconds; silent when disabled."""

    def __init__(
        self,
        t_start: float,
        t_end: float,
        steps_start: int,
        enabled: bool = True,
        stream: TextIO | None = None,
        interval: float | None = None,
        width: int = 24,
    ) -> None:
        self.t_start, self.t_end, self.steps_start = t_start, t_end, steps_start
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty and isatty())
        self.interval = interval if interval is not None else (0.5 if self.tty else 10.0)
        self.width = width
        self.wall_start = time.perf_counter()
        self._last = -1e30
        self._drawn = False

    def update(self, t: float, n_steps: int, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self._last < self.interval:
            return
        self._last = now
        elapsed = max(now - self.wall_start, 1e-9)
        span = max(self.t_end - self.t_start, 1e-300)
        frac = min(max((t - self.t_start) / span, 0.0), 1.0)
        filled = round(frac * self.width)
        rate = (n_steps - self.steps_start) / elapsed
        sim_rate = (t - self.t_start) / elapsed
        eta = (self.t_end - t) / sim_rate if sim_rate > 0 else float("inf")
        line = (
            f"[{'#' * filled}{'.' * (self.width - filled)}] t = {t:.3f}/{self.t_end:.3f} s"
            f"  {n_steps} steps  {rate:,.0f} steps/s  ETA {_clock(max(eta, 0.0))}"
        )
        if self.tty:
            self.stream.write("\r" + line + "  ")
            self._drawn = True
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False
