"""Type stubs of the compiled core (tbi-core through PyO3). Use the `tbi` package API instead."""

from os import PathLike
from typing import Any, Callable, TypeAlias, final

import numpy as np
import numpy.typing as npt

# The compiled classes are final: PyO3 pyclasses without `subclass`.

__all__ = ["__version__", "read_mode_file", "ModalBridge", "OutputPoints", "PassageOutput", "VbiOutput",
           "RunRecord", "BatchSummary",
           "simulate_moving_loads", "sos_filtfilt", "sweep_moving_loads", "sweep_vbi",
           "quasi_static_peaks", "IrregularityProfile", "IRREGULARITY_SPECTRA", "VbiTrain",
           "simulate_vbi", "_panic_inside_guard",
           "STANDARD_HALF_GAUGE_M", "DEFAULT_DAMPING_RATIO", "INTEGRATION_METHODS", "CONTACT_KINEMATICS", "en1990_cutoff_hz"]

__version__: str

def read_mode_file(path: str | PathLike[str]) -> dict[str, Any]: ...

@final
class ModalBridge:
    def __new__(cls, frequencies_hz: npt.NDArray[np.float64], damping: npt.NDArray[np.float64],
                rails: list[tuple[str, npt.NDArray[np.float64], npt.NDArray[np.float64],
                                  npt.NDArray[np.float64] | None]]) -> ModalBridge: ...
    @staticmethod
    def from_mode_data(frequencies_hz: npt.NDArray[np.float64], damping: npt.NDArray[np.float64], *,
                       node_ids: list[int], coords: npt.NDArray[np.float64], uz: npt.NDArray[np.float64],
                       ry: npt.NDArray[np.float64] | None, rails: list[tuple[str, list[int]]],
                       source: str) -> ModalBridge:
        """The rail lines extracted by the core from the 'rail' sets (name, node ids in increasing
        x): node_ids (n,), coords (n, 3) [m], uz and ry (m, n) (slopes -ry; None: finite
        differences), damping ratios (m,) [-]; source names the data in messages."""
    @property
    def n_modes(self) -> int: ...
    @property
    def frequencies_hz(self) -> npt.NDArray[np.float64]: ...
    @property
    def damping(self) -> npt.NDArray[np.float64]: ...
    @property
    def rail_names(self) -> list[str]: ...
    def rail_extent(self, rail: str) -> tuple[float, float]: ...
    def with_damping(self, damping: npt.NDArray[np.float64]) -> ModalBridge: ...
    def with_frequencies(self, frequencies_hz: npt.NDArray[np.float64]) -> ModalBridge: ...
    def select_modes(self, modes: list[int]) -> ModalBridge: ...
    def rail_shapes(self, rail: str, x: npt.NDArray[np.float64]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...

@final
class OutputPoints:
    def __new__(cls, labels: list[str], shapes: npt.NDArray[np.float64]) -> OutputPoints: ...
    @property
    def labels(self) -> list[str]: ...
    @property
    def shapes(self) -> npt.NDArray[np.float64]: ...
    def select_modes(self, modes: list[int]) -> OutputPoints: ...

# gamma, beta (Newmark, here and below): gamma >= 1/2, beta > 0; beta < (gamma + 1/2)^2 / 4
# (e.g. Fox-Goodwin 1/12) only if dt <= 0.9 / (Omega_max sqrt(gamma/2 - beta)) for a bound
# Omega_max [rad/s] on the highest frequency (bridge modes; VBI: coupled bound), else ValueError.
@final
class PassageOutput:
    """The bridge response of one passage at the output points (moving loads or VBI)."""
    @property
    def dt(self) -> float:
        """Time step [s]."""
    @property
    def n_steps(self) -> int:
        """Number of recorded steps, t = 0, dt, ..."""
    @property
    def t_exit(self) -> float:
        """Time at which the last axle leaves the bridge [s]."""
    @property
    def labels(self) -> list[str]:
        """One label per output point."""
    @property
    def displacement(self) -> npt.NDArray[np.float64]:
        """(n_steps, n_points) vertical displacement [m]."""
    @property
    def velocity(self) -> npt.NDArray[np.float64]:
        """(n_steps, n_points) vertical velocity [m/s]."""
    @property
    def acceleration(self) -> npt.NDArray[np.float64]:
        """(n_steps, n_points) vertical acceleration [m/s²], unfiltered."""
    @property
    def q(self) -> npt.NDArray[np.float64] | None:
        """(n_steps, n_modes) modal coordinates, or None when not recorded."""
    @property
    def qd(self) -> npt.NDArray[np.float64] | None:
        """(n_steps, n_modes) modal velocities, or None when not recorded."""
    @property
    def qdd(self) -> npt.NDArray[np.float64] | None:
        """(n_steps, n_modes) modal accelerations, or None when not recorded."""
    @property
    def warnings(self) -> list[tuple[str, str]]:
        """Code-rule warnings as (code, message)."""

@final
class VbiOutput:
    """One VBI passage: the bridge response and the vehicle's."""
    @property
    def bridge(self) -> PassageOutput: ...
    @property
    def car_body_labels(self) -> list[str]: ...
    @property
    def car_body_acceleration(self) -> npt.NDArray[np.float64]:
        """(n_steps, n_car_bodies) vertical acceleration of each car body's reference point [m/s²]."""
    @property
    def wheelset_labels(self) -> list[str]: ...
    @property
    def wheel_forces(self) -> npt.NDArray[np.float64]:
        """(n_steps, n_wheelsets, 2) wheel–rail contact forces [N], [right, left]."""
    @property
    def static_wheel_loads(self) -> npt.NDArray[np.float64]:
        """(n_wheelsets, 2) static wheel loads on rigid, level rails [N], [right, left]."""
    @property
    def vehicle_displacement(self) -> npt.NDArray[np.float64] | None:
        """(n_steps, n_vehicle_dofs) vehicle DOF histories when record_vehicle, else None."""
    @property
    def vehicle_velocity(self) -> npt.NDArray[np.float64] | None: ...
    @property
    def vehicle_acceleration(self) -> npt.NDArray[np.float64] | None: ...
    @property
    def irregularity_seed(self) -> int | None:
        """Seed of a spectral irregularity profile, else None."""
    @property
    def kinematics(self) -> str:
        """The wheel–rail contact kinematics of the run (one of CONTACT_KINEMATICS)."""

def simulate_moving_loads(bridge: ModalBridge, outputs: OutputPoints, *, axle_positions: npt.NDArray[np.float64],
                          axle_loads: npt.NDArray[np.float64], train_name: str, left_rail: str, right_rail: str,
                          left_share: float, speed: float, dt: float, method: str, gamma: float, beta: float,
                          tail_s: float, record_modal: bool, x_start: float | None) -> PassageOutput: ...

# ---------------------------------------------------------------- VBI (crates/tbi-py/src/vbi.rs, irregularity.rs)

IRREGULARITY_SPECTRA: list[str]

@final
class IrregularityProfile:
    """Vertical irregularity of the right (r1, y = -b1) and left (r2, y = +b1) rail [m]."""
    @staticmethod
    def spectral(spectrum: str, x_start: float, x_end: float, seed: int, band_m: tuple[float, float] = ...,
                 harmonics: int | None = None, grid_spacing: float | None = None) -> IrregularityProfile:
        """band_m defaults to (3.0, 25.0) [m] (wavelengths)."""
    @staticmethod
    def measured(x: npt.NDArray[np.float64], z_left: npt.NDArray[np.float64],
                 z_right: npt.NDArray[np.float64]) -> IrregularityProfile: ...
    @staticmethod
    def zero() -> IrregularityProfile: ...
    def evaluate(self, x: npt.NDArray[np.float64]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(right, left), each (n, 3): eta [m], eta' [m/m], eta'' [1/m]."""
    @property
    def x_range(self) -> tuple[float, float]: ...
    @property
    def seed(self) -> int | None: ...
    @property
    def kind(self) -> str: ...
    @property
    def spectral_info(self) -> tuple[str, tuple[float, float], int] | None: ...

@final
class VbiTrain:
    """A multibody train (seed 002 Eq. 5)."""
    @staticmethod
    def catalogue_names() -> list[str]: ...
    @staticmethod
    def from_catalogue(key: str | int) -> VbiTrain: ...
    @staticmethod
    def from_toml(text: str, file: str = "<string>", name: str | None = None) -> VbiTrain: ...
    @staticmethod
    def from_matrices(name: str, *, mass_v: npt.NDArray[np.float64], damping_v: npt.NDArray[np.float64],
                      stiffness_v: npt.NDArray[np.float64], damping_vw: npt.NDArray[np.float64],
                      stiffness_vw: npt.NDArray[np.float64], mass_w: npt.NDArray[np.float64],
                      damping_w: npt.NDArray[np.float64], stiffness_w: npt.NDArray[np.float64],
                      gravity_v: npt.NDArray[np.float64], gravity_w: npt.NDArray[np.float64],
                      axle_distances_m: npt.NDArray[np.float64], labels: list[str],
                      car_bodies: list[int]) -> VbiTrain: ...
    @property
    def name(self) -> str: ...
    @property
    def axle_distances_m(self) -> npt.NDArray[np.float64]: ...
    @property
    def static_axle_loads_n(self) -> npt.NDArray[np.float64]: ...
    def static_wheel_loads(self, half_gauge: float = ...) -> npt.NDArray[np.float64]:
        """half_gauge defaults to 0.7175 [m]."""
    @property
    def n_vehicle_dofs(self) -> int: ...
    @property
    def n_wheelset_dofs(self) -> int: ...
    @property
    def n_wheelsets(self) -> int: ...
    @property
    def max_frequency_hz(self) -> float: ...
    @property
    def body_labels(self) -> list[str]: ...
    @property
    def car_body_labels(self) -> list[str]: ...
    @property
    def wheelset_labels(self) -> list[str]: ...
    @property
    def dof_labels(self) -> list[str]: ...
    def matrices(self) -> dict[str, npt.NDArray[np.float64]]: ...

def simulate_vbi(bridge: ModalBridge, outputs: OutputPoints, train: VbiTrain, *, left_rail: str, right_rail: str,
                 speed: float, dt: float, gamma: float, beta: float, tail_s: float, x_start: float | None,
                 half_gauge: float, record_modal: bool, record_vehicle: bool,
                 irregularity: IrregularityProfile | None = None, kinematics: str = "exact") -> VbiOutput:
    """One VBI passage: the bridge response (as simulate_moving_loads) and the vehicle's.
    kinematics: one of CONTACT_KINEMATICS ("exact": the wheels follow the deflected rail with
    its convective terms; "seed002": Φ̇ neglected)."""

# ---------------------------------------------------------------- sweeps (crates/tbi-py/src/sweep.rs)

#: (name, axle positions behind the first [m], axle loads [N], left rail, right rail, left share).
_TrainArgs: TypeAlias = tuple[str, npt.NDArray[np.float64], npt.NDArray[np.float64], str, str, float]

@final
class RunRecord:
    """The peaks of one finished run of a sweep batch."""
    @property
    def max_acceleration(self) -> npt.NDArray[np.float64]:
        """(n_points,) max |a| at each output point [m/s²] (after the low-pass, when one is set)."""
    @property
    def max_displacement(self) -> npt.NDArray[np.float64]:
        """(n_points,) max |w| at each output point [m]."""
    @property
    def n_steps(self) -> int: ...
    @property
    def t_exit(self) -> float:
        """Time the last axle leaves the track [s]."""
    @property
    def max_car_body_acceleration(self) -> npt.NDArray[np.float64] | None:
        """VBI: (n_car_bodies,) max |a| of each car body [m/s²]; None for moving loads."""
    @property
    def max_wheel_unloading(self) -> npt.NDArray[np.float64] | None:
        """VBI: (2 n_wheelsets,) max ΔP/P̄ of each wheel (own static load), [wheelset][right, left]."""
    @property
    def min_wheel_force(self) -> npt.NDArray[np.float64] | None:
        """VBI: (2 n_wheelsets,) smallest contact force of each wheel [N]."""
    @property
    def car_body_acceleration(self) -> npt.NDArray[np.float64] | None:
        """VBI with car_body_series=True: (n_steps, n_car_bodies) car-body accelerations [m/s²]."""

@final
class BatchSummary:
    """What a sweep batch did."""
    @property
    def completed(self) -> int:
        """Records delivered to on_record."""
    @property
    def warnings(self) -> list[tuple[str, str]]:
        """Code-rule warnings (code, message) of the moving-load kernel; empty for a VBI batch."""

def sweep_moving_loads(bridge: ModalBridge, outputs: OutputPoints, *, trains: list[_TrainArgs],
                       runs: list[tuple[int, float]], dt: float, method: str, gamma: float, beta: float,
                       tail_s: float, x_start: float | None, lowpass_sos: npt.NDArray[np.float64] | None,
                       n_threads: int | None, on_record: Callable[[int, RunRecord], object]) -> BatchSummary:
    """A parallel batch of moving-load runs (train index, speed [m/s]); calls
    on_record(index, record) in the calling thread for each finished run. lowpass_sos:
    (n_sections, 6) or None. Ctrl-C stops the batch (the runs finished meanwhile are still
    delivered) and raises KeyboardInterrupt."""

def sweep_vbi(bridge: ModalBridge, outputs: OutputPoints, *, trains: list[VbiTrain],
              profiles: list[IrregularityProfile], left_rail: str, right_rail: str,
              runs: list[tuple[int, float, int]], dt: float, gamma: float, beta: float, tail_s: float,
              x_start: float | None, half_gauge: float, lowpass_sos: npt.NDArray[np.float64] | None,
              n_threads: int | None, on_record: Callable[[int, RunRecord], object],
              car_body_series: bool = False, kinematics: str = "exact") -> BatchSummary:
    """A parallel batch of VBI runs (train index, speed [m/s], realisation = index into
    profiles); calls on_record(index, record) for each finished run, the record with its
    vehicle peaks (per wheel in the order of wheel_forces: wheelset, [right, left]) and the
    car-body series only with car_body_series=True; kinematics as simulate_vbi."""

def quasi_static_peaks(bridge: ModalBridge, outputs: OutputPoints, *, train: _TrainArgs, dx: float,
                       x_start: float | None) -> npt.NDArray[np.float64]:
    """(np,) peak quasi-static deflection [m] of a train stepped across by dx [m]."""

def sos_filtfilt(sos: npt.NDArray[np.float64], x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Zero-phase filtering of the columns of x (n_samples, n_channels) by second-order sections
    sos (n_sections, 6), as scipy.signal.sosfiltfilt(sos, x, axis=0)."""

def _panic_inside_guard(detached: bool) -> None:
    """Test hook: panics inside the binding's panic guard; raises tbi.errors.SimulationError."""

#: Half the distance between the contact points of standard-gauge rails, l_v/2 [m].
STANDARD_HALF_GAUGE_M: float
#: Modal damping ratio used when none is given [-] (the low end of EN 1991-2 Table 6.6).
DEFAULT_DAMPING_RATIO: float
#: The names of the modal integration methods the moving-load engine takes ("newmark", "exact").
INTEGRATION_METHODS: list[str]
#: The names of the wheel–rail contact kinematics of the VBI engine, default first.
CONTACT_KINEMATICS: list[str]

def en1990_cutoff_hz(frequencies_hz: list[float]) -> float:
    """max(30 Hz, 1.5 f1, f3) of the frequencies [Hz], in any order (EN 1990 A2.4.4.2.1)."""
