"""The panels and file formats of the run figures (:mod:`.figures`), in a module without
matplotlib: the command line lists them when it builds its parser (``plot --what``, ``--help``),
which then imports no plotting library (0.57 s of matplotlib imports on this machine)."""

from __future__ import annotations

#: The panels ``plot --what`` knows, in drawing order: key -> (title, number of axes).
PANELS: dict[str, tuple[str, int]] = {
    "errors": ("feature errors (Fig. 5)", 1),
    "velocities": ("camera velocity (Fig. 4)", 2),
    "norm": ("error norm", 1),
    "pose": ("pose error", 2),
}
#: The file formats :func:`.figures.figure_bytes` writes (the file's extension, without the dot).
FIGURE_FORMATS = ("png", "pdf", "svg")
