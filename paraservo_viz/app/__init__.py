"""Layer 7, the viser app: the only sub-package that knows viser.

* :mod:`.servo_app`: :class:`ServoApp` (GUI, guarded callbacks, the viewer loop);
* :mod:`.config`: :class:`AppConfig`, slider ranges, presets; :mod:`.main`: ``python app.py``;
* :mod:`.scene` (3D view), :mod:`.plots` (uPlot charts, one set per browser), :mod:`.images`
  (what the viewer draws), :mod:`.display` (the image in the panel or large, the no-GPU hint),
  :mod:`.basin_panel` (basin maps in a worker process).

May import: viser and every layer below.
"""

from .config import GAIN_RANGE, NOISE_RANGE, AppConfig, presets
from .servo_app import ServoApp

__all__ = ["GAIN_RANGE", "NOISE_RANGE", "AppConfig", "ServoApp", "presets"]
