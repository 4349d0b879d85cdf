"""Line numbers of the keys of a TOML text: now :class:`tbi._files.toml.KeyLines`.

Kept under its old name for the scenario and sweep-configuration readers until they read
through :class:`tbi._files.toml.TomlFile`.
"""

from .._files.toml import KeyLines as TomlKeyLines

__all__ = ["TomlKeyLines"]
