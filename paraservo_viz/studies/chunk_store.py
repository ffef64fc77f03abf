"""How a sweep is cut into chunks, and the folder that keeps the finished ones.

Chunking (:func:`chunk_bounds`, :func:`auto_chunk`): the ``samples`` of each (point, seed) series
are cut into ``k = ceil(samples / chunk)`` pieces of equal size (within one run: never a lone
small tail). The automatic size gives every worker the same number of chunks, up to
:data:`CHUNKS_PER_WORKER` of them (so all have work until the end: a worker that drew quick
chunks takes the next one) as long as the pieces keep at least :data:`MIN_CHUNK` runs (the
batch's cost per run grows below that), at most :data:`MAX_CHUNK` runs (the batch's efficient size). A run's result
depends only on (point, seed, sample), so the chunking changes no bit of the table.

The folder (:class:`ChunkStore`): ``chunks/cNNNNNN.npz``, one per finished chunk, and
``manifest.json`` (the options, their hash, the chunk size, the chunks done and each chunk file's
SHA-256), each file written atomically, the chunk before the manifest that lists it. A re-run of
the same options resumes with the manifest's chunking (whatever the worker count now); a chunk
file that does not match its manifest entry (swapped, copied from another chunk or sweep,
truncated, pickled, a FIFO or a device) or that is not the chunk it stands for (each file holds its
own point, seed and samples, :data:`CHUNK_KEY`: two files swapped with their SHA-256 entries) is run
again, and :attr:`ChunkStore.notes` says so in one line. Every file is read through
:func:`~paraservo_viz.inputs.read_input` (regular files only, symlink targets checked, a size
limit, no blocking open); the manifest is parsed by :func:`~paraservo_viz.inputs.parse_json` (a key
given twice is refused).
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParaservoError
from ..inputs import MalformedJsonError, parse_json, read_input, read_npz
from ..outputs import folder_problem, shown, write_files
from ..scenario.scenario import Scenario
from ..version import __version__

MANIFEST, CHUNKS = "manifest.json", "chunks"
#: The member of a chunk file that holds its own (point, seed index, first, end sample): checked on
#: resume, so that a chunk moved to another chunk's place, with its manifest entry, is run again.
CHUNK_KEY = "chunk"
#: Bounds of the automatic chunk size [runs] and the chunks it aims at per worker.
MIN_CHUNK, MAX_CHUNK, CHUNKS_PER_WORKER = 2048, 4096, 4
#: Size limits of the files read back: the manifest, and a chunk file per run it holds.
CHUNK_FILE_BYTES = 4096, 256  # fixed part, per run


def _ceil_div(a: int, b: int) -> int:
    return -(-a // b)


def chunk_bounds(samples: int, chunk: int) -> list[tuple[int, int]]:
    """(first, end) samples of the ``ceil(samples / chunk)`` equal pieces of one series (sizes differ
    by at most one run; none larger than ``chunk``)."""
    k = _ceil_div(samples, chunk)
    return [(j * samples // k, (j + 1) * samples // k) for j in range(k)]


def auto_chunk(samples: int, series: int, workers: int) -> int:
    """The default chunk size [runs] of ``series`` series of ``samples`` runs on ``workers``: the
    most chunks per worker, up to :data:`CHUNKS_PER_WORKER`, that keep pieces of at least
    :data:`MIN_CHUNK` runs (a batch costs more per run below that: 0.47 / 0.38 / 0.32 us per
    scenario-iteration at 1024 / 2048 / 4096, ``studies/batch.py``), else one chunk per worker;
    at most :data:`MAX_CHUNK`. A single series is cut in a multiple of ``workers`` pieces."""
    k = _ceil_div(workers, series)  # too small a sweep for MIN_CHUNK: one chunk per worker
    for per in range(CHUNKS_PER_WORKER, 0, -1):
        pieces = _ceil_div(per * workers, series)
        if samples // pieces >= MIN_CHUNK:
            k = pieces
            break
    k = max(min(k, samples), _ceil_div(samples, MAX_CHUNK))
    return _ceil_div(samples, k)


def options_hash(scenario: Scenario, design: Any) -> str:
    """SHA-256 of what decides the results: the scenario, the design (not its chunking, which
    changes no result), the version."""
    text = json.dumps(
        {"scenario": scenario.to_dict(), "design": design.to_dict() | {"chunk": 0}, "version": __version__},
        sort_keys=True,
        default=repr,
    )
    return hashlib.sha256(text.encode()).hexdigest()


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _ints(value: Any) -> list[int]:
    return [v for v in value if type(v) is int] if isinstance(value, list) else []


def _span(indices: list[int]) -> str:
    shown = ", ".join(str(i) for i in indices[:8])
    return shown + (f" and {len(indices) - 8} more" if len(indices) > 8 else "")


class ChunkStore:
    """The output folder of a sweep. ``design.chunk`` 0: the chunk size is the manifest's if the
    folder holds this sweep, else left to the caller (:meth:`set_design`)."""

    def __init__(self, folder: Path, scenario: Scenario, design: Any) -> None:
        self.folder = folder
        self.scenario = scenario
        self.hash = options_hash(scenario, design)
        self.design = design
        self.done: dict[int, str] = {}  # chunk index -> SHA-256 of its file
        self.notes: list[str] = []
        self._old: dict[str, Any] | None = None
        self._read_manifest()
        self._check_chunk_folder()
        if self._old is None and design.chunk:
            self.set_design(design)

    # --- reading -----------------------------------------------------------------------------

    def _label(self, name: str) -> str:
        return f"--out {self.folder}: {name}"

    def _check_chunk_folder(self) -> None:
        """The chunks' folder is one, or can be made (not a file, a dangling link or a link loop):
        refused now, before any chunk runs, not when the first one is saved."""
        chunks = self.folder / CHUNKS
        if os.path.lexists(chunks) and (why := folder_problem(chunks)) is not None:
            raise ParaservoError(f"--out {shown(self.folder)}: {why} (a sweep keeps its chunk files in {CHUNKS}/)")

    def _read_manifest(self) -> None:
        path = self.folder / MANIFEST
        if not (path.exists() or path.is_symlink()):
            if self.folder.exists() and (not self.folder.is_dir() or any(self.folder.iterdir())):
                raise ParaservoError(f"--out {self.folder}: the folder is not empty and has no {MANIFEST}")
            return
        data = read_input(path, "manifest", self._label(MANIFEST))
        try:  # a key twice (an edited manifest: which one counts?), 5000 digits: said as such
            old = parse_json(data.decode("utf-8"), self._label(MANIFEST))
        except (UnicodeDecodeError, MalformedJsonError):
            raise ParaservoError(f"{self._label(MANIFEST)}: is not JSON (not a sweep manifest)") from None
        if not isinstance(old, dict) or old.get("options_hash") != self.hash:
            raise ParaservoError(
                f"--out {self.folder}: holds a sweep with other options ({MANIFEST}); "
                "use another folder, or the same options to resume"
            )
        chunk = old.get("design", {}).get("chunk") if isinstance(old.get("design"), dict) else None
        if type(chunk) is not int or not 1 <= chunk <= 1_000_000:
            raise ParaservoError(f"{self._label(MANIFEST)}: no valid chunk size: not a sweep manifest of this version")
        if self.design.chunk not in (0, chunk):
            raise ParaservoError(
                f"--chunk {self.design.chunk}: the sweep in --out {self.folder} is cut in chunks of {chunk} runs: "
                f"resume with --chunk {chunk} or without --chunk"
            )
        self._old = old
        self.set_design(dataclasses.replace(self.design, chunk=chunk))

    def set_design(self, design: Any) -> None:
        """The design with its chunk size fixed; checks the chunks the manifest lists as done."""
        self.design = design
        self.chunks = design.chunks()
        if self._old is None:
            return
        sums = self._old.get("sha256", {})
        sums = sums if isinstance(sums, dict) else {}
        rerun = []
        for i in sorted(set(_ints(self._old.get("done")))):
            if not 0 <= i < len(self.chunks):
                continue
            digest = sums.get(str(i))
            if not isinstance(digest, str) or self._check(i, digest) is None:
                rerun.append(i)
            else:
                self.done[i] = digest
        if rerun:
            s = "s" if len(rerun) > 1 else ""
            self.notes.append(
                f"--out {self.folder}: chunk{s} {_span(rerun)} missing or not the file{s} the manifest lists "
                "(swapped, copied, truncated or changed): run again"
            )

    def _path(self, i: int) -> Path:
        return self.folder / CHUNKS / f"c{i:06d}.npz"

    def _check(self, i: int, digest: str) -> dict[str, np.ndarray] | None:
        """Chunk i's columns if its file is a regular file, of the listed SHA-256, an NPZ without
        pickles holding its own samples and naming itself (its point, seed and samples); else None."""
        first, end = self.chunks[i][2], self.chunks[i][3]
        limit = CHUNK_FILE_BYTES[0] + CHUNK_FILE_BYTES[1] * (end - first)
        try:
            data = read_input(self._path(i), "chunk", self._label(f"chunk {i}"))
        except ParaservoError:
            return None
        if len(data) > limit or _sha256(data) != digest:
            return None
        try:
            columns = read_npz(data, self._label(f"chunk {i}"), limit)
        except ParaservoError:
            return None
        sample, own = columns.get("sample"), columns.get(CHUNK_KEY)
        if sample is None or not np.array_equal(sample, np.arange(first, end)):
            return None
        if own is None or own.dtype.kind not in "iu" or not np.array_equal(own, self.chunks[i]):
            return None  # another grid point's (or seed's) chunk of the same samples, with its checksum
        return columns

    def open(self) -> set[int]:
        """The chunks done (checked); creates nothing."""
        return set(self.done)

    def load(self, i: int) -> dict[str, np.ndarray]:
        """Chunk i's columns, checked again against its manifest entry."""
        columns = self._check(i, self.done[i])
        if columns is None:
            raise ParaservoError(f"--out {self.folder}: chunk {i} changed while the sweep ran: run the command again")
        return columns

    # --- writing -----------------------------------------------------------------------------

    def save(self, i: int, columns: dict[str, np.ndarray]) -> None:
        """Chunk i's file, then the manifest listing it with its SHA-256 (each atomically): never a
        listed chunk missing."""
        (self.folder / CHUNKS).mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        np.savez(buf, **columns, **{CHUNK_KEY: np.asarray(self.chunks[i], dtype=np.int64)})
        data = buf.getvalue()
        path = self._path(i)
        if path.is_symlink() or (path.exists() and not path.is_file()):
            path.unlink()  # a link, FIFO or device in the store's own folder: the entry is replaced, never its target
        write_files([(path, data)])
        self.done[i] = _sha256(data)
        self.write_manifest()

    def write_manifest(self) -> None:
        """The manifest, atomically; the folders this creates are removed again if it cannot be
        written (a full disk at the first one leaves no empty folder behind)."""
        new = [] if self.folder.is_dir() else [p for p in (self.folder, *self.folder.parents) if not p.exists()]
        self.folder.mkdir(parents=True, exist_ok=True)
        try:
            self._write_manifest()
        except BaseException:
            for p in new:  # innermost first; a folder that is not empty (chunks written) stays
                try:
                    p.rmdir()
                except OSError:
                    break
            raise

    def _write_manifest(self) -> None:
        done = sorted(self.done)
        meta = {
            "format": "paraservo-viz sweep manifest",
            "version": 2,
            "options_hash": self.hash,
            "package_version": __version__,
            "design": self.design.to_dict(),
            "scenario": self.scenario.to_dict(),
            "chunks": [list(c) for c in self.chunks],
            "done": done,
            "sha256": {str(i): self.done[i] for i in done},
            "complete": len(done) == len(self.chunks),
        }
        write_files([(self.folder / MANIFEST, json.dumps(meta) + "\n")], "--out")
