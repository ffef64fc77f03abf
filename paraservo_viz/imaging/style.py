"""How the images look: the line palette (shared with the 3D scene) and :class:`RenderStyle`."""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

RGB = tuple[int, int, int]


#: Qualitative palette (RGB) for the first lines: saturated, distinct on a dark grey mirror.
PALETTE: tuple[RGB, ...] = (
    (255, 92, 72),
    (72, 214, 110),
    (72, 156, 255),
    (255, 206, 48),
    (206, 108, 255),
    (0, 222, 222),
    (255, 128, 196),
    (255, 150, 40),
    (170, 236, 64),
    (150, 150, 255),
)


#: Colours of the x, y, z components of the velocity charts: the app's live charts and the figures alike.
AXIS_COLORS = ("#e8564a", "#48c26e", "#4a8cff")


def line_colors(n: int) -> NDArray[np.uint8]:
    """(n, 3) uint8 RGB colours of lines 0..n-1, the same in the image and the 3D scene.

    The first 10 come from :data:`PALETTE`; further ones walk the hue circle by the golden angle.
    """
    out = np.zeros((max(int(n), 0), 3), dtype=np.uint8)
    for i in range(len(out)):
        if i < len(PALETTE):
            out[i] = PALETTE[i]
        else:
            h = (0.03 + 0.618033988749895 * i) % 1.0
            out[i] = np.round(np.array(colorsys.hsv_to_rgb(h, 0.75, 1.0)) * 255)
    return out


#: The status line's and the line numbers' font scale, relative to a style's ``font_scale`` (the
#: grid's labels are 0.8 of it): the schematic image, the tracked overlay and the camera view alike.
TEXT_SCALE = 1.1


@dataclass(frozen=True)
class RenderStyle:
    """How the image looks: colours (RGB 0..255), widths [px], sampling and overlay flags.

    ``curve_tolerance_px`` bounds the distance between the sampled polylines and the true curves
    (chord sagitta, see :func:`chord_px`). ``conic_dim`` / ``ghost_dim`` mix the conic / ghost
    colours towards the mirror grey (0 = pure line colour). ``dash_px`` is the dash length of the
    desired conics, ``dot_px`` that of the dotted fitted conics. ``overlays_inside_rim`` clips
    the conic overlays to the mirror disc instead of the image. ``trail_conics`` ghost conics
    are drawn along the trails (evenly spaced in feature distance, see :func:`_ghost_steps`).
    ``show_*`` switch each element; ``max_noise_dots`` caps the measured points drawn per line.
    Frozen and hashable: it keys the background cache.
    """

    background: RGB = (7, 7, 9)
    mirror_center: RGB = (70, 73, 80)
    mirror_edge: RGB = (38, 40, 46)
    mirror_behind_tint: RGB = (4, 2, 0)
    rim_color: RGB = (128, 130, 138)
    blind_color: RGB = (16, 16, 18)
    blind_ring_color: RGB = (92, 92, 98)
    horizon_color: RGB = (112, 118, 128)
    grid_color: RGB = (58, 62, 70)
    label_color: RGB = (120, 124, 132)
    text_color: RGB = (232, 232, 232)
    show_horizon: bool = True
    show_grid: bool = True
    grid_elevations_deg: tuple[float, ...] = (-60.0, -30.0, 30.0, 60.0)
    grid_azimuth_step_deg: float = 30.0
    show_lines: bool = True
    show_conics: bool = True
    show_desired: bool = True
    show_estimated: bool = True
    show_noise: bool = True
    show_trails: bool = True
    show_feature_points: bool = True
    show_legend: bool = True
    label_lines: bool = True
    trail_conics: int = 0
    line_width: int = 2
    conic_width: int = 1
    conic_dim: float = 0.35
    ghost_dim: float = 0.5
    dot_px: float = 3.0
    dash_px: float = 9.0
    curve_tolerance_px: float = 0.05
    overlays_inside_rim: bool = False
    noise_dot_radius: float = 1.6
    max_noise_dots: int = 120
    font_scale: float = 0.42

    @property
    def status_scale(self) -> float:
        """The font scale of the image's status line (a little larger than the labels')."""
        return TEXT_SCALE * self.font_scale


#: Style of static figures (CLI ``render --trajectory``): ghost conics along the run, Fig. 3(b).
FIGURE_STYLE = RenderStyle(trail_conics=8)
#: Style of the lines-only image the image features are measured from (1 px lines).
LINES_ONLY_STYLE = RenderStyle(line_width=1)


def mix_rgb(color: ArrayLike, other: ArrayLike, t: float) -> RGB:
    """``(1 - t) color + t other`` as an int RGB tuple."""
    c = (1.0 - t) * np.asarray(color, dtype=float) + t * np.asarray(other, dtype=float)
    return tuple(int(v) for v in np.clip(np.round(c), 0, 255))  # type: ignore[return-value]
