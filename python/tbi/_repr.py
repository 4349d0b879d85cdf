"""Short reprs for result objects that hold large arrays, and their HTML form for notebooks.

A result class lists what matters as ``(name, text)`` items (:meth:`_summary_items`); its
``__repr__`` is ``Name(item, item, ...)`` cut to :data:`MAX_REPR` characters and its
``_repr_html_`` a two-column table. :func:`field_items` gives such items for any dataclass,
arrays shown by shape and range instead of their values.
"""

from __future__ import annotations

import dataclasses
import html
from typing import Any, Iterable

import numpy as np

#: Longest repr [characters]; longer ones end in "…".
MAX_REPR = 300


def describe(value: Any) -> str:
    """A few characters for ``value``: arrays by shape and range, long lists by length."""
    if isinstance(value, np.ndarray):
        shape = "×".join(str(n) for n in value.shape) or "scalar"
        if value.size and np.issubdtype(value.dtype, np.number):
            finite = value[np.isfinite(value)] if np.issubdtype(value.dtype, np.floating) else value
            if finite.size:
                return f"array({shape}, {float(finite.min()):.3g}…{float(finite.max()):.3g})"
        return f"array({shape})"
    if isinstance(value, (list, tuple)) and len(value) > 4:
        return f"[{', '.join(describe(v) for v in value[:2])}, … ({len(value)} items)]"
    if isinstance(value, dict):
        more = f", … ({len(value)} keys)" if len(value) > 3 else ""
        return "{" + ", ".join(f"{k}: {describe(v)}" for k, v in list(value.items())[:3]) + more + "}"
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return type(value).__name__ + "(…)"
    if isinstance(value, float):
        return f"{value:.4g}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "…"


def field_items(obj: Any) -> list[tuple[str, str]]:
    """``(field, description)`` of every dataclass field of ``obj`` that is not None."""
    return [(f.name, describe(getattr(obj, f.name))) for f in dataclasses.fields(obj)
            if getattr(obj, f.name) is not None]


def short_repr(name: str, items: Iterable[tuple[str, str]]) -> str:
    text = f"{name}(" + ", ".join(f"{k}={v}" if k else v for k, v in items) + ")"
    return text if len(text) <= MAX_REPR else text[:MAX_REPR - 2] + "…)"


def html_table(name: str, items: Iterable[tuple[str, str]]) -> str:
    rows = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>"
                   f"{html.escape(v)}</td></tr>" for k, v in items)
    return f"<table><caption style='text-align:left'><b>{html.escape(name)}</b></caption>{rows}</table>"


class ShortRepr:
    """Mixin: a short ``__repr__`` and an HTML ``_repr_html_`` from :meth:`_summary_items`
    (default: every dataclass field, arrays summarised)."""

    def _summary_items(self) -> list[tuple[str, str]]:
        return field_items(self)

    def __repr__(self) -> str:
        return short_repr(type(self).__name__, self._summary_items())

    def _repr_html_(self) -> str:
        return html_table(type(self).__name__, self._summary_items())
