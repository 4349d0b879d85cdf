"""Scenario files (TOML) for ``tbi run``: bridge, trains, speeds, solver, outputs, check.

A scenario is a sweep plan without a store: it is read by the one reader of sweep
configurations (:func:`tbi.sweep.config.load_sweep_config`), which knows the scenario keys
(``[trains] model``, ``[track] irregularity``, ``approach_m`` …) as well as the sweep ones.
The layout is documented in docs/formats.md ("Scenario files") with the bundled example
examples/ss25/scenario.toml. Errors name the file, the line and the field.
"""

from __future__ import annotations

import os

from .sweep.config import SweepConfig, load_sweep_config


def load_scenario(path: str | os.PathLike) -> SweepConfig:
    """Read and validate a scenario file (:func:`tbi.sweep.config.load_sweep_config`)."""
    return load_sweep_config(path)
