"""Sweeps: every train at every speed (× irregularity realisations × bridges), the peaks at
the deck, envelopes against the upper speed limit V_lim, and the EN 1990 A2 checks.

- :func:`sweep_speeds` — one bridge, in memory: a :class:`SpeedSweep`; moving-load or
  multibody trains (the model follows the trains).
- :func:`run_sweep` — a sweep configuration (TOML, see docs/sweeps.md): records stored one per
  run as they finish (resumable after a kill), on this machine (Rust, rayon) or on a Dask
  cluster, then the results table, verdicts, plots and a report; a folder of bridges gives one
  verdict table per bridge. The ``tbi sweep`` command; ``model = "vbi"`` runs multibody trains
  (:class:`VbiJob`) over irregularity realisations. ``store=False`` keeps the records in
  memory: ``tbi run`` is that, on a scenario (the same schema, read by the same reader).
"""

from .config import load_sweep_config
from .engine import SolverOptions, TlmJob, TrainSpec
from .result import SpeedSweep
from .runner import run_sweep
from .speeds import sweep_speeds
from .vbi_job import VbiJob, VbiTrainSpec

__all__ = ["SolverOptions", "SpeedSweep", "TlmJob", "TrainSpec", "VbiJob", "VbiTrainSpec", "load_sweep_config",
           "run_sweep", "sweep_speeds"]
