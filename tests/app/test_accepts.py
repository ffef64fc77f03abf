"""What a control accepts (app/accepts.py), as properties over any value a websocket can carry."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from paraservo_viz.app.accepts import Choice, Flag, Number, Press, Refusal, Text, Vector, shown
from paraservo_viz.sim.monitor import warning_kind

ANY = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=50)),
    lambda inner: st.one_of(st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=5), inner, max_size=3)),
    max_leaves=10,
)
FAST = settings(max_examples=100, derandomize=True, deadline=None)
KINDS = [
    Number(0.1, 10.0, "x"), Number(-1.0, 1.0, integer=True), Vector(3, -1000.0, 1000.0, "m"),
    Vector(3, -math.pi, math.pi, "rad", max_norm=math.pi), Choice(("omni", "perspective")), Flag(), Text(20), Press(),
]  # fmt: skip


@FAST
@given(value=ANY)
def test_a_value_is_accepted_as_what_the_control_holds_or_refused_in_one_line(value):
    for kind in KINDS:
        try:
            got = kind.check(value)
        except Refusal as r:
            assert "\n" not in r.why and len(r.why) < 300
            for s in [value] if isinstance(value, str) else []:
                assert len(s) < 3 or s not in r.why.replace(kind.describe(), "")  # a string is never quoted
            continue
        if isinstance(kind, Number):
            lo, hi = kind.bounds()
            assert isinstance(got, float | int) and not isinstance(got, bool) and lo <= got <= hi
        elif isinstance(kind, Vector):
            assert len(got) == 3 and all(math.isfinite(x) and kind.lo <= x <= kind.hi for x in got)
            assert kind.max_norm is None or math.hypot(*got) <= kind.max_norm
        elif isinstance(kind, Choice):
            assert got in kind.choices()
        elif isinstance(kind, (Flag, Press)):
            assert got is value and isinstance(got, bool)
        else:
            assert isinstance(got, str) and len(got) <= 20
        assert kind.check(got) == got  # what is accepted is accepted again as itself


def test_numbers_exponent_notation_and_refusals():
    speed = Number(0.1, 10.0, "x")
    assert speed.check("1e-1") == 0.1 and speed.check(" 2 ") == 2.0 and speed.check(3) == 3.0
    for bad, why in [
        (19, "must be in [0.1, 10] x, got 19"), (math.nan, "got nan"), (-math.inf, "got -inf"), ("1e9", "got 1e+09"),
        (True, "got true"), ("abc", "got a string of 3 characters"), ("x" * (1 << 20), "got a string of 1048576"),
        (None, "got nothing (null)"), ([4, 4, 4], "got [4, 4, 4]"), (10**400, "got an integer of 1329 bits"),
    ]:  # fmt: skip
        try:
            speed.check(bad)
        except Refusal as r:
            assert why in r.why, (bad, r.why)
        else:
            raise AssertionError(bad)
    assert shown(list(range(100))) == "a list of 100 items" and shown({"a": 1}) == "a mapping of 1 key"


def test_warnings_of_one_kind_with_other_figures_are_one_kind():
    a = warning_kind("cond(L) = 1.2e+03: L is ill-conditioned, the velocities are sensitive to noise")
    b = warning_kind("cond(L) = 87.5: L is ill-conditioned, the velocities are sensitive to noise")
    assert a == b and warning_kind("velocity saturated (scaled by 0.357)") == "velocity saturated"
    assert warning_kind("rank(L) = 5 < 6: x") != a
    assert warning_kind("joint velocities scaled by 0.0241 (j at its limit 1 rad/s)") == warning_kind(
        "joint velocities scaled by 0.5 (k at its limit 2 rad/s)"
    )
    assert warning_kind("line 2: x = 0.1") != warning_kind("line 3: x = 0.2")  # the run's events: per line
    assert warning_kind("line 2: x = 0.1", per_line=False) == warning_kind("line 3: x = 0.2", per_line=False)
    assert warning_kind("wrist singularity q5 = 0") == "wrist singularity q5 = #"  # a name's digits kept
