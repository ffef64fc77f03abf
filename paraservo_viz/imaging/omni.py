"""Synthetic omnidirectional image with conic overlays (issue 3), OpenCV + numpy, no viser.

Any central camera: the paper's paracatadioptric one (described below) or a unified (xi) camera,
whose lines image as general conics (ellipses, parabolas, hyperbolas: ``UnifiedCamera.line_conic``),
drawn the same way (sampled directions of each visible arc, projected with the camera's
distortion), with the field disc, the horizon ``r = 1/xi`` and the elevation rings
``r = cos e/(sin e + xi)`` of :func:`~.curves.field_radii`; conic centres are the conics' own
centres (none for a parabola or, at xi = 0, a straight line).

The image is what the camera of paper Section 2.1 sees: pixels ``u = K (x, y, 1)`` of the metric
projection of eq. (3)-(4) (``ParaCatadioptricCamera.project``). It shows

* the mirror field: the usable disc up to the mirror rim (metric radius ``camera.rim_radius``), the
  dark surround outside it and the blind centre (``camera.blind_radius``) where the camera sees its
  own reflection; a faint horizon circle (Z = 0, metric radius ``a_p``) and an optional elevation /
  azimuth grid. Metric circles are drawn through ``metric_to_pixel``, so a K with fx != fy or skew
  gives the right ellipses. This background is computed once per camera and style and cached.
* each 3D line as the exact projection of densely sampled directions of its visible arc
  (``measurement.arc_directions`` masked by ``camera.ray_visible``; the polyline is broken where
  visibility changes and the break points are refined by bisection so arcs end exactly on the rim
  and the blind circle), anti-aliased, one colour per line (:func:`line_colors`).
* overlays: the full conic of eq. (9)-(11) of each line (thin), the desired conic (dashed), the
  conic of the normals fitted from noisy points (``Measurement.n_hat``, dotted) and those points,
  the conic centres (current: dots, desired: rings), the trail of each line's feature point and
  optional faint "ghost" conics along the run (paper Fig. 3(b)), a legend (kept on top of the
  overlays) and a status line.

The full conic of a normal n is drawn as the image of the great circle ``n . d = 0`` of directions
(eq. 7): every point of the circle of eq. (10) is the image of one such direction, and sampling the
directions stays exact when ``n_z -> 0`` (the circle's radius ``a_p |n|/|n_z|`` blows up and it
tends to a straight line through the image centre). Only the directions imaged inside a bounding
disc are kept, so no coordinate is ever huge.

Feature points: ``s = (n_x, n_y)/(a_p n_z)`` (eq. 17) is not an image point; the conic's metric
centre is ``a_p (n_x, n_y)/n_z = a_p^2 s`` (``features.conic_circle``). The trail drawn is the
trail of the conic centres ``K (a_p^2 s, 1)`` [px] (of any camera: the centres of the conics of
the past normals, which any sensor's features give back: ``sensors.feature_normals``); parts of
it may lie outside the image (then they are clipped; in the paper scenario the centres reach
1.8 a_p, beyond the 800 px frame), which
is why :data:`FIGURE_STYLE` also draws ghost conics along the run (off in the default style, which
is tuned for streaming).

All pixel coordinates are subpixel (``cv2`` fixed point with :data:`SHIFT` fractional bits); points
that are NaN or farther than one image size outside the image are dropped (the polyline is broken
there) before the conversion to int32, so no input draws garbage or crashes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.features import normals_from_features
from ..core.kernels import FloatArray
from ..core.se3 import pose_to_matrix
from ..core.unified import CentralCamera
from ..sensors import Measurement
from .background import LEGEND_LABELS, background, legend_box
from .curves import (
    bounded_runs,
    conic_polylines,
    drawable_lines,
    feature_scale,
    field_radii,
    line_arc_polylines,
    normal_conic_centres_px,
    trajectory_normals,
)
from .draw import (
    STATUS_MARGIN_PX,
    Image,
    dashes,
    draw_dots,
    draw_marker,
    draw_polylines,
    label_lines,
    put_text,
    subsample,
)
from .style import LINES_ONLY_STYLE, RGB, RenderStyle, line_colors

if TYPE_CHECKING:
    from ..scenario import Scenario
    from ..sim import Trajectory


@dataclass(frozen=True)
class _Overlays:
    """Which overlays a frame draws (decided from the inputs and the style)."""

    conic: bool
    desired: bool
    estimated: bool
    noise: bool
    trail: bool
    centres: bool

    def flags(self) -> tuple[str, ...]:
        return tuple(k for k in LEGEND_LABELS if getattr(self, k))


@dataclass(frozen=True)
class _Palette:
    """Per-line colours (RGB tuples) of each drawn element."""

    line: list[RGB]
    conic: list[RGB]
    desired: list[RGB]
    estimated: list[RGB]
    noise: list[RGB]
    ghost: list[RGB]
    trail: list[RGB]


@functools.lru_cache(maxsize=64)
def _palette(n: int, style: RenderStyle) -> _Palette:
    """Line colours mixed towards the mirror grey (conics, ghosts) or white (fit, points)."""
    c = line_colors(max(n, 1)).astype(float)

    def mix(other: RGB, t: float) -> list[RGB]:
        rgb = np.clip(np.rint((1.0 - t) * c + t * np.asarray(other, dtype=float)), 0, 255).astype(int)
        return [tuple(row) for row in rgb.tolist()]

    white = (255, 255, 255)
    return _Palette(
        line=mix(white, 0.0),
        conic=mix(style.mirror_edge, style.conic_dim),
        desired=mix(white, 0.15),
        estimated=mix(white, 0.6),
        noise=mix(white, 0.55),
        ghost=mix(style.mirror_edge, style.ghost_dim),
        trail=mix(white, 0.2),
    )


def _ghost_steps(trails: FloatArray, count: int) -> NDArray[np.int64]:
    """Steps of the ghost conics: the first steps whose feature distance to the last step falls
    below ``1, (count-1)/count, ..., 1/count`` of the initial one (even spacing along the
    approach, whatever the convergence rate; noise below the last level adds none)."""
    flat = trails.reshape(len(trails), -1)
    with np.errstate(invalid="ignore"):
        dist = np.linalg.norm(flat - flat[-1], axis=-1)
    dist = np.where(np.isfinite(dist), dist, np.inf)
    levels = dist[0] * (1.0 - np.arange(count) / count)
    below = dist[None, :] <= levels[:, None]
    hit = below.any(axis=1)
    return np.unique(np.argmax(below, axis=1)[hit])


def _draw_trails(img: Image, camera: CentralCamera, trails: FloatArray, pal: _Palette, style: RenderStyle) -> None:
    """Ghost conics along the run (Fig. 3(b)) and the trail of conic centres (see module doc), of
    past normals ``trails`` (K, N, 3)."""
    K, N = trails.shape[:2]
    if style.trail_conics > 0 and K > 1:
        normals = trails[_ghost_steps(trails, style.trail_conics)].reshape(-1, 3)
        ghosts = conic_polylines(camera, normals, field_radii(camera)[0], 4.0 * style.curve_tolerance_px)
        for j, runs in enumerate(ghosts):
            draw_polylines(img, runs, pal.ghost[j % N], 1)
    centres = normal_conic_centres_px(camera, trails)
    for i in range(N):
        draw_polylines(img, bounded_runs(camera, [centres[:, i]]), pal.trail[i], 1)


def _draw_conics(
    img: Image,
    camera: CentralCamera,
    n: ArrayLike,
    colors: list[RGB],
    style: RenderStyle,
    dash_px: float | None,
    width: int,
) -> None:
    """Full conics of normals n (N, 3), solid or dashed (``dash_px``), clipped per the style."""
    bound = field_radii(camera)[0] if style.overlays_inside_rim else None
    n = np.asarray(n, dtype=float).reshape(-1, 3)
    for i, runs in enumerate(conic_polylines(camera, n, bound, style.curve_tolerance_px)):
        draw_polylines(img, runs if dash_px is None else dashes(runs, dash_px), colors[i % len(colors)], width)


def _draw_noise(img: Image, pixels: ArrayLike, pal: _Palette, style: RenderStyle) -> None:
    """The measured image points (N, M, 2) [px] (NaN = unused), at most ``max_noise_dots`` a line."""
    pix = np.asarray(pixels, dtype=float)
    for i in range(min(len(pal.noise), len(pix))):
        p = pix[i][np.isfinite(pix[i]).all(-1)]
        draw_dots(img, subsample(p, style.max_noise_dots), pal.noise[i], style.noise_dot_radius)


def render_image(
    camera: CentralCamera,
    lines: tuple[ArrayLike, ArrayLike],
    *,
    style: RenderStyle = RenderStyle(),
    desired: tuple[ArrayLike, ArrayLike] | None = None,
    measurement: Measurement | None = None,
    feature_trails: ArrayLike | None = None,
    segments_c: ArrayLike | None = None,
    status_text: str | None = None,
    normal_trails: ArrayLike | None = None,
) -> Image:
    """The camera's image (H, W, 3) uint8 RGB of lines ``(n_c, u_c)`` (N, 3) in the camera frame.

    * ``desired``: (n_d, u_d) at the desired pose -> dashed desired conics and their centres.
    * ``measurement``: noisy points ``pixels`` [px] (dots) and fitted normals ``n_hat`` ->
      estimated conics (eq. 9-11 of n_hat), dotted.
    * ``feature_trails``: (K, N, 2) past features s [1/m] (eq. 17) -> trail of the conic centres
      ``K (a_p^2 s, 1)`` [px] (the metric centre of eq. 10 is ``a_p^2 s``, see
      ``features.conic_circle``) and ``style.trail_conics`` ghost conics; for the unified camera
      its ``(n_x, n_y)/n_z``.
    * ``normal_trails``: (K, N, 3) past interpretation-plane normals (any sensor's: see
      ``sensors.feature_normals``), instead of ``feature_trails``: the same trail and ghosts.
    * ``segments_c``: (N, 2, 3) camera-frame segment end points [m] -> only their part of the arc.
    * ``status_text``: one line at the bottom (e.g. :func:`format_status`).

    Never raises on degenerate geometry: NaN / zero normals, n_z = 0, lines behind the mirror or
    in the blind centre draw what is visible (possibly nothing).
    """
    with np.errstate(all="ignore"):  # garbage in (NaN, inf, 1e300) is clipped, not warned about
        if normal_trails is None and feature_trails is not None:
            s = np.asarray(feature_trails, dtype=float)
            s = s.reshape(s.shape[0], -1, 2) if s.ndim >= 2 else s.reshape(1, -1, 2)  # (K, N, 2) or (K, 2N)
            normal_trails = normals_from_features(s, feature_scale(camera))
        return _render(camera, lines, style, desired, measurement, normal_trails, segments_c, status_text)


def _render(
    camera: CentralCamera,
    lines: tuple[ArrayLike, ArrayLike],
    style: RenderStyle,
    desired: tuple[ArrayLike, ArrayLike] | None,
    measurement: Measurement | None,
    normal_trails: ArrayLike | None,
    segments_c: ArrayLike | None,
    status_text: str | None,
) -> Image:
    """:func:`render_image` (the same arguments; the trails as normals)."""
    u_c = np.asarray(lines[1], dtype=float).reshape(-1, 3)
    n_c = np.asarray(lines[0], dtype=float).reshape(-1, 3)
    n_c = np.where(drawable_lines(n_c, u_c)[:, None], n_c, np.nan)  # an undefined line draws nothing at all
    N = len(n_c)
    pal = _palette(N, style)
    trails = None if normal_trails is None or N == 0 else np.asarray(normal_trails, dtype=float).reshape(-1, N, 3)
    ov = _Overlays(
        conic=style.show_conics and N > 0,
        desired=style.show_desired and desired is not None and N > 0,
        estimated=style.show_estimated and measurement is not None and N > 0,
        noise=style.show_noise and measurement is not None and N > 0,
        trail=style.show_trails and trails is not None and len(trails) > 0,
        centres=style.show_feature_points and N > 0,
    )
    bg = background(camera, style, N, ov.flags())
    img = bg.copy()
    if ov.trail:
        _draw_trails(img, camera, trails, pal, style)
    if ov.conic:
        _draw_conics(img, camera, n_c, pal.conic, style, None, style.conic_width)
    n_d = np.asarray(desired[0], dtype=float).reshape(-1, 3) if ov.desired else None
    if n_d is not None:
        _draw_conics(img, camera, n_d, pal.desired, style, style.dash_px, style.conic_width)
    arcs = line_arc_polylines(camera, n_c, u_c, segments_c, style.curve_tolerance_px) if style.show_lines else []
    for i, runs in enumerate(arcs):
        draw_polylines(img, runs, pal.line[i], style.line_width)
    if ov.estimated:
        _draw_conics(img, camera, measurement.n_hat, pal.estimated, style, style.dot_px, 1)
    if ov.noise:
        _draw_noise(img, measurement.pixels, pal, style)
    if ov.centres:
        _draw_feature_points(img, camera, n_c, n_d, pal.line)
    if style.label_lines:
        label_lines(img, camera, arcs, n_c, pal.line, style.status_scale)
    if status_text:
        y = camera.image_size[1] - STATUS_MARGIN_PX
        put_text(img, status_text, (10.0, y), style.status_scale, style.text_color, fit=True)
    box = legend_box(style, N, ov.flags())
    img[box] = bg[box]  # the legend stays on top of the overlays
    return img


def _draw_feature_points(
    img: Image, camera: CentralCamera, n_c: FloatArray, n_d: FloatArray | None, colors: list[RGB]
) -> None:
    """Conic centres (``features.conic_circle``, = ``a_p^2 s``; the unified model: the conic's own
    centre, none for a parabola or a straight line) at the current pose (dots) and the desired one (rings)."""
    if n_d is not None:
        for i, uv in enumerate(normal_conic_centres_px(camera, n_d)):
            draw_marker(img, uv, colors[i % len(colors)], filled=False)
    for i, uv in enumerate(normal_conic_centres_px(camera, n_c)):
        draw_marker(img, uv, colors[i], filled=True)


def render_lines_only(
    camera: CentralCamera,
    n_c: ArrayLike,
    u_c: ArrayLike,
    *,
    segments_c: ArrayLike | None = None,
    style: RenderStyle = LINES_ONLY_STYLE,
    jitter_px: float = 0.0,
    rng: np.random.Generator | None = None,
) -> Image:
    """Black image with only the visible arcs of the lines, in :func:`line_colors` (anti-aliased
    over black, so a pixel is ``alpha * colour``): the input of :mod:`paraservo_viz.imaging.image_features`.
    ``jitter_px``: uniform vertex noise [px], see :func:`line_arc_polylines`."""
    w, h = camera.image_size
    img = np.zeros((h, w, 3), dtype=np.uint8)
    n_c = np.atleast_2d(np.asarray(n_c, dtype=float))
    colors = line_colors(len(n_c))
    arcs = line_arc_polylines(camera, n_c, u_c, segments_c, style.curve_tolerance_px, jitter_px, rng)
    for i, runs in enumerate(arcs):
        draw_polylines(img, runs, tuple(int(v) for v in colors[i]), style.line_width)
    return img


def format_status(step: int, error_norm: float, cond: float, extra: str = "", measured_at: int | None = None) -> str:
    """The status line: ``step k  |e| = ...  cond(L) = ...`` (+ ``extra``); ``measured_at``: the step
    whose measurement |e| and cond(L) are, when it is not ``step`` (a live run shows the pose
    after that step's motion: ``|e| = ... (step k-1)``)."""
    at = f" (step {measured_at})" if measured_at is not None and measured_at != step else ""
    text = f"step {step}   |e| = {error_norm:.3e}{at}   cond(L) = {cond:.3g}"
    return f"{text}   {extra}" if extra else text


def render_scenario(
    scenario: Scenario,
    cMo: ArrayLike,
    *,
    trajectory: Trajectory | None = None,
    feature_trails: ArrayLike | None = None,
    measurement: Measurement | None = None,
    style: RenderStyle = RenderStyle(),
    status_text: str | None = None,
    normal_trails: ArrayLike | None = None,
) -> Image:
    """:func:`render_image` of a scenario's lines at pose ``cMo`` (4, 4), with the desired conics
    of ``scenario.desired_pose`` and the trails of the features s (K, N, 2) of ``feature_trails``,
    of the normals (K, N, 3) of ``normal_trails`` or, given a trajectory, of its whole run (Fig. 3;
    whatever its sensor: :func:`trajectory_normals`)."""
    n_c, u_c = scenario.lines.in_camera(cMo)
    desired = scenario.lines.in_camera(pose_to_matrix(scenario.desired_pose))
    if feature_trails is None and normal_trails is None and trajectory is not None and len(trajectory):
        normal_trails = trajectory_normals(scenario.camera, trajectory)
    return render_image(
        scenario.camera,
        (n_c, u_c),
        style=style,
        desired=desired,
        measurement=measurement,
        feature_trails=feature_trails,
        segments_c=scenario.lines.segments_in(cMo),
        status_text=status_text,
        normal_trails=normal_trails,
    )
