"""Layer 1, the math core (pure numpy): the paper's model, vectorised over lines and poses.

* :mod:`.se3`: poses ``r = cMo`` (t, theta u), twists, the exact SE(3) exponential;
* :mod:`.camera`: the paracatadioptric camera (eq. 1-4), project and lift;
* :mod:`.unified`: the unified central camera (xi model: hyperbolic mirrors, OpenCV omnidir /
  Kalibr calibrations), :mod:`.unified_features`: its line conic Omega and features;
* :mod:`.lines`: Pluecker lines (eq. 5-6), frame changes, input normalisation;
* :mod:`.features`: line conics (eq. 9-12), features s (eq. 17), interaction matrix L (eq. 18-21);
* :mod:`.arcs`: which part of each line a central camera sees (its visible image arc, the field
  as a band of d_z);
* :mod:`.kernels`: the scalar/array kernel contract every written-out formula follows.

May import: numpy and :mod:`paraservo_viz.errors` only (no viser, OpenCV, trimesh, nothing of the
other sub-packages).
"""
