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

from ..core.camera import IMAGE_SIZE_RANGE

#: FFmpeg (OpenCV's video backend, :mod:`.tracker_footage`) prints its own messages ("moov atom not
#: found") on the process's stderr, beside the command's one-line error; OpenCV reads this level
#: once, when FFmpeg is first used, so it is set here, before any of the layer's OpenCV calls
#: (-8: quiet; a value the user set is kept).
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")

#: What FFmpeg may open for a ``cv2.VideoCapture`` (``track`` SOURCE, the overlay's check): the
#: file given and nothing else (no ``pipe:``, ``http:`` or ``concat:`` protocol), read by a demuxer
#: of a video container: not a concat list, an HLS or DASH playlist, or the image2 demuxer's
#: ``x%03d.jpg`` patterns, which open other files (a FIFO there: a hang). OpenCV reads
#: ``OPENCV_FFMPEG_CAPTURE_OPTIONS`` ("key;value|key;value") at each open; a key the user set is kept.
FFMPEG_CAPTURE = {
    "protocol_whitelist": "file",
    "format_whitelist": "mov,mp4,m4a,3gp,3g2,mj2,matroska,webm,avi,mpeg,mpegts,mpegvideo,m4v,h264,hevc,"
    "flv,ogg,asf,gif,yuv4mpegpipe",
}


def _capture_options(user: str) -> str:
    """The user's ``OPENCV_FFMPEG_CAPTURE_OPTIONS`` with each key of :data:`FFMPEG_CAPTURE` it lacks."""
    keys = {item.split(";", 1)[0].strip() for item in user.split("|")}
    return "|".join([*([user] if user else []), *(f"{k};{v}" for k, v in FFMPEG_CAPTURE.items() if k not in keys)])


os.environ["OPENCV_FFMPEG_CAPTURE_OPTIONS"] = _capture_options(os.environ.get("OPENCV_FFMPEG_CAPTURE_OPTIONS", ""))

# The largest image OpenCV decodes [px a side]: a camera's largest (``track``'s frames match their
# calibration's size: core.camera.IMAGE_SIZE_RANGE), above a texture file's (textures.TEXTURE_SIDE_RANGE);
# draw.MAX_DECODED_SIDE. OpenCV reads these limits once, when it is loaded (so here, before
# ``import cv2``; a value the user set is kept; a program that loaded OpenCV first keeps its 2^30 px),
# and refuses a larger image from its header, before decoding it (draw.decode_image): an 875 KB PNG
# of 30000 x 30000 px took 21 s and 5.4 GB to decode.
_side = IMAGE_SIZE_RANGE[1]
for _key, _value in (("WIDTH", _side), ("HEIGHT", _side), ("PIXELS", _side * _side)):
    os.environ.setdefault(f"OPENCV_IO_MAX_IMAGE_{_key}", str(_value))

import cv2  # noqa: E402

# OpenCV's own log ("[ERROR:0@0.6] global grfmt_png.cpp:296 readHeader IHDR chunk shall be first")
# reached stderr beside the one-line error of a texture, a frame or a video it cannot decode:
# silent, unless the user set OPENCV_LOG_LEVEL (OpenCV reads it once, perhaps before this import).
if "OPENCV_LOG_LEVEL" not in os.environ:
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)

from .image_sensor import ImageLineSensor, ImageUnifiedLineSensor, make_sensor, sensor_like  # noqa: E402

__all__ = ["ImageLineSensor", "ImageUnifiedLineSensor", "make_sensor", "sensor_like"]
