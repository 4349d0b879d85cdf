"""Learn which physical effect the model misses, add it, watch the error fall (docs/diagnosis.md).

>>> from tbi.diagnose import diagnose
>>> result = diagnose(model, passages, apply=True)       # doctest: +SKIP
>>> print(result.ledger.table())                          # doctest: +SKIP

Effects are plugins (:class:`Effect`); :func:`register_effect` adds your own to the catalogue.
"""

from ..compare.evidence import Evidence, gather
from ..model.effect import Effect, EffectContext, Parameter, Screening
from .catalogue import catalogue, default_catalogue, get_effect, register_effect, unregister_effect
from .diagnose import Candidate, Diagnosis, Round, diagnose, diagnose_round, split_passages
from .fit import FitResult, fit_effects
from .ledger import Ledger, Revision

__all__ = ["Candidate", "Diagnosis", "Effect", "EffectContext", "Evidence", "FitResult", "Ledger", "Parameter",
           "Revision", "Round", "Screening", "catalogue", "default_catalogue", "diagnose", "diagnose_round",
           "fit_effects", "gather", "get_effect", "register_effect", "split_passages", "unregister_effect"]
