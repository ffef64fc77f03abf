"""The app's configuration (frozen), slider ranges and built-in scenario presets."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..control import AdaptiveGain, ControlLaw
from ..scenario import Scenario, load_scenario

#: The images' text size (the schematic's font_scale; the camera and tracked views match it): the
#: legend readable when the 800 px image is shown ~370 px wide in the panel.
PANEL_FONT_SCALE = 0.8


@dataclass(frozen=True)
class AppConfig:
    """Server and viewer settings (rates in Hz)."""

    host: str = "127.0.0.1"
    port: int = 8080
    scenario: str = "paper"
    #: above 30 so that 30 images/s reach a page that drops a few (bench/app_stream.py)
    image_fps: float = 40.0
    #: [Hz] a new page's 3D view rate (each page then has its own: app/page_scene.py)
    scene_hz: float = 10.0
    plot_hz: float = 4.0
    jpeg_quality: int = 75
    autostart: bool = False
    #: the sensor drawn in 3D this many times its size (None: "enlarged", app/scene.enlarged_scale:
    #: as large as it can be without covering its target's ghost or a line; an arm: true size)
    sensor_scale: float | None = None
    #: draw (encode images, update the 3D view and charts) while no browser is connected: off, the
    #: viewer then only follows the session (the servo keeps its pace); tests without a browser set it
    render_without_clients: bool = False
    #: a run ends by itself (converged, settled, max steps) as in the CLI; False: it runs until paused
    #: (divergence, an unreachable target or a degenerate step still pause it)
    run_ends: bool = True


#: Slider ranges of the gain [1/s] and the noise [px]; a scenario's value outside is shown by
#: widening the slider to it (never clamped: the control shows what the servo uses).
GAIN_RANGE = (0.05, 5.0)
NOISE_RANGE = (0.0, 5.0)
#: Range [Hz] of each page's "3D view updates" slider and of ``--scene-hz`` (a new page's rate).
SCENE_HZ_RANGE = (0.2, 30.0)


#: The eye-in-hand example (a UR5e carrying the camera).
ROBOT_SCENARIO = Path(__file__).resolve().parents[2] / "assets" / "robot_scenario.json"


def hyperbolic_paper() -> Scenario:
    """The paper's scenario seen through a hyperbolic mirror (d = 0.1 m, p = 0.025 m), noise-free."""
    from .sensor_panel import build_camera, normalised_K  # the Sensor folder's camera of those values

    sc = Scenario.paper()
    cam = build_camera("hyperbolic", 1.0, 0.1, 0.025, normalised_K(sc.camera), sc.camera.image_size)
    return sc.replace(camera=cam, noise_px=0.0, name="paper hyperbolic")


def presets() -> dict[str, Callable[[], Scenario]]:
    """Built-in scenarios of the preset menu."""
    return {
        "paper (Section 4, 1 px noise)": Scenario.paper,
        "paper, noise-free": lambda: Scenario.paper().replace(noise_px=0.0, name="paper noise-free"),
        "paper, desired L* (mode desired)": lambda: Scenario.paper().replace(
            control=ControlLaw(interaction="desired"), name="paper desired"
        ),
        "paper, adaptive gain": lambda: Scenario.paper().replace(
            control=ControlLaw(gain=AdaptiveGain()), name="paper adaptive"
        ),
        "hyperbolic mirror (d 0.1 m, p 0.025 m), noise-free": hyperbolic_paper,
        "robot: UR5e eye-in-hand (assets/robot_scenario.json)": lambda: load_scenario(ROBOT_SCENARIO),
    }
