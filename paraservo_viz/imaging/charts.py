"""Small PNG charts drawn with OpenCV (no plotting library): basin-map heat maps and rate curves."""

from __future__ import annotations

import cv2
import numpy as np

from ..sim.basin import BasinResult

_FONT = cv2.FONT_HERSHEY_SIMPLEX
_BG = (255, 255, 255)
_INK = (30, 30, 30)
_CURVE_COLORS = ((200, 70, 40), (40, 110, 220), (40, 160, 80), (160, 60, 190), (230, 150, 20), (20, 170, 170))


def _text(img: np.ndarray, s: str, org: tuple[int, int], scale: float = 0.45, color=_INK, thickness: int = 1) -> None:
    cv2.putText(img, s, org, _FONT, scale, color, thickness, cv2.LINE_AA)


def _rate_color(rate: float) -> tuple[int, int, int]:
    """Red (0) -> yellow -> green (1); grey for no sample. RGB."""
    if not np.isfinite(rate):
        return (220, 220, 220)
    r = float(np.clip(rate, 0, 1))
    return (int(255 * min(1, 2 - 2 * r)), int(255 * min(1, 2 * r)), 60)


def heatmaps(result: BasinResult, cell: int = 44) -> np.ndarray:
    """One heat map per (camera, mode): success rate over translation (rows) x rotation (columns)."""
    cfg = result.config
    keys = list(result.runs)
    b = cfg.bins
    pw, ph = b * cell + 90, b * cell + 90
    img = np.full((ph + 40, pw * len(keys) + 20, 3), 255, np.uint8)
    _text(img, "success rate vs initial displacement (rows: translation [m], columns: rotation [deg])", (10, 22), 0.5)
    for k, key in enumerate(keys):
        grid = result.grid(key)
        x0, y0 = 20 + k * pw + 60, 60
        _text(
            img,
            f"{key[0]} / {key[1]}: {np.mean(result.runs[key]['success']) * 100:.0f}% overall",
            (x0 - 40, y0 - 12),
            0.48,
        )
        for i in range(b):
            for j in range(b):
                p1 = (x0 + j * cell, y0 + i * cell)
                cv2.rectangle(img, p1, (p1[0] + cell - 2, p1[1] + cell - 2), _rate_color(grid[i, j]), -1)
                if np.isfinite(grid[i, j]):
                    _text(img, f"{grid[i, j] * 100:.0f}", (p1[0] + 8, p1[1] + cell // 2 + 5), 0.42)
        for i in range(b + 1):
            _text(img, f"{cfg.max_translation * i / b:.2f}", (x0 - 48, y0 + i * cell + 4), 0.36)
            _text(img, f"{np.degrees(cfg.max_rotation) * i / b:.0f}", (x0 + i * cell - 8, y0 + b * cell + 16), 0.36)
    return img


def rate_curves(result: BasinResult, width: int = 900, height: int = 360) -> np.ndarray:
    """Success rate against translation and against rotation bins, one curve per (camera, mode)."""
    img = np.full((height, width, 3), 255, np.uint8)
    panels = (
        ("translation", "initial translation [m]", result.config.max_translation, 1.0),
        ("rotation", "initial rotation [deg]", np.degrees(result.config.max_rotation), np.degrees(1.0)),
    )
    pw = width // 2
    for p, (axis, label, top, scale) in enumerate(panels):
        x0, y0, w, h = p * pw + 60, 30, pw - 90, height - 90
        cv2.rectangle(img, (x0, y0), (x0 + w, y0 + h), _INK, 1)
        for v in (0.0, 0.5, 1.0):
            y = int(y0 + h - v * h)
            cv2.line(img, (x0, y), (x0 + w, y), (220, 220, 220), 1)
            _text(img, f"{v * 100:.0f}%", (x0 - 45, y + 4), 0.4)
        _text(img, label, (x0 + w // 2 - 70, y0 + h + 40), 0.45)
        _text(img, f"{top:.2f}", (x0 + w - 20, y0 + h + 18), 0.38)
        _text(img, "0", (x0 - 4, y0 + h + 18), 0.38)
        for k, key in enumerate(result.runs):
            centres, rate, _ = result.rate_by(key, axis)
            ok = np.isfinite(rate)
            pts = np.stack([x0 + centres[ok] * scale / top * w, y0 + h - rate[ok] * h], axis=1).astype(np.int32)
            color = _CURVE_COLORS[k % len(_CURVE_COLORS)]
            if len(pts) > 1:
                cv2.polylines(img, [pts], False, color, 2, cv2.LINE_AA)
            for q in pts:
                cv2.circle(img, tuple(int(v) for v in q), 3, color, -1, cv2.LINE_AA)
            if p == 0:
                _text(img, f"{key[0]} / {key[1]}", (x0 + 10, y0 + 18 + 16 * k), 0.42, color)
    return img


def write_png(img: np.ndarray, path: str) -> None:
    """Write an RGB image as PNG."""
    if not cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_RGB2BGR)):
        raise OSError(f"cannot write {path}")
