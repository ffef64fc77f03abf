%YAML:1.0
---
# Estimated from sample.jpg alone (estimate_calibration.py): rim-circle centre, xi = 1 assumed,
# gamma from the straightness of the checkerboard frame's edges. Not a pattern calibration.
image_width: 640
image_height: 480
xi: 1.0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 200., 0., 308.5, 0., 200., 217.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 4
   dt: d
   data: [ 0., 0., 0., 0. ]
