"""How cam.yaml was estimated from sample.jpg alone (no calibration pattern data used).

1. Centre: the mirror rim is a circle; cv2.HoughCircles on the blurred grey image (radius
   230..320 px) gives centre (308.5, 217.5) px, radius 259 px (the outer rim; the field ends
   ~235 px from the centre).
2. Mirror: a parabolic mirror is assumed (unified model xi = 1; the image is the classic
   paracatadioptric shape, a disc with the camera seen at its centre).
3. Focal length gamma: the checkerboard frame's edges are straight 3D lines, so their images must
   be images of great circles. Edge pixels are found once by the moving-edge tracker (lines.json,
   grown along each edge at gamma = 200 px); then for each gamma the pixels are lifted and each
   edge's best great circle fitted; the RMS of the residuals [px] is smallest at gamma = 200 px
   (0.65 px; 0.93 px at 150, 1.01 at 250). The field's edge then lies at 2 atan(235 / 200) =
   99.2 deg from the axis (the unified model's default field, 102.7 deg, contains it).

Run: python tests/data/catadioptric/estimate_calibration.py (prints the scan; writes nothing).
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.imaging.tracker import LineTracker, TrackerConfig

HERE = Path(__file__).resolve().parent
SIZE = (640, 480)


def camera(gamma: float, cx: float, cy: float) -> UnifiedCamera:
    return UnifiedCamera(1.0, K=[[gamma, 0.0, cx], [0.0, gamma, cy], [0.0, 0.0, 1.0]], image_size=SIZE)


def main() -> None:
    grey = cv2.imread(str(HERE / "sample.jpg"), cv2.IMREAD_GRAYSCALE)
    circles = cv2.HoughCircles(
        cv2.GaussianBlur(grey, (9, 9), 2), cv2.HOUGH_GRADIENT, dp=1, minDist=100, param1=60, param2=30,
        minRadius=230, maxRadius=320,
    )  # fmt: skip
    cx, cy, r = circles[0][0]
    print(f"rim circle: centre ({cx:.1f}, {cy:.1f}) px, radius {r:.1f} px")
    lines = [np.array(item["points"], float) for item in json.loads((HERE / "lines.json").read_text())["lines"]]
    tracker = LineTracker.from_points(camera(200.0, cx, cy), lines, TrackerConfig(min_sites=5))
    tracker.grow(grey)
    frame = tracker.track(grey)
    edges = [frame.sites[i][frame.site_good[i]] for i in range(len(lines))]
    print("edge pixels per line:", [len(e) for e in edges])
    for gamma in range(150, 255, 5):
        cam = camera(float(gamma), cx, cy)
        rms = []
        for e in edges:
            rays = cam.lift(e)
            n = np.linalg.eigh(rays.T @ rays)[1][:, 0]
            rms.append(gamma * np.sqrt(np.mean(np.arcsin(np.abs(rays @ n)) ** 2)))  # px near the rim
        print(f"gamma {gamma:3d} px: RMS to the great circles {np.sqrt(np.mean(np.square(rms))):.3f} px")


if __name__ == "__main__":
    main()
