"""Candidate: the track is not where the model puts it, so torsion modes are excited ("missing modes")."""

from __future__ import annotations

import dataclasses

import numpy as np

from ...io.modedata import ModeData
from ...model.effect import Effect, Parameter, Screening


def _rail_sets(modes: ModeData, track: str | None) -> tuple[str, str]:
    names = [n for n, s in modes.sets.items() if s.kind == "rail"]
    if track is not None and f"track{track}_rail_left" in names:
        return f"track{track}_rail_left", f"track{track}_rail_right"
    if "rail_left" in names and "rail_right" in names:
        return "rail_left", "rail_right"
    if len(names) == 2:
        return names[0], names[1]
    raise ValueError(f"cannot tell which rails carry the train (rail sets {names})")


class EccentricTrack(Effect):
    """The track axis shifted transversely by Δe: the trains twist the deck.

    A design model often puts the track on the deck axis, where the torsion modes are not
    excited; a real track sits off it (two-track decks, curved alignment, asymmetric ballast), and
    the torsion modes appear — at the deck edges in antiphase. Mode level: each rail line moves
    rigidly with its section, uz' = uz + Δe·rx (the rails' own rotation rx), y' = y + Δe; no re-solve.
    The rail slope gets the twist term, ry' = θy − y'·dθx/dx (tbi.fe rails carry θy only, which
    is harmless on the axis but makes a twisted rail line flat at every node, a ripple the
    loads feel). Needs rx on the rail nodes (every tbi.fe model; mode files if they carry
    rotations). The static correction of the omitted modes moves with the rails.

    Smallest finding: |Δe| ≥ 5 cm. The lateral position of a ballasted track wanders by about that
    (alignment tolerances of a few cm, the rails' own play), so a smaller offset describes the
    track's tolerance, not a modelling error of its position.
    """

    name = "eccentric_track"
    title = "missing torsion modes (eccentric track)"
    description = "transverse offset Δe of the track axis from where the model has it"
    signature = ("residual at the torsion frequencies, in antiphase at opposite deck edges and absent on the "
                 "centre line; spectral peaks the model has modes for but does not excite")

    def parameters(self, model=None, sensor_ids=()):
        return (Parameter("offset_m", "m", -3.0, 3.0, null=0.0, initial=0.3, min_change=0.05,
                          description="transverse shift of the track axis (+y left, looking towards +x)"),)

    def available(self, model):
        modes = model.base_modes if not model.is_fe else None
        if modes is not None and "rx" not in modes.shapes:
            return "the mode data have no rotations rx on the rail nodes (torsion cannot be excited)"
        return None

    def modify_modes(self, modes, params, ctx):
        de = params["offset_m"]
        if de == 0:
            return modes
        left, right = _rail_sets(modes, ctx.passage.train.track)
        pos = {int(n): i for i, n in enumerate(modes.node_ids)}
        shapes = {k: v.copy() for k, v in modes.shapes.items()}
        coords = modes.coords.copy()
        for name in dict.fromkeys((left, right)):
            cols = np.array([pos[int(n)] for n in modes.sets[name].node_ids])
            shapes["uz"][:, cols] += de * shapes["rx"][:, cols]
            coords[cols, 1] += de
            if "ry" in shapes:
                # The rail's slope includes the twist: d(uz)/dx = dw/dx + y·dθx/dx, so ry = θy − y·dθx/dx.
                # Without that term the Hermite rail line is flat at every node, and a load running
                # over it sees the element length as a ripple (element-passing harmonics that alias
                # into the band at the usual time steps).
                x = coords[cols, 0]
                dtheta = np.gradient(shapes["rx"][:, cols], x, axis=1)
                shapes["ry"][:, cols] -= (modes.coords[cols, 1] + de) * dtheta
        return dataclasses.replace(modes, shapes=shapes, coords=coords,
                                   source=f"{modes.source} (track shifted by {de:+.3g} m, rail slopes twist-corrected)")

    def modify_static(self, residual_modes, params, ctx):
        return self.modify_modes(residual_modes, params, ctx)

    def describe(self, params):
        return f"track axis shifted by {params['offset_m']:+.3g} m (torsion excited)"

    def screen(self, ev):
        words = []
        score = 0.0
        if ev.edge_antisymmetry is not None:
            a = ev.edge_antisymmetry
            words.append(f"residual at opposite deck edges {100 * a:.0f} % antisymmetric")
            score = max(score, float(np.clip((a - 0.5) / 0.4, 0, 1)))
        tors = [p for p in ev.residual_peaks if p["explained"] and "torsion" in p.get("nearest_mode", "")]
        if tors:
            words.append("residual peaks at torsion modes " + ", ".join(f"{p['frequency_hz']:.3g} Hz" for p in tors[:3]))
            score = max(score, 0.6)
        return Screening(score, "; ".join(words) or "no antisymmetric residual, no residual at torsion modes")
