"""tbi — train–bridge interaction engine for railway bridges.

The main entry points::

    bridge = tbi.Bridge.from_file("bridge.modes")      # or tbi.fe.BeamModel(...).solve()
    train = tbi.trains.hslm_a(1)
    result = tbi.simulate(bridge, train, speed_kmh=300, outputs="midspan")
    result.max_abs_acceleration()                       # m/s²

Units are SI throughout (m, kg, s, N, rad); speeds are given in km/h or m/s in fields whose
names say so.
"""

from . import errors
from ._core import __version__
from .bridge import Bridge, Track
from .io.modedata import ModeData, NodeSet
from .quasi_static import quasi_static_peaks
from .result import PassageResult
from .errors import TbiWarning
from .simulate import simulate

__all__ = ["Bridge", "ModeData", "NodeSet", "PassageResult", "TbiWarning", "Track", "errors",
           "quasi_static_peaks", "simulate", "__version__"]


def __getattr__(name):
    # Subpackages with heavier imports load on first use: tbi.trains, tbi.fe, tbi.io, ...
    import importlib

    if name in {"trains", "fe", "io", "codes", "signal", "plot", "sweep", "cli", "track", "vbi", "indices", "scenario",
                "measure", "compare", "diagnose", "update", "synth"}:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'tbi' has no attribute {name!r}")
