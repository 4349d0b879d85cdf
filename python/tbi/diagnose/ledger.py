"""The ledger of model revisions: what was added, with which parameters, and the error after it."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ..compare.plots import ledger_plot


@dataclass
class Revision:
    """One model revision.

    Attributes
    ----------
    number : 0 for the user's model, then 1, 2, ...
    change : what was added, in words ("base model" for revision 0).
    effects : effect name -> parameter -> value, of every effect in the model after this revision.
    sigma : the same, 1-σ uncertainty of the last joint fit.
    error : pooled error / noise floor over all passages (1.0 = the noise floor).
    nrmse : pooled normalised rms error.
    error_by_sensor, error_by_window : pooled error / noise per group.
    """

    number: int
    change: str
    effects: dict
    sigma: dict
    error: float
    nrmse: float
    error_by_sensor: dict = field(default_factory=dict)
    error_by_window: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class Ledger:
    """Revisions in order; :meth:`plot` draws error against revision."""

    revisions: list[Revision] = field(default_factory=list)
    noise_floor: dict = field(default_factory=dict)

    def add(self, change: str, model, comparison, sigma: dict | None = None) -> Revision:
        rev = Revision(number=len(self.revisions), change=change,
                       effects={a.name: dict(a.params) for a in model.effects}, sigma=dict(sigma or {}),
                       error=comparison.error, nrmse=comparison.nrmse,
                       error_by_sensor=comparison.error_by("sensor"), error_by_window=comparison.error_by("window"))
        self.revisions.append(rev)
        return rev

    @property
    def errors(self) -> list[float]:
        return [r.error for r in self.revisions]

    def to_dict(self) -> dict:
        return {"noise_floor": self.noise_floor, "revisions": [r.to_dict() for r in self.revisions]}

    def write(self, path: str | Path, *, overwrite: bool = False) -> Path:
        path = Path(path)
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path}: exists; pass overwrite=True to replace it")
        path.write_text(json.dumps(self.to_dict(), indent=1))
        return path

    def table(self) -> str:
        lines = ["rev  error/noise   NRMSE    change"]
        for r in self.revisions:
            lines.append(f"{r.number:3d}  {r.error:11.3f}  {100 * r.nrmse:6.2f} %  {r.change}")
        return "\n".join(lines)

    def plot(self, path: str | Path, *, overwrite: bool = False, title: str = "") -> Path:
        """Error / noise floor against revision (log scale), the noise floor at 1."""
        return ledger_plot(self, path, overwrite=overwrite, title=title)
