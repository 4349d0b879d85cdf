"""Progress of long runs: a bar on a terminal or in a notebook, dated lines in a log.

On a terminal, or in a Jupyter kernel, the bar is ``tqdm.auto`` (a widget in a notebook) when
tqdm is installed. Anywhere else (stderr piped to a file, CI logs) a line with the count, the
elapsed time and the ETA is written every ``interval_s`` seconds or every ``step`` of the total,
whichever comes first, and once at the end.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO


def _interactive(stream: TextIO) -> bool:
    return "ipykernel" in sys.modules or (hasattr(stream, "isatty") and stream.isatty())


def _duration(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    """Counts finished items of ``total``; ``update()`` after each, ``close()`` at the end."""

    def __init__(self, total: int, *, done: int = 0, desc: str = "", unit: str = "run", enabled: bool = True,
                 stream: TextIO | None = None, interval_s: float = 10.0, step: float = 0.1) -> None:
        self.total = int(total)
        self.done = int(done)
        self.desc = desc
        self.unit = unit
        self.enabled = enabled and self.total > 0
        self.stream = stream if stream is not None else sys.stderr
        self.interval_s = interval_s
        self.step = step
        self._bar: Any = None
        self._t0 = time.monotonic()
        self._start_done = self.done
        self._last_time = self._t0
        self._last_fraction = self.done / self.total if self.total else 0.0
        self._closed = False
        if self.enabled and _interactive(self.stream):
            try:
                from tqdm.auto import tqdm
            except ImportError:
                pass
            else:
                self._bar = tqdm(total=self.total, initial=self.done, unit=unit, desc=desc or None,
                                 dynamic_ncols=True, smoothing=0.1, file=self.stream)

    def update(self, n: int = 1, note: str = "") -> None:
        self.done += n
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.update(n)
            return
        now = time.monotonic()
        fraction = self.done / self.total
        if now - self._last_time >= self.interval_s or fraction - self._last_fraction >= self.step - 1e-12 \
                or self.done >= self.total:
            self._line(now, note)
            self._last_time, self._last_fraction = now, fraction

    def _line(self, now: float, note: str) -> None:
        elapsed = now - self._t0
        new = self.done - self._start_done
        rest = self.total - self.done
        eta = f", ETA {_duration(elapsed / new * rest)}" if new > 0 and rest > 0 else ""
        head = f"{self.desc}: " if self.desc else ""
        tail = f" ({note})" if note else ""
        self.stream.write(f"{head}{self.done}/{self.total} {self.unit}s ({100 * self.done / self.total:.0f} %), "
                          f"{_duration(elapsed)} elapsed{eta}{tail}\n")
        self.stream.flush()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self._bar is not None:
            self._bar.close()
