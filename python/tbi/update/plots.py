"""Plots of a model update (matplotlib figures made without pyplot): objective history; before/after per mode (seed 000 Figs. 6–8)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import numpy as np

from .._plotting import pyplot_free as _pyplot
from .result import UpdateResult


def _checked_path(path: str | os.PathLike, overwrite: bool) -> Path:
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path}: exists; pass overwrite=True to replace it")
    return path


def objective_history(results: UpdateResult | Sequence[UpdateResult], path: str | os.PathLike, *,
                      title: str = "", overwrite: bool = False) -> Path:
    """Objective g (seed 000 Eq. 11) against iteration, one line per result (seed 000 Fig. 6).

    The left panel counts iterations, the right one FE eigen-solves (the cost); log scale.
    """
    results = [results] if isinstance(results, UpdateResult) else list(results)
    path = _checked_path(path, overwrite)
    plt = _pyplot()
    fig, (ax_it, ax_cost) = plt.subplots(1, 2, figsize=(10, 4.2), dpi=120, sharey=True)
    for r, marker in zip(results, "os^dv"):
        it = [h.iteration for h in r.history]
        g = np.maximum([h.g for h in r.history], np.finfo(float).tiny)
        solves = [h.n_solves for h in r.history]
        label = f"{r.method}: {r.iterations} it., {r.n_solves} solves, g = {r.after.g:.3g}"
        ax_it.semilogy(it, g, marker=marker, ms=3.5, lw=1.2, label=label)
        ax_cost.semilogy(solves, g, marker=marker, ms=3.5, lw=1.2, label=r.method)
    ax_it.set_xlabel("iteration")
    ax_cost.set_xlabel("FE eigen-solves")
    ax_it.set_ylabel("objective g (Eq. 11)")
    for ax in (ax_it, ax_cost):
        ax.grid(True, which="both", alpha=0.3)
    ax_it.legend(fontsize=8)
    fig.suptitle(title or "model updating: objective history")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def before_after(result: UpdateResult, path: str | os.PathLike, *, title: str = "",
                 overwrite: bool = False) -> Path:
    """Frequency error and MAC per measured mode before and after updating (seed 000 Figs. 7–8),
    with the state-variable limits e_f and e_mac."""
    path = _checked_path(path, overwrite)
    plt = _pyplot()
    n = len(result.labels)
    pos = np.arange(n)
    w = 0.38
    fig, (ax_f, ax_m) = plt.subplots(1, 2, figsize=(11, 4.6), dpi=120)
    ax_f.bar(pos - w / 2, 100 * np.abs(result.before.freq_error), w, label="before", color="tab:gray")
    ax_f.bar(pos + w / 2, 100 * np.abs(result.after.freq_error), w, label="after", color="tab:blue")
    ax_f.step(np.r_[pos - 0.5, pos[-1] + 0.5], 100 * np.r_[result.e_f, result.e_f[-1]], where="post",
              color="crimson", ls="--", lw=1.2, label="limit e_f")
    ax_f.set_ylabel("|f − f′| / f′  [%]")
    ax_f.set_title("frequency difference (Eq. 8)")
    ax_m.bar(pos - w / 2, result.before.mac, w, label="before", color="tab:gray")
    ax_m.bar(pos + w / 2, result.after.mac, w, label="after", color="tab:blue")
    ax_m.step(np.r_[pos - 0.5, pos[-1] + 0.5], np.r_[result.e_mac, result.e_mac[-1]], where="post",
              color="crimson", ls="--", lw=1.2, label="limit e_mac")
    low = min(float(np.min(result.before.mac)), float(np.min(result.e_mac)))
    ax_m.set_ylim(max(0.0, low - 0.05), 1.005)
    ax_m.set_ylabel("MAC")
    ax_m.set_title("modal assurance criterion (Eqs. 9–10)")
    for ax in (ax_f, ax_m):
        ax.set_xticks(pos, [f"{lab}" for lab in result.labels])
        ax.set_xlabel("measured mode")
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=8, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.17))
    fig.suptitle(title or f"model updating ({result.method}): g {result.before.g:.3g} → {result.after.g:.3g}")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
