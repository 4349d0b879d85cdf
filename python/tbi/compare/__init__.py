"""Compare a model with measured passages and see where it fails (docs/diagnosis.md).

>>> from tbi.compare import Model, compare
>>> model = Model(structure=beam_model, damping=0.01)            # doctest: +SKIP
>>> cmp = compare(model, tbi.measure.load_passages("measured/"))  # doctest: +SKIP
>>> print(cmp.report())                                           # doctest: +SKIP
"""

from ..model.effect import AppliedEffect
from ..model.model import Model, ModelResponse
from ..model.structure import JointSpring, Structure
from .align import PassageFit
from .compare import Comparison, Dataset, compare, error_of, evaluate, prepare_dataset
from .metrics import ChannelMetrics
from .processing import Processing

__all__ = ["AppliedEffect", "ChannelMetrics", "Comparison", "Dataset", "JointSpring", "Model", "ModelResponse",
           "PassageFit", "Processing", "Structure", "compare", "error_of", "evaluate", "prepare_dataset"]
