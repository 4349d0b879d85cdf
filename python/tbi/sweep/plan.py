"""The runs of a sweep: bridges × trains × speeds × realisations, each with a stable id, and the
config hash that ties a results folder to one sweep."""

from __future__ import annotations

import gc
import hashlib
import re
from dataclasses import dataclass
from functools import lru_cache
from typing import Sequence

from .engine import TlmJob, TrainSpec, feed
from .vbi_job import VbiJob, VbiTrainSpec


@dataclass(frozen=True)
class RunKey:
    """One run: which bridge, train, speed and irregularity realisation."""

    bridge: str
    train_index: int
    train: str
    speed_kmh: float
    realisation: int = 0

    @property
    def run_id(self) -> str:
        """A file-safe id derived from the run's parameters only (never from when or where it
        ran): readable names, and a hash of the exact values so distinct runs never collide.
        Computed once per key (a resume of 10⁶ runs looks each up several times; kept in the
        instance dict by hand: functools.cached_property takes a lock at every first access)."""
        run_id = self.__dict__.get("_run_id")
        if run_id is None:
            run_id = self.__dict__["_run_id"] = self._make_run_id()
        return run_id

    def _make_run_id(self) -> str:
        exact_prefix, slugs = _names(self.bridge, self.train)
        speed_hex, speed_text = _speed(float(self.speed_kmh).hex())
        # = repr((bridge, train, speed hex, realisation)), its parts cached.
        exact = f"{exact_prefix}{speed_hex}, {self.realisation!r})"
        tag = hashlib.sha256(exact.encode()).hexdigest()[:10]
        return f"{slugs}{speed_text}kmh.r{self.realisation}.{tag}"


@lru_cache(maxsize=4096)
def _names(bridge: str, train: str) -> tuple[str, str]:
    """The (bridge, train) parts of a run id: of the hashed text and of the readable name."""
    return f"({bridge!r}, {train!r}, ", f"{_slug(bridge)}.{_slug(train)}."


@lru_cache(maxsize=4096)
def _speed(speed_hex: str) -> tuple[str, str]:
    """The speed parts of a run id (keyed by the exact value's hex, so -0.0 is not 0.0)."""
    return repr(speed_hex), f"{float.fromhex(speed_hex):09.4f}"


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "-", text).strip("-")[:40] or "x"


@dataclass
class SweepPlan:
    """The jobs (one per bridge) and every run, in table order."""

    jobs: dict[str, TlmJob | VbiJob]
    speeds_kmh: list[float]
    realisations: int
    model: str

    def runs(self) -> list[RunKey]:
        out = []
        # 10⁶ keys would start the cyclic collector ~10³ times over objects without cycles.
        collecting = gc.isenabled()
        gc.disable()
        try:
            for name, job in self.jobs.items():
                trains: Sequence[TrainSpec | VbiTrainSpec] = job.trains
                for i, t in enumerate(trains):
                    for v in self.speeds_kmh:
                        for r in range(self.realisations):
                            out.append(RunKey(name, i, t.name, float(v), r))
        finally:
            if collecting:
                gc.enable()
        return out

    def parts(self) -> dict[str, str]:
        """Digest of each input that determines the records (for the resume check's message)."""
        def digest(obj) -> str:
            h = hashlib.sha256()
            feed(h, obj)
            return h.hexdigest()

        parts = {f"bridge {name}": job.digest() for name, job in self.jobs.items()}
        parts["speeds"] = digest([float(v) for v in self.speeds_kmh])
        parts["model"] = digest([self.model, self.realisations])
        return parts

    def config_hash(self) -> str:
        h = hashlib.sha256()
        feed(h, self.parts())
        return h.hexdigest()
