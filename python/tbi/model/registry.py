"""Effects by name: the lookup behind ``Model.with_effect("damping")`` and ``[[effect]]`` tables.

The built-in effects live with the diagnosis (:mod:`tbi.diagnose.catalogue`), which registers
them when it is imported (:func:`register_builtin`); users add their own with
:func:`register_effect`. So that a name resolves even when nothing has imported the diagnosis
yet, a lookup that misses imports the modules named in :data:`PROVIDERS` once — the same
plugin pattern as entry points, without the packaging metadata. The model layer itself never
imports the catalogue.
"""

from __future__ import annotations

import importlib

from .effect import Effect

#: Modules that register effects when imported, loaded on the first lookup that misses.
PROVIDERS: tuple[str, ...] = ("tbi.diagnose.catalogue",)

_BUILTIN: dict[str, Effect] = {}
_USER: dict[str, Effect] = {}
_loaded = False


def _load_providers() -> None:
    global _loaded
    if not _loaded:
        _loaded = True
        for name in PROVIDERS:
            importlib.import_module(name)


def register_builtin(effects: list[Effect]) -> None:
    """Register the built-in effects (called by the catalogue that defines them)."""
    for effect in effects:
        _BUILTIN[effect.name] = effect


def register_effect(effect: Effect) -> Effect:
    """Add (or replace, by name) a user effect; returns it."""
    if not isinstance(effect, Effect):
        raise TypeError(f"register_effect needs an Effect instance, got {type(effect).__name__}")
    if not effect.name:
        raise ValueError("an effect needs a name")
    _USER[effect.name] = effect
    return effect


def unregister_effect(name: str) -> None:
    """Remove a user effect (no error if there is none of that name)."""
    _USER.pop(name, None)


def user_effects() -> list[Effect]:
    """The registered user effects, in registration order."""
    return list(_USER.values())


def registered_effects() -> list[Effect]:
    """Every effect known by name: the built-in ones, then the user effects."""
    _load_providers()
    return list(_BUILTIN.values()) + user_effects()


def get_effect(name: str) -> Effect:
    """The effect called ``name`` (built-in or registered); ``KeyError`` naming the known ones."""
    for effect in registered_effects():
        if effect.name == name:
            return effect
    raise KeyError(f"no effect {name!r}; known: {', '.join(e.name for e in registered_effects())}")
