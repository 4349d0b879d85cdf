"""The model under test: a bridge model, the trains, the solver settings and applied effects.

:class:`Model` wraps a beam FE model (:class:`Structure`) or a set of modes and simulates
measured passages (:class:`ModelResponse`); an :class:`Effect` is a bounded change of it
(hooks in :data:`HOOKS`), found by name in :mod:`tbi.model.registry`; :mod:`tbi.model.file`
reads and writes model files (docs/diagnosis.md). :mod:`tbi.compare` judges a model against
measurements and :mod:`tbi.diagnose` searches the effects; both build on this package.

>>> from tbi.model import Model, read_model
>>> model = read_model("model.toml").with_effect("damping", zeta=0.02)   # doctest: +SKIP
"""

from .damping import DampingRule
from .effect import HOOKS, AppliedEffect, Effect, EffectContext, Parameter, Screening
from .file import model_text, read_model, write_model
from .model import Model, ModelResponse
from .registry import get_effect, register_effect, unregister_effect
from .structure import JointSpring, SpringFamily, Structure

__all__ = ["HOOKS", "AppliedEffect", "DampingRule", "Effect", "EffectContext", "JointSpring", "Model", "ModelResponse", "Parameter",
           "Screening", "SpringFamily", "Structure", "get_effect", "model_text", "read_model", "register_effect",
           "unregister_effect", "write_model"]
