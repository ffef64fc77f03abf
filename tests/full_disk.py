"""A full disk for tests: files opened for writing fail with ENOSPC once ``room`` bytes are written.

``io.open`` is replaced (pathlib, ``open()`` and ``os.fdopen`` all go through it), so the code
under test runs unchanged; files outside ``folder`` (when given) are not affected.
"""

from __future__ import annotations

import errno
import io
import os


class FullDisk:
    def __init__(self, monkeypatch, folder=None, room: int = 1000) -> None:
        self.real, self.folder, self.room = io.open, None if folder is None else str(folder), room
        monkeypatch.setattr(io, "open", self)

    def __call__(self, file, mode="r", *args, **kwargs):
        f = self.real(file, mode, *args, **kwargs)
        name = os.readlink(f"/proc/self/fd/{file}") if isinstance(file, int) else str(file)
        if any(c in mode for c in "wax+") and (self.folder is None or name.startswith(self.folder)):
            return _Filling(f, self.room)
        return f


class _Filling:
    """An open file whose writes fail with ENOSPC beyond ``room`` bytes."""

    def __init__(self, f, room: int) -> None:
        self._f, self._room, self.written = f, room, 0

    def write(self, data):
        self.written += len(data)
        if self.written > self._room:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return self._f.write(data)

    def __getattr__(self, name):
        return getattr(self._f, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._f.close()
