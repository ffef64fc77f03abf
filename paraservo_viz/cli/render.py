"""``render``: the omnidirectional image of a pose, or of a whole run (Fig. 3).

``--style live`` (default) is the app's OpenCV image (PNG or JPEG); ``--style figure`` the
matplotlib figure for print (:mod:`paraservo_viz.imaging.omni_figure`: light background,
labelled elevation rings and azimuths, legend, caption), as PDF, SVG or PNG; ``--style camera``
the camera image of the scenario's scene (:mod:`paraservo_viz.imaging.camera_image`, 8-bit grey,
``--color`` RGB), PNG or JPEG.
"""

from __future__ import annotations

import argparse
from typing import Any

from ..console import a_text_of, finite_float, option_int
from ..errors import ParaservoError
from ..outputs import check_destination, shown
from .common import (
    IMAGE_EXTENSIONS,
    add_dpi_arg,
    add_scenario_args,
    check_dpi,
    check_out,
    refuse_unused,
    scenario_from_args,
)


def register(sub: Any) -> None:
    """Add the ``render`` command to the subparsers ``sub``."""
    p = sub.add_parser("render", help="the omni image of a pose or a run (PNG, JPEG; --style figure: PDF, SVG)")
    add_scenario_args(p)
    p.add_argument("--pose", default="initial", help="initial, desired, or tx,ty,tz,tux,tuy,tuz")
    p.add_argument("--trajectory", action="store_true", help="simulate first and draw the whole run (paper Fig. 3)")
    p.add_argument("--steps", type=option_int, metavar="N", help="maximum number of iterations of the --trajectory run")
    p.add_argument(
        "--style",
        choices=STYLES,
        default="live",
        help="live: the app's image; figure: for print; camera: the camera image of the scene",
    )
    add_dpi_arg(p)
    p.add_argument("--color", action="store_true", help="--style camera: an RGB image (default: 8-bit grey)")
    p.add_argument("--out", default="omni.png", metavar="FILE.png|.jpg (live), .pdf|.svg|.png (figure)")
    p.set_defaults(func=cmd_render)


#: ``--style`` values and the files each writes.
STYLES = ("live", "figure", "camera")
FIGURE_EXTENSIONS = ("pdf", "svg", "png")


def cmd_render(args: argparse.Namespace) -> int:
    from ..core.se3 import pose_to_matrix
    from ..imaging import make_sensor
    from ..imaging.draw import encode_jpeg, encode_png
    from ..imaging.omni import render_scenario
    from ..imaging.style import FIGURE_STYLE, RenderStyle
    from ..outputs import atomic_write
    from ..scenario.scenario import check_pose
    from ..sim import simulate

    refuse_unused(args)
    check_dpi(args.dpi)
    if args.dpi is not None and args.style != "figure":
        raise ParaservoError("--dpi: only with --style figure (the live image has the camera's pixels)")
    if args.color and args.style != "camera":
        raise ParaservoError("--color: only with --style camera (the other styles have their own colours)")
    if args.trajectory and args.style == "camera":
        raise ParaservoError("--trajectory: not with --style camera (it renders one pose)")
    out = check_destination(args.out, "--out", FIGURE_EXTENSIONS if args.style == "figure" else IMAGE_EXTENSIONS)
    sc = scenario_from_args(args)
    check_out(out, args.scenario, sc)
    if args.pose == "initial":
        pose = sc.initial_pose
    elif args.pose == "desired":
        pose = sc.desired_pose
    else:
        items = args.pose.split(",")
        values = []
        for k, item in enumerate(items, 1):
            try:
                float(item)
                values.append(finite_float(item))
            except ValueError:
                raise ParaservoError(
                    f"--pose must be initial, desired or 6 comma-separated numbers; item {k} of {len(items)} is "
                    f"not a number ({a_text_of(item.strip())})"
                ) from None
            except argparse.ArgumentTypeError as exc:
                raise ParaservoError(f"--pose: item {k} of {len(items)}: {exc}") from None
        pose = check_pose(values, "--pose")
    if args.style == "camera":
        return _camera_image(sc, pose, out, args)
    traj = simulate(sc, sensor=make_sensor(sc)) if args.trajectory else None
    if args.style == "figure":
        from ..imaging.figures import figure_bytes
        from ..imaging.omni_figure import omni_figure

        fig = omni_figure(sc, pose_to_matrix(pose), trajectory=traj, step=0 if args.pose == "initial" else None)
        atomic_write(out, figure_bytes(fig, out.suffix.lower().lstrip("."), args.dpi), "--out")
        print(f"wrote {shown(args.out)} (figure)")
        return 0
    img = render_scenario(
        sc, pose_to_matrix(pose), trajectory=traj, style=FIGURE_STYLE if traj is not None else RenderStyle()
    )
    atomic_write(out, encode_png(img) if out.suffix.lower() == ".png" else encode_jpeg(img, 95), "--out")
    print(f"wrote {shown(args.out)} ({img.shape[1]}x{img.shape[0]})")
    return 0


def _camera_image(sc: Any, pose: Any, out: Any, args: argparse.Namespace) -> int:
    """``--style camera``: the scene's camera image at ``pose`` (warnings for lines on no scene edge)."""
    import sys

    from ..core.se3 import pose_to_matrix
    from ..imaging.camera_effects import encode_image
    from ..imaging.camera_image import CameraRenderer
    from ..outputs import atomic_write

    renderer = CameraRenderer(sc, color=args.color)
    for w in renderer.warnings:
        print(f"warning: {w}", file=sys.stderr)
    img = renderer.render(pose_to_matrix(pose))
    atomic_write(out, encode_image(img, out.suffix), "--out")
    kind = "RGB" if args.color else "grey"
    print(f"wrote {shown(args.out)} ({img.shape[1]}x{img.shape[0]}, camera image, {kind})")
    return 0
