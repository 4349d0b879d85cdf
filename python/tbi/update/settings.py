"""Settings of a model update: state-variable limits, objective weights, pairing, penalty.

Defaults follow seed 000: frequency-error limit e_f = 3.5 % (Table 4), MAC limit e_mac =
0.90 (Table 4 uses 0.95 for the lowest and 0.85 for higher modes; per-mode values go in the
measured-modes file), unit weights α = β = 1 in Eq. 11, and pairing accepted from MAC ≥ 0.7
("the two sets of mode shapes can match to a certain extent", §2.2.2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InputError


@dataclass(frozen=True)
class UpdateSettings:
    """Limits and weights of the updating problem (seed 000 Eqs. 8, 10, 11, 13).

    Attributes
    ----------
    e_f : upper limit of |f − f′|/f′ per mode, Eq. 8 [-] (default 0.035).
    e_mac : lower limit of MAC per mode, Eq. 10 [-] (default 0.90).
    alpha, beta : weights α_i, β_i of the frequency and MAC terms of Eq. 11 [-].
    gamma : weight of the modal-mass term (an extension of Eq. 11, used only for modes with a
        given ``modal_mass``, i.e. scaled shapes) [-].
    min_pairing_mac : a measured mode whose best MAC with the starting model is below this
        is left out of the update (reported as unpaired) [-].
    n_model_modes : model modes computed for pairing; default ``2·n_measured + 4``.
    penalty_q : weight q of the state-variable penalties, Eq. 13: the fixed q of the scipy
        method and the first q₀ of the seed method [-].
    """

    e_f: float = 0.035
    e_mac: float = 0.90
    alpha: float = 1.0
    beta: float = 1.0
    gamma: float = 1.0
    min_pairing_mac: float = 0.7
    n_model_modes: int | None = None
    penalty_q: float = 10.0

    def __post_init__(self) -> None:
        checks = {
            "e_f": (lambda v: v > 0, "> 0"),
            "e_mac": (lambda v: 0 < v <= 1, "in (0, 1]"),
            "alpha": (lambda v: v >= 0, ">= 0"),
            "beta": (lambda v: v >= 0, ">= 0"),
            "gamma": (lambda v: v >= 0, ">= 0"),
            "min_pairing_mac": (lambda v: 0 <= v < 1, "in [0, 1)"),
            "penalty_q": (lambda v: v > 0, "> 0"),
        }
        for name, (ok, what) in checks.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not ok(v):
                raise InputError(f"must be {what}, got {v!r}", field=f"update.{name}")
        n = self.n_model_modes
        if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
            raise InputError(f"must be an integer >= 1, got {n!r}", field="update.n_model_modes")
