"""Render memory bounded: the mirror field is shaded in bands straight into uint8 (no full-size
float image), an image too large for the cache is never held twice, and ``render`` of a 4096 x
4096 camera stays within a quarter of the ~1 GB allowed at 8192 x 8192 (plus the interpreter)."""

from __future__ import annotations

import dataclasses
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from peak_rss import peak_rss_mb

from paraservo_viz import ParaCatadioptricCamera, Scenario
from paraservo_viz.core.camera import HORIZON_RADIUS_PX
from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.imaging import background as bg
from paraservo_viz.imaging.style import FIGURE_STYLE, RenderStyle
from paraservo_viz.scenario.scenario_file import save_scenario

ROOT = Path(__file__).resolve().parents[2]


def camera_for(size: int, p: float = 0.025) -> ParaCatadioptricCamera:
    """The default camera with K scaled to a ``size`` x ``size`` image (the mirror fills it alike)."""
    f = HORIZON_RADIUS_PX * size / 800.0 / (2.0 * p)
    c = (size - 1) / 2.0
    return ParaCatadioptricCamera(p=p, K=np.array([[f, 0.0, c], [0.0, f, c], [0.0, 0.0, 1.0]]), image_size=(size, size))


@pytest.mark.parametrize(
    "camera",
    [
        ParaCatadioptricCamera(),
        camera_for(333),
        UnifiedCamera(
            xi=0.9,
            K=np.array([[280.0, 0, 199.5], [0, 281, 150], [0, 0, 1]]),
            image_size=(400, 301),
            distortion=(-0.05, 0.01, 2e-4, -1e-4),
        ),
    ],
    ids=["paper", "odd size", "distorted unified"],
)
@pytest.mark.parametrize("style", [RenderStyle(), FIGURE_STYLE], ids=["live", "figure"])
def test_bands_change_no_pixel(camera, style):
    whole = bg._mirror_field(camera, style, band_pixels=10**9)  # one band: the whole image at once
    for band in (1000, 40_000):  # bands of a few rows, rows that do not divide the height
        assert np.array_equal(bg._mirror_field(camera, style, band_pixels=band), whole)


def test_an_image_too_large_for_the_cache_is_not_kept(monkeypatch):
    cam = camera_for(64)
    style = RenderStyle()
    monkeypatch.setattr(bg, "CACHE_MAX_PIXELS", 64 * 64 - 1)
    a, b = bg.background(cam, style, 3, ("conic",)), bg.background(cam, style, 3, ("conic",))
    assert a is not b and np.array_equal(a, b) and not a.flags.writeable
    monkeypatch.setattr(bg, "CACHE_MAX_PIXELS", 64 * 64)
    assert bg.background(cam, style, 3, ("conic",)) is bg.background(cam, style, 3, ("conic",))
    assert np.array_equal(bg.background(cam, dataclasses.replace(style), 3, ("conic",)), a)


def test_render_of_a_4096_image_has_bounded_peak_memory(tmp_path):
    scenario = tmp_path / "big.json"
    save_scenario(Scenario.paper().replace(camera=camera_for(4096), name="big"), scenario)
    out = tmp_path / "big.png"
    cmd = [sys.executable, "-m", "paraservo_viz", "render", "--scenario", str(scenario), "--out", str(out)]
    code, peak, err = peak_rss_mb(cmd, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert code == 0, err
    assert out.stat().st_size > 0
    # a 4096^2 RGB image is 48 MiB; before: float RGB temporaries, 1.1 GB here (4.4 GB at 8192)
    assert peak < 400, f"peak RSS {peak:.0f} MiB"
    print(f"render 4096x4096: peak RSS {peak:.0f} MiB")
