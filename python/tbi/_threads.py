"""BLAS threads around small dense problems.

The dense linear algebra of tbi (the projected FE eigenproblems, Rayleigh–Ritz steps, the
updating loop) works on matrices of a few hundred rows, where a threaded BLAS spends more
time waking and synchronising its threads than computing: a 3 × 25 m FE solve took 0.45 s
with the default threads on 2 cores and 0.06 s on one. :func:`small_problem_threads` caps
the BLAS pools with threadpoolctl for the duration of such a call and restores them after;
``TBI_BLAS_THREADS`` sets the cap (default 1).
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from typing import Iterator

#: Environment variable with the number of BLAS threads for small problems.
ENV_VAR = "TBI_BLAS_THREADS"


def blas_thread_cap() -> int:
    """The cap on BLAS threads for small problems: ``TBI_BLAS_THREADS`` if set, else 1."""
    raw = os.environ.get(ENV_VAR, "1")
    try:
        cap = int(raw)
    except ValueError:
        raise ValueError(f"{ENV_VAR}={raw!r}: expected a positive integer") from None
    if cap < 1:
        raise ValueError(f"{ENV_VAR}={raw!r}: expected a positive integer")
    return cap


@contextmanager
def small_problem_threads() -> Iterator[None]:
    """Within the block the BLAS libraries loaded by numpy/scipy use at most
    :func:`blas_thread_cap` threads."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=blas_thread_cap(), user_api="blas"):
        yield
