"""Shared fixtures of the model tests."""

from __future__ import annotations

import numpy as np
import pytest

from paraservo_viz import ParaCatadioptricCamera, Scenario


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def camera() -> ParaCatadioptricCamera:
    return ParaCatadioptricCamera(p=0.025)


@pytest.fixture
def paper() -> Scenario:
    return Scenario.paper()
