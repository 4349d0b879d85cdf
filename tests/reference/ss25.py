"""The bundled 25 m simply supported span (examples/ss25/make_modes.py) as a tbi.fe model."""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

from tbi.fe import BeamModel, Span

_MAKE_MODES = Path(__file__).resolve().parents[2] / "examples" / "ss25" / "make_modes.py"


def _bundled_model() -> BeamModel:
    spec = importlib.util.spec_from_file_location("ss25_make_modes", _MAKE_MODES)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.model


BUNDLED: BeamModel = _bundled_model()
SPAN: Span = BUNDLED.spans[0]


def ss25_model(**span_changes) -> BeamModel:
    """The bundled span's BeamModel, with span fields changed (e.g. ``EI=...``)."""
    if not span_changes:
        return BUNDLED
    return dataclasses.replace(BUNDLED, spans=(dataclasses.replace(SPAN, **span_changes),))
