"""Layer 4, one run: the simulated free-flying camera (ViSP's vpSimulatorCamera) or arm carrying it,
with its fast path, what it records and the rules that stop it.

* :mod:`.simulator`, :mod:`.fast_path`: the servo loop of one run;
* :mod:`.trajectory`, :mod:`.recording`: what it records (bounded, columnar);
* :mod:`.monitor`: divergence, settling, the gain's warnings.

May import: numpy, :mod:`paraservo_viz.core`, :mod:`~paraservo_viz.sensors`,
:mod:`~paraservo_viz.control`, :mod:`~paraservo_viz.robot`, :mod:`~paraservo_viz.scenario`,
:mod:`paraservo_viz.errors`. No OpenCV, viser or trimesh.
"""

from .simulator import Simulator, simulate
from .trajectory import Step, Trajectory

__all__ = ["Simulator", "Step", "Trajectory", "simulate"]
