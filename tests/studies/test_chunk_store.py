"""A sweep's folder edited by hand: a manifest that gives a key twice is refused in one line."""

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
