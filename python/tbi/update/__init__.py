"""Model updating of a beam FE model from measured modal data (seed 000 §2, docs/updating.md).

Design variables are bounded factors on named :class:`tbi.fe.BeamModel` parameters
(:class:`Variable`); measured modes (:class:`MeasuredModes`, read with
:func:`read_measured_modes` or :func:`read_measured_uff`) are paired with model modes by MAC;
the objective of seed 000 Eq. 11 with the state-variable limits of Eqs. 8 and 10 is minimised
by scipy's bounded least squares (default) or the seed's penalty / conjugate-direction method.

Example
-------
>>> from tbi.update import Variable, read_measured_modes, update_model      # doctest: +SKIP
>>> result = update_model(model, read_measured_modes("oma.toml"),
...                       [Variable("span[0].EI"), Variable("span[*].density")])
>>> print(result.summary()); result.model.solve(max_frequency_hz="en1990")
"""

from .correlation import mac_matrix, pair_modes
from .effects import DIAGNOSED_EFFECTS, default_sensors, effect_targets, resolve_diagnosed_effect, resolve_effect
from .measured import MeasuredModes, Sensor
from .measured_file import read_measured_modes, read_measured_uff, write_measured_modes
from .model_file import ModelFile, load_model_file, write_model_file
from .problem import Evaluation, UpdateProblem
from .result import IterationRecord, UpdateResult
from .scipy_method import ScipyOptions
from .seed_method import SeedOptions
from .sensitivity import Sensitivity, eigenvalue_sensitivities
from .settings import UpdateSettings
from .update import update_model
from .variables import DesignSpace, Variable

__all__ = [
    "DIAGNOSED_EFFECTS", "DesignSpace", "Evaluation", "IterationRecord", "MeasuredModes", "ModelFile", "ScipyOptions", "SeedOptions",
    "Sensitivity", "Sensor", "UpdateProblem", "UpdateResult", "UpdateSettings", "Variable", "default_sensors",
    "effect_targets", "eigenvalue_sensitivities", "load_model_file", "mac_matrix", "pair_modes",
    "read_measured_modes", "read_measured_uff", "resolve_diagnosed_effect", "resolve_effect", "update_model", "write_measured_modes",
    "write_model_file",
]
