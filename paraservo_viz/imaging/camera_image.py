"""The camera image of a scenario's scene (issue 21): what the camera would deliver, in grey levels.

Public API (used by the moving-edge tracker and the closed loop)::

    renderer = CameraRenderer(scenario)           # rays, textures, imaging settings: built once
    img = renderer.render(cMo, frame=k)           # uint8 (H, W) grey (color=True: (H, W, 3) RGB)
    img = render_camera_image(scenario, cMo)      # one image (builds a renderer each call)

``cMo`` is the 4x4 pose of the world in the camera frame (as everywhere in the package).
``frame`` seeds the sensor noise of that image (``SeedSequence(imaging.seed, spawn_key=(frame,))``):
the same (scenario, cMo, frame) gives the same bytes. The scene is the scenario's ``scene`` key
(``"auto"`` when absent) and the effects its ``imaging`` key (README "Scenario files").
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from ..scenario import Scenario


class CameraRenderer:
    """Renders the scenario's scene through its central camera (any model, with distortion).

    Construction does the per-camera work once (each pixel's ray, the field mask, the textures);
    :meth:`render` then costs one ray-quad pass per image. Raises ScenarioError (one line, the key
    path) for a texture file that cannot be decoded.
    """

    def __init__(self, scenario: Scenario, color: bool = False) -> None:
        raise NotImplementedError("camera renderer: being written (issue 21)")

    def render(self, cMo: ArrayLike, frame: int = 0) -> NDArray[np.uint8]:
        """The camera image at pose ``cMo`` (4x4): uint8 (H, W), or (H, W, 3) RGB with ``color``."""
        raise NotImplementedError

    def render_ideal(self, cMo: ArrayLike) -> NDArray[np.float32]:
        """The ideal radiance (albedo x texture of the first surface each pixel's ray meets, mirror
        rim and blind centre 0), float32 (H, W) in 0..1, before exposure, vignetting, blur, noise, JPEG."""
        raise NotImplementedError


def render_camera_image(scenario: Scenario, cMo: ArrayLike, frame: int = 0, color: bool = False) -> NDArray[np.uint8]:
    """One camera image of ``scenario`` at ``cMo`` (:class:`CameraRenderer` for many)."""
    return CameraRenderer(scenario, color=color).render(cMo, frame)
