"""Shared fixtures of the model tests, and how pytest-xdist splits the suite."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from paraservo_viz import ParaCatadioptricCamera, Scenario

BROWSER = Path(__file__).resolve().parent / "browser"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under pytest-xdist (``-n 2 --dist loadgroup``, as scripts/test.sh runs it): every browser
    test in one group, run first, so one worker runs them one at a time with one Chromium (as
    a serial run does) while the other worker takes the rest; every other test file is a group
    of its own, so a file's module-scoped fixtures (app servers, long simulations) are made once.
    Without ``-n`` nothing changes."""
    if not hasattr(config, "workerinput"):  # a pytest-xdist worker (the controller collects nothing)
        return
    browser = [it for it in items if BROWSER in it.path.resolve().parents]
    rest = [it for it in items if BROWSER not in it.path.resolve().parents]
    for it in browser:
        it.add_marker(pytest.mark.xdist_group("browser"))
    for it in rest:
        it.add_marker(pytest.mark.xdist_group(it.path.resolve().relative_to(BROWSER.parent).as_posix()))
    items[:] = browser + rest


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def camera() -> ParaCatadioptricCamera:
    return ParaCatadioptricCamera(p=0.025)


@pytest.fixture
def paper() -> Scenario:
    return Scenario.paper()
