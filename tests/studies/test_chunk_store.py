"""A sweep's folder edited by hand: a manifest that gives a key twice, chunk files swapped together
with their SHA-256 entries. Neither may relabel results: the first is refused in one line, the
second's chunks are run again."""

import json

import numpy as np
import pytest

from paraservo_viz.errors import ParaservoError
from paraservo_viz.studies.sweep import MANIFEST, SweepDesign, run_sweep

#: 2 gains x 4 samples in chunks of 2: chunks 0, 1 are g = 0.5, chunks 2, 3 are g = 1 (the same samples)
DESIGN = SweepDesign(samples=4, gains=(0.5, 1.0), steps=60, chunk=2)


@pytest.fixture(scope="module")
def paper():
    from paraservo_viz import Scenario

    return Scenario.paper()


@pytest.fixture(scope="module")
def reference(paper):
    return run_sweep(paper, DESIGN)


def _same(a, b):
    assert a.table.keys() == b.table.keys()
    for k in a.table:
        assert np.array_equal(a.table[k], b.table[k], equal_nan=a.table[k].dtype.kind == "f"), k


def test_a_manifest_that_gives_a_key_twice_is_refused(paper, tmp_path):
    """json.loads keeps the last: a bogus first options_hash was resumed as if the manifest were whole."""
    out = tmp_path / "s"
    run_sweep(paper, DESIGN, None, out)
    manifest = out / MANIFEST
    text = manifest.read_text()
    manifest.write_text(text.replace('{"format"', '{"options_hash": "' + "0" * 64 + '", "format"', 1))
    with pytest.raises(ParaservoError, match=r"manifest.json: a key appears twice in one JSON object") as e:
        run_sweep(paper, DESIGN, None, out)
    assert "\n" not in str(e.value) and "000000" not in str(e.value)


def test_chunks_swapped_with_their_checksums_are_run_again(paper, reference, tmp_path):
    """Chunks 0 and 2 hold the same samples at two grid points (g = 0.5, g = 1): swapped with their
    sha256 entries, every check of a chunk's file and samples passed and the g = 0.5 rows held the
    g = 1 results. Each chunk file names its own point, seed and samples."""
    out = tmp_path / "s"
    _same(reference, run_sweep(paper, DESIGN, None, out))
    c0, c2 = out / "chunks" / "c000000.npz", out / "chunks" / "c000002.npz"
    a, b = c0.read_bytes(), c2.read_bytes()
    c0.write_bytes(b)
    c2.write_bytes(a)
    d = json.loads((out / MANIFEST).read_text())
    d["sha256"]["0"], d["sha256"]["2"] = d["sha256"]["2"], d["sha256"]["0"]
    (out / MANIFEST).write_text(json.dumps(d))
    from paraservo_viz.studies.sweep import ChunkStore

    store = ChunkStore(out, paper, DESIGN)
    assert store.open() == {1, 3}
    assert len(store.notes) == 1 and "chunks 0, 2 missing or not the files the manifest lists" in store.notes[0]
    _same(reference, run_sweep(paper, DESIGN, None, store))
    with np.load(c0) as z:
        assert z["chunk"].tolist() == list(DESIGN.chunks()[0])
