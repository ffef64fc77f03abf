"""The omnidirectional image as a figure for print (``render --style figure``): matplotlib, vector
output (PDF/SVG) or PNG, light background.

The same geometry as the live OpenCV image (:mod:`.omni`), from the same pixel polylines
(:mod:`.curves`): the mirror field between the blind centre and the rim, elevation rings labelled
in degrees (directions at elevation e above the plane Z = 0 image at metric radius
``a_p tan(pi/4 - e/2)``, eq. 3), azimuth marks, each line's visible arc, its full conic (eq. 9-11)
at the pose shown, the desired conic (dashed), the conic centres ``K (a_p^2 s, 1)`` (eq. 10, 17),
their trail over a run (Fig. 3(b)), the fitted conics and noisy points when given, a legend with
real symbols and a caption with the pose, the noise and the step.

A unified (xi) camera is drawn alike (:mod:`.curves`): rings at ``cos e/(sin e + xi)``, the
rim at ``field_deg``, the conics' own centres (none for a parabola or a straight line).
"""

from __future__ import annotations

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from numpy.typing import ArrayLike

from ..core.se3 import matrix_to_pose, pose_to_matrix
from ..core.unified import UnifiedCamera
from ..sensors import Measurement
from .curves import (
    bounded_runs,
    conic_polylines,
    elevation_radius,
    field_radii,
    line_arc_polylines,
    metric_circle,
    normal_conic_centres_px,
    trajectory_normals,
)
from .figures import RC, freeze_layout, note_below
from .style import line_colors

#: Elevations [deg] of the labelled rings (0 is the horizon).
RING_ELEVATIONS_DEG = (0.0, 30.0, 60.0)
AZIMUTH_STEP_DEG = 30.0


def _rgb(c) -> tuple[float, float, float]:
    return (c[0] / 255.0, c[1] / 255.0, c[2] / 255.0)


def _polylines(ax, runs, **kw) -> None:
    for p in runs:
        ax.plot(p[:, 0], p[:, 1], **kw)


