"""The camera image's effects (scenario key ``imaging``): each one measured on the rendered image,
determinism by seed and frame, colour."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from paraservo_viz import Scenario
from paraservo_viz.core.scene import Quad, Scene
from paraservo_viz.imaging.camera_image import CameraRenderer
from paraservo_viz.imaging.camera_rays import ray_table
from paraservo_viz.scenario.imaging_config import IDEAL, ImagingConfig

ALBEDO = 0.5


def half_plane(texture: str = "uniform") -> Scene:
    """The half plane x >= 0 of z = 1 (camera frame at cMo = I): its edge's interpretation plane is
    x = 0, so the edge images as the straight line u = c_x through the image centre."""
    corners = np.array([[0.0, -100.0, 1.0], [100.0, -100.0, 1.0], [100.0, 100.0, 1.0], [0.0, 100.0, 1.0]])
    return Scene((Quad(corners, ALBEDO, texture, 0.5),), background=0.0)


def renderer(imaging: ImagingConfig, scene: Scene | None = None, color: bool = False) -> CameraRenderer:
    sc = Scenario.paper().replace(scene=scene or half_plane(), imaging=imaging)
    return CameraRenderer(sc, color=color)


def flat_region(img: np.ndarray) -> np.ndarray:
    """Pixels 40..120 px right of the edge, rows 120..200 px below the centre (inside the quad)."""
    return img[520:600, 440:520]


def test_ideal_image_is_albedo_times_texture() -> None:
    img = renderer(IDEAL).render(np.eye(4))
    assert img.dtype == np.uint8 and img.shape == (800, 800)
    assert np.all(flat_region(img) == round(ALBEDO * 255))
    seen = ray_table(Scenario.paper().camera).seen
    assert np.all(img[~seen] == 0)  # rim and blind centre black
    assert np.all(img[seen][:, None] >= 0)


@pytest.mark.parametrize("sigma", [2.0, 5.0])
def test_noise_sigma_is_measured(sigma: float) -> None:
    img = renderer(dataclasses.replace(IDEAL, noise=sigma)).render(np.eye(4)).astype(float)
    values = flat_region(img)
    assert abs(values.std() - sigma) < 0.05 * sigma + 0.1  # rounding adds 1/12 grey level^2
    assert abs(values.mean() - ALBEDO * 255) < 0.3


def test_blur_sigma_is_measured_across_an_edge() -> None:
    """The 10-90 % width of a blurred step is 2.563 sigma_eff, sigma_eff^2 = sigma^2 + 1/12 (the
    supersampled pixel's box)."""
    for sigma in (1.0, 2.0):
        r = renderer(dataclasses.replace(IDEAL, blur_px=sigma, supersample=4))
        row = r.render_ideal(np.eye(4))  # the blur acts on the 8-bit pipeline: use render below
        img = r.render(np.eye(4)).astype(float)
        prof = img[560, 370:430] / (ALBEDO * 255)
        x = np.arange(370, 430)
        x10 = np.interp(0.1, prof, x)
        x90 = np.interp(0.9, prof, x)
        expected = 2.563 * np.sqrt(sigma**2 + 1 / 12)
        assert abs((x90 - x10) - expected) < 0.1 * expected, (sigma, x90 - x10, expected)
        assert np.all(np.diff(prof) >= -0.01) and row.max() <= 1.0


def test_vignetting_follows_its_radial_profile() -> None:
    """``1 - v (r/r_rim)^2`` with the paper camera's rim at 1.25 x 300 px from the principal point."""
    v = 0.4
    img = renderer(dataclasses.replace(IDEAL, vignetting=v)).render(np.eye(4)).astype(float)
    c = 399.5
    for x, y in ((420, 560), (500, 650), (560, 600), (650, 500)):  # inside the horizon, on the quad
        r2 = (x - c) ** 2 + (y - c) ** 2
        assert abs(img[y, x] - ALBEDO * 255 * (1 - v * r2 / 375.0**2)) <= 1.0


def test_exposure_scales_and_clips() -> None:
    base = renderer(IDEAL).render(np.eye(4)).astype(int)
    double = renderer(dataclasses.replace(IDEAL, exposure=1.5)).render(np.eye(4)).astype(int)
    assert np.all(np.abs(flat_region(double) - np.rint(1.5 * ALBEDO * 255)) <= 1)
    bright = renderer(dataclasses.replace(IDEAL, exposure=4.0)).render(np.eye(4))
    assert np.all(flat_region(bright) == 255)  # saturates
    assert np.all(double[base == 0] == 0)


def test_jpeg_quality_degrades_the_image() -> None:
    r = renderer(dataclasses.replace(IDEAL, noise=3.0, supersample=2))
    exact = r.render(np.eye(4)).astype(float)
    errs = []
    for q in (95, 30, 5):
        jpg = renderer(dataclasses.replace(r.imaging, jpeg_quality=q)).render(np.eye(4)).astype(float)
        errs.append(np.abs(jpg - exact).mean())
    assert 0 < errs[0] < errs[1] < errs[2]


def test_noise_is_deterministic_by_seed_and_frame() -> None:
    cfg = dataclasses.replace(IDEAL, noise=4.0)
    r = renderer(cfg)
    a, b = r.render(np.eye(4), frame=3), renderer(cfg).render(np.eye(4), frame=3)
    assert np.array_equal(a, b)
    c = r.render(np.eye(4), frame=4)
    d = renderer(dataclasses.replace(cfg, seed=1)).render(np.eye(4), frame=3)
    assert not np.array_equal(a, c) and not np.array_equal(a, d)
    diff = flat_region(a).astype(float) - flat_region(c)
    assert abs(diff.std() - np.sqrt(2) * 4.0) < 0.5  # independent draws


def test_defaults_look_like_a_camera() -> None:
    """The default imaging key: mild noise and blur (not the ideal image)."""
    cfg = ImagingConfig()
    assert cfg.noise > 0 and cfg.blur_px > 0 and cfg.supersample > 1
    img = renderer(cfg).render(np.eye(4)).astype(float)
    assert 0.5 < flat_region(img).std() < 5.0


def test_color_images_are_rgb_and_their_luminance_is_the_grey_image() -> None:
    scene = half_plane("wood")
    grey = renderer(IDEAL, scene).render(np.eye(4)).astype(float)
    rgb = renderer(IDEAL, scene, color=True).render(np.eye(4)).astype(float)
    assert rgb.shape == (800, 800, 3)
    region = flat_region(rgb)
    assert region[..., 0].mean() > region[..., 2].mean() + 20  # the wood's warm tint
    lum = rgb @ np.array([0.299, 0.587, 0.114])
    assert np.abs(lum - grey).mean() < 1.0
