"""The tracked line sensor (feature source ``"tracked"``, issue 21 item 4): at each servo step the
camera image of the scenario's scene is rendered at the current pose
(:class:`~.camera_image.CameraRenderer`: the ``scene`` and ``imaging`` keys) and the features are
those of the normals the moving-edge tracker (:mod:`.tracker`) measures in it.

The tracker is initialised from the model's prediction at the first step of a run (any step that
neither follows the previous one nor repeats it at the same pose: a reset, a restart, a new camera);
the same step measured again at the same pose (a live session re-evaluating after a gain change)
tracks that image again from the tracker's state. One line can be re-initialised from image points
(:meth:`TrackerRun.reinit_line`: the app's "click two points"). The law's L is the model's at the
current pose, as for the other feature sources. The last few images are kept
(:meth:`TrackerRun.image_at`) for a viewer to draw what the tracker saw. A line the tracker loses stops the run
(:class:`~paraservo_viz.errors.DegenerateGeometryError`: ``line 2: lost by the tracker at step 17
...``; :func:`~paraservo_viz.sim.simulate` keeps the steps before). The measurement carries each
line's good sites and the fit's RMS residual [px], which the recording keeps. The scenario's
``noise.pixels`` does not apply: the image's noise is the ``imaging`` key's.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..core.features import line_features
from ..core.kernels import FloatArray
from ..errors import DegenerateGeometryError, ParaservoError, ScenarioError
from ..sensors import LineSensor, Measurement, OmniLineSensor, UnifiedLineSensor
from .camera_image import CameraRenderer
from .tracker import LineTracker, TrackerConfig

#: Images kept by a run (the last steps'), for a viewer that draws a step after the servo moved on.
KEPT_IMAGES = 4

if TYPE_CHECKING:
    from ..scenario import Scenario


class TrackerRun:
    """The mutable part of a tracked sensor: the renderer (built at the first image), the tracker
    of the current run, the last step and pose it measured, and the last :data:`KEPT_IMAGES` images."""

    def __init__(self) -> None:
        self.renderer: CameraRenderer | None = None
        self.tracker: LineTracker | None = None
        self.last_k = -2
        self.last_cMo: FloatArray | None = None
        self.images: deque[tuple[int, np.ndarray]] = deque(maxlen=KEPT_IMAGES)

    def continues(self, k: int, cMo: FloatArray) -> bool:
        """Whether step ``k`` at ``cMo`` continues the tracked run: the next step, or the same one again
        at the same pose."""
        if self.tracker is None or self.last_cMo is None:
            return False
        return k == self.last_k + 1 or (k == self.last_k and np.array_equal(cMo, self.last_cMo))

    def image_at(self, k: int) -> np.ndarray | None:
        """The grey image step ``k`` was measured in, if it is one of the last kept, else None."""
        for step, image in reversed(self.images):
            if step == k:
                return image
        return None

    def reinit_line(self, i: int, points: Sequence[Sequence[float]], image: np.ndarray) -> int:
        """Line ``i``'s tracker re-initialised from two or more image points [px] of ``image``
        (:meth:`LineTracker.from_points`, grown along its edge in that image); the other lines keep
        their state. Returns the line's good sites in ``image``; ParaservoError (one line) for no
        tracker yet, a line index out of range, points that give no line, or points on no edge:
        fewer good sites than the tracker's ``min_sites`` (it would lose the line at once; the
        line keeps its state)."""
        t = self.tracker
        if t is None:
            raise ParaservoError("tracker: no tracked run yet (measure a step first)")
        if not 0 <= i < len(t.names):
            raise ParaservoError(f"tracker: line {i + 1} does not exist ({len(t.names)} lines)")
        new = LineTracker.from_points(t.camera, [points], t.config, [t.names[i]])
        frame = new.grow(image)
        good = int(frame.good[0])
        if good < t.config.min_sites:
            raise ParaservoError(
                f"tracker: line {i + 1}: those points found {good} good sites on an edge, fewer than the "
                f"{t.config.min_sites} the tracker needs: click two points on the line's image (it keeps its state)"
            )
        t.adopt_line(i, new)
        return good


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
        if run.renderer is None or getattr(run.renderer, "camera", self.camera) is not self.camera:  # a new camera
            sc = self.scenario if self.scenario.camera is self.camera else self.scenario.replace(camera=self.camera)
            run.renderer, run.tracker = CameraRenderer(sc), None
        if not run.continues(k, cMo):
            names = [f"line {i + 1}" for i in range(len(n))]
            run.tracker = LineTracker.from_model(
                self.camera, n, u, ends, self.tracker_config, names, self.scenario.seed
            )
        image = run.renderer.render(cMo, frame=k)
        run.last_k, run.last_cMo = k, np.array(cMo, dtype=float)
        run.images.append((k, image))
        frame = run.tracker.track(image)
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
