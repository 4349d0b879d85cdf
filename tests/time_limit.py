"""A wall-clock limit for a block of test code (Python-level hangs only: a hang inside C code
cannot be interrupted in-process; tests that need that run the work in a child process)."""

from __future__ import annotations

import signal
from contextlib import contextmanager
from typing import Iterator


@contextmanager
def time_limit(seconds: int, what: str = "still running") -> Iterator[None]:
    """Raises TimeoutError("<what> after <seconds> s") in the block once ``seconds`` have passed."""

    def expired(signum, frame):
        raise TimeoutError(f"{what} after {seconds} s")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
