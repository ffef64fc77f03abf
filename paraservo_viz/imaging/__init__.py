"""Layer 5, imaging (OpenCV, numpy): what a user looks at, and the image-measured sensor.

* :mod:`.style`, :mod:`.curves`, :mod:`.draw`, :mod:`.background`: palette and style, the
  model's curves as pixel polylines, OpenCV primitives and encoding, the cached mirror field;
* :mod:`.omni`, :mod:`.perspective`: the synthetic omnidirectional and perspective images;
* :mod:`.image_features`, :mod:`.image_sensor`: features measured from the rendered image, and
  :func:`make_sensor`, the one factory of a scenario's sensor;
* :mod:`.figures`, :mod:`.basin_figures`, :mod:`.omni_figure`: publication figures (matplotlib;
  :mod:`.panels`: the run figure's panel names and formats, without it);
  :mod:`.mesh`: the mirror and camera meshes of
  the 3D view (trimesh).

May import: numpy, OpenCV, trimesh, matplotlib, and every layer below (core, sensors, control,
sim). No viser.
"""

import os

#: FFmpeg (OpenCV's video backend, :mod:`.tracker_footage`) prints its own messages ("moov atom not
#: found") on the process's stderr, beside the command's one-line error; OpenCV reads this level
#: once, when FFmpeg is first used, so it is set here, before any of the layer's OpenCV calls
#: (-8: quiet; a value the user set is kept).
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")

import cv2  # noqa: E402

# OpenCV's own log ("[ERROR:0@0.6] global grfmt_png.cpp:296 readHeader IHDR chunk shall be first")
# reached stderr beside the one-line error of a texture, a frame or a video it cannot decode:
# silent, unless the user set OPENCV_LOG_LEVEL (OpenCV reads it once, perhaps before this import).
if "OPENCV_LOG_LEVEL" not in os.environ:
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)

from .image_sensor import ImageLineSensor, ImageUnifiedLineSensor, make_sensor, sensor_like

__all__ = ["ImageLineSensor", "ImageUnifiedLineSensor", "make_sensor", "sensor_like"]
