"""Layer 3, control: the servo task T = -lambda L^+ (s - s*) (paper eq. 16), as ViSP's vpServo.

* :mod:`.law`: the law's configuration (:class:`ControlLaw`, :class:`AdaptiveGain`), the
  interaction-matrix choice (current / desired / mean), saturation, :func:`control_law`;
* :mod:`.pinv`: the pseudo-inverse report (rank, cond);
* :mod:`.normal_equations`: the certified Cholesky solve and its SVD fallback;
* :mod:`.straight_line`: the small code generator behind the written-out solve.

May import: numpy, :mod:`paraservo_viz.core`, :mod:`paraservo_viz.errors`. Nothing above.
"""

from .law import (
    INTERACTION_MODES,
    MAX_GAIN,
    AdaptiveGain,
    ControlLaw,
    ControlOutput,
    InteractionMode,
    control_law,
    interaction_for_law,
    saturate,
)
from .normal_equations import NORMAL_EQUATIONS_MAX_COND, certified_cond_limit
from .pinv import PseudoInverse, condition_numbers, pseudo_inverse

__all__ = [
    "INTERACTION_MODES",
    "MAX_GAIN",
    "NORMAL_EQUATIONS_MAX_COND",
    "AdaptiveGain",
    "ControlLaw",
    "ControlOutput",
    "InteractionMode",
    "PseudoInverse",
    "certified_cond_limit",
    "condition_numbers",
    "control_law",
    "interaction_for_law",
    "pseudo_inverse",
    "saturate",
]
