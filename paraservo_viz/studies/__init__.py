"""Layer 4.5, studies of many runs: B runs stepped at once, sweeps over designs, convergence basins.

* :mod:`.batch`, :mod:`.batch_step`, :mod:`.batch_noise`: B scenarios stepped at once, bit for bit
  the single simulator's runs (noisy ones too);
* :mod:`.sweep`, :mod:`.executors`: designs of many runs in chunks on local processes or Dask,
  resumable;
* :mod:`.basin`: convergence-basin maps.

May import: numpy, :mod:`paraservo_viz.core`, :mod:`~paraservo_viz.sensors`,
:mod:`~paraservo_viz.control`, :mod:`~paraservo_viz.scenario`, :mod:`~paraservo_viz.sim`,
:mod:`paraservo_viz.errors`, :mod:`paraservo_viz.outputs`; dask/distributed lazily
(:mod:`.executors`). No OpenCV, viser or trimesh.
"""
