"""Measured train passages: data model and loaders (docs/measurements.md).

A :class:`Passage` is the sensor time series of one train crossing plus the metadata needed to
simulate it (sensors with kind, direction, position and units; the train, its nominal speed,
direction and the approximate time its first axle enters the bridge). Files:

* native: a TOML sidecar + CSV (any DAQ export) — :func:`read_passage`, :func:`write_passage`;
* UFF 58 time histories described by the same sidecar (``data = "P01.uff"``);
* HDF5 archives of many passages — :func:`read_hdf5`, :func:`write_hdf5`;
* :func:`load_passages` reads any of them, or a folder of them.

>>> from tbi.measure import load_passages
>>> passages = load_passages("examples/diagnosis/measured")      # doctest: +SKIP
"""

from .gaps import Gap, find_gaps, nan_runs
from .hdf5 import read_hdf5, write_hdf5
from .load import load_passages
from .passage import Passage, Sensor, TrainInfo
from .sidecar import read_passage, sidecar_text, write_passage
from .units import QUANTITIES, STANDARD_GRAVITY, si_unit, to_si_factor

__all__ = ["Gap", "Passage", "QUANTITIES", "STANDARD_GRAVITY", "Sensor", "TrainInfo", "find_gaps",
           "load_passages", "nan_runs", "read_hdf5", "read_passage", "si_unit", "sidecar_text",
           "to_si_factor", "write_hdf5", "write_passage"]