def omni_figure(
    scenario,
    cMo: ArrayLike,
    *,
    trajectory=None,
    measurement: Measurement | None = None,
    step: int | None = None,
    title: str | None = None,
) -> Figure:
    """The image of ``scenario``'s lines at pose ``cMo`` (4, 4) with the desired conics of
    ``scenario.desired_pose``; ``trajectory`` adds the trails of its conic centres, ``measurement``
    the noisy points and fitted conics. Pixel axes (x right, y down), as the camera's image."""
    cam = scenario.camera
    w, h = cam.image_size
    cMo = np.asarray(cMo, dtype=float)
    n_c, u_c = scenario.lines.in_camera(cMo)
    n_d, _ = scenario.lines.in_camera(pose_to_matrix(scenario.desired_pose))
    N = len(n_c)
    colours = [_rgb(c) for c in line_colors(N)]
    rim, blind, _ = field_radii(cam)
    unified = isinstance(cam, UnifiedCamera)
    with mpl.rc_context(RC | {"axes.grid": False}):
        fig = Figure(figsize=(6.6, 4.9), layout="constrained")
        ax = fig.add_subplot()
        ax.set_xlim(-0.5, w - 0.5)
        ax.set_ylim(h - 0.5, -0.5)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        for side in ax.spines.values():
            side.set_visible(True)
            side.set_color("0.6")
        ax.fill(*metric_circle(cam, rim).T, color="0.96", zorder=0)
        ax.plot(*metric_circle(cam, rim).T, color="0.35", linewidth=0.9, zorder=1)
        if blind > 0:
            ax.fill(*metric_circle(cam, blind).T, color="0.8", zorder=1)
        for e in RING_ELEVATIONS_DEG:
            r = elevation_radius(cam, np.radians(e))
            if blind < r < rim:
                ax.plot(
                    *metric_circle(cam, r).T,
                    color="0.55" if e == 0 else "0.78",
                    linewidth=0.8 if e == 0 else 0.6,
                    linestyle="-" if e == 0 else ":",
                    zorder=1,
                )
                x, y = cam.metric_to_pixel(np.array([r * np.cos(-0.35), r * np.sin(-0.35)]))
                label = "0° (horizon)" if e == 0 else f"{e:+.0f}°"
                ax.text(x + 4, y - 4, label, fontsize=6.5, color="0.35", zorder=2)
        if unified:
            rim_elevation = 90.0 - cam.field_deg
        else:
            rim_elevation = np.degrees(np.pi / 2 - 2 * np.arctan(cam.rim_ratio))  # inverse of elevation_radius
        x, y = cam.metric_to_pixel(np.array([rim * np.cos(0.6), rim * np.sin(0.6)]))
        ax.text(x + 3, y + 3, f"rim {rim_elevation:+.1f}°", fontsize=6.5, color="0.35", va="top", zorder=2)
        for az in np.arange(0.0, 360.0, AZIMUTH_STEP_DEG):  # azimuth atan2(Y, X) of the direction
            d = np.array([np.cos(np.radians(az)), np.sin(np.radians(az))])
            tick = cam.metric_to_pixel(np.outer([0.96 * rim, rim], d))
            ax.plot(tick[:, 0], tick[:, 1], color="0.35", linewidth=0.8, zorder=2)
            if az % 90 == 0:
                x, y = cam.metric_to_pixel(0.91 * rim * d)
                ax.text(x, y, f"{az:.0f}°", fontsize=7, ha="center", va="center", color="0.25", zorder=2)
        bound = rim
        for i, runs in enumerate(conic_polylines(cam, n_c, bound)):
            _polylines(ax, runs, color=colours[i], linewidth=0.6, alpha=0.55, zorder=3)
        for i, runs in enumerate(conic_polylines(cam, n_d, bound)):
            _polylines(ax, runs, color=colours[i], linewidth=0.9, linestyle=(0, (4, 3)), zorder=3)
        if trajectory is not None and len(trajectory):
            centres = normal_conic_centres_px(cam, trajectory_normals(cam, trajectory))  # any sensor's features
            for i in range(N):
                _polylines(ax, bounded_runs(cam, [centres[:, i]]), color=colours[i], linewidth=0.8, alpha=0.8, zorder=4)
        for i, runs in enumerate(line_arc_polylines(cam, n_c, u_c, scenario.lines.segments_in(cMo))):
            _polylines(ax, runs, color=colours[i], linewidth=1.8, solid_capstyle="round", zorder=5)
        if measurement is not None:
            for i, runs in enumerate(conic_polylines(cam, measurement.n_hat, bound)):
                _polylines(ax, runs, color=colours[i], linewidth=0.7, linestyle=(0, (1, 1.5)), zorder=6)
            pix = np.asarray(measurement.pixels, dtype=float)
            for i in range(min(N, len(pix))):
                p = pix[i][np.isfinite(pix[i]).all(-1)]
                ax.plot(p[:, 0], p[:, 1], linestyle="none", marker=".", markersize=1.5, color=colours[i], zorder=6)
        for n, filled in ((n_d, False), (n_c, True)):
            uv = normal_conic_centres_px(cam, n)
            for i, (x, y) in enumerate(uv):
                if np.isfinite(x) and np.isfinite(y) and -20 < x < w + 20 and -20 < y < h + 20:
                    ax.plot(
                        x,
                        y,
                        marker="o",
                        markersize=4.5 if filled else 6.5,
                        zorder=7,
                        markerfacecolor=colours[i] if filled else "none",
                        markeredgecolor=colours[i] if not filled else "0.1",
                        markeredgewidth=0.8 if filled else 1.2,
                        linestyle="none",
                    )
        handles = [Line2D([], [], color=colours[i], linewidth=1.8, label=f"line {i + 1}") for i in range(min(N, 10))]
        grey = "0.3"
        handles += [
            Line2D([], [], color=grey, linewidth=0.6, alpha=0.6, label="conic at the pose shown"),
            Line2D([], [], color=grey, linewidth=0.9, linestyle=(0, (4, 3)), label="desired conic"),
            Line2D(
                [],
                [],
                color=grey,
                marker="o",
                markersize=4.5,
                markeredgecolor="0.1",
                linestyle="none",
                label="conic centre" if unified else r"conic centre $K\,(a_p^2 s, 1)$",
            ),
            Line2D(
                [],
                [],
                color=grey,
                marker="o",
                markersize=6.5,
                markerfacecolor="none",
                linestyle="none",
                label="desired centre" if unified else r"desired centre $K\,(a_p^2 s^*, 1)$",
            ),
        ]
        if trajectory is not None and len(trajectory):
            handles.append(Line2D([], [], color=grey, linewidth=0.8, label="trail of the conic centres"))
        if measurement is not None:
            handles.append(Line2D([], [], color=grey, linewidth=0.7, linestyle=(0, (1, 1.5)), label="fitted conic"))
            handles.append(Line2D([], [], color=grey, marker=".", linestyle="none", label="noisy image points"))
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False, borderaxespad=0.0)
        r = matrix_to_pose(cMo)
        pose = ", ".join(f"{v:.3f}" for v in r[:3]) + " m;  theta u = " + ", ".join(f"{v:.3f}" for v in r[3:]) + " rad"
        caption = f"camera pose cMo: t = {pose};  noise {scenario.noise_px:g} px;  azimuth atan2(Y, X)"
        if step is not None:
            caption += f";  step {step}"
        note_below(fig, caption)
        what = f"xi = {cam.xi:.4g}" if unified else f"a_p = {cam.a_p:g} m"
        kind = f"{cam.kind} image" if unified else "paracatadioptric image"
        ax.set_title(title or f"{scenario.name}: {kind} ({w}x{h} px, {what})", loc="left")
    return freeze_layout(fig)
