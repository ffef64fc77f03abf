"""The tracked line sensor (feature source ``"tracked"``, issue 21 item 4): at each servo step the
camera image of the scenario's scene is rendered at the current pose
(:class:`~.camera_image.CameraRenderer`: the ``scene`` and ``imaging`` keys) and the features are
those of the normals the moving-edge tracker (:mod:`.tracker`) measures in it.

The tracker is initialised from the model's prediction at the first step of a run (step 0, or any
step that does not follow the previous one: a reset); the law's L is the model's at the current
pose, as for the other feature sources. A line the tracker loses stops the run
(:class:`~paraservo_viz.errors.DegenerateGeometryError`: ``line 2: lost by the tracker at step 17
...``; :func:`~paraservo_viz.sim.simulate` keeps the steps before). The measurement carries each
line's good sites and the fit's RMS residual [px], which the recording keeps. The scenario's
``noise.pixels`` does not apply: the image's noise is the ``imaging`` key's.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..core.features import line_features
from ..core.kernels import FloatArray
from ..errors import DegenerateGeometryError, ParaservoError, ScenarioError
from ..sensors import LineSensor, Measurement, OmniLineSensor, UnifiedLineSensor
from .camera_image import CameraRenderer
from .tracker import LineTracker, TrackerConfig

if TYPE_CHECKING:
    from ..scenario import Scenario


class TrackerRun:
    """The mutable part of a tracked sensor: the renderer (built at the first image), the tracker
    of the current run and the last step it saw."""

    def __init__(self) -> None:
        self.renderer: CameraRenderer | None = None
        self.tracker: LineTracker | None = None
        self.last_k = -2


class _MeasuredByTracker:
    """``measure_at_pose`` of the tracked sensors (what the simulator calls with the pose)."""

    feature_source: ClassVar[str] = "tracked"
    camera: Any
    scenario: Scenario | None
    tracker_config: TrackerConfig
    run: TrackerRun

    def _normal_features(self) -> Callable[[FloatArray], FloatArray]:
        return lambda n: line_features(n, self.camera.a_p)

    def measure_at_pose(
        self, cMo: FloatArray, k: int, n: FloatArray, u: FloatArray, ends: FloatArray | None = None
    ) -> Measurement:
        """Render the camera image at ``cMo`` (frame ``k``), track the lines (n, u) (camera frame,
        the model's, for the first step's prediction) in it and measure their features.
        DegenerateGeometryError naming a line the tracker lost, with the step."""
        if self.scenario is None:
            raise ParaservoError("features: the tracked sensor needs its scenario (make_sensor(scenario))")
        run = self.run
        if run.renderer is None:
            run.renderer = CameraRenderer(self.scenario)
        if run.tracker is None or k == 0 or k != run.last_k + 1:
            names = [f"line {i + 1}" for i in range(len(n))]
            run.tracker = LineTracker.from_model(
                self.camera, n, u, ends, self.tracker_config, names, self.scenario.seed
            )
        run.last_k = k
        frame = run.tracker.track(run.renderer.render(cMo, frame=k))
        for i in np.flatnonzero(frame.lost):
            raise DegenerateGeometryError(
                f"lost by the tracker at step {k} ({frame.good[i]} good sites < {frame.min_sites})", int(i)
            )
        n_hat = frame.n * np.where(np.sum(frame.n * n, axis=-1) < 0, -1.0, 1.0)[:, None]
        return Measurement(
            s=self._normal_features()(n_hat),
            n_hat=n_hat,
            pixels=frame.sites,
            mask=frame.site_good,
            good_sites=frame.good,
            residual_px=frame.rms_px,
        )

    def measure(
        self,
        n: FloatArray,
        u: FloatArray,
        noise_px: float,
        rng: np.random.Generator,
        points_per_line: int = 50,
        ends: FloatArray | None = None,
    ) -> Measurement:
        """Refused: tracked features need the pose (the simulator calls :meth:`measure_at_pose`)."""
        raise ParaservoError("features: tracked features are measured at a pose, by the simulator (measure_at_pose)")


@dataclass(frozen=True, eq=False)
class TrackedLineSensor(_MeasuredByTracker, OmniLineSensor):
    """:class:`OmniLineSensor` whose features the tracker measures in the camera image of ``scenario``."""

    scenario: Scenario | None = None
    tracker_config: TrackerConfig = TrackerConfig()
    run: TrackerRun = field(default_factory=TrackerRun, repr=False)


@dataclass(frozen=True, eq=False)
class TrackedUnifiedLineSensor(_MeasuredByTracker, UnifiedLineSensor):
    """:class:`UnifiedLineSensor` (any xi, distortion, either feature set) measured by the tracker."""

    scenario: Scenario | None = None
    tracker_config: TrackerConfig = TrackerConfig()
    run: TrackerRun = field(default_factory=TrackerRun, repr=False)

    def _normal_features(self) -> Callable[[FloatArray], FloatArray]:
        return self.features_of_normals


def tracked_sensor(sensor: LineSensor, scenario: Scenario) -> LineSensor:
    """The tracked variant of the analytic omni ``sensor`` of ``scenario`` (the paper's camera or a
    unified one); ScenarioError for another camera (the perspective one has no camera image here)."""
    if isinstance(sensor, UnifiedLineSensor):
        return TrackedUnifiedLineSensor(sensor.camera, sensor.feature_set, sensor.name, scenario=scenario)
    if not isinstance(sensor, OmniLineSensor):
        raise ScenarioError("features", f"tracked features need the omni camera, not {sensor.name}")
    return TrackedLineSensor(scenario.camera, scenario=scenario)  # type: ignore[arg-type]
