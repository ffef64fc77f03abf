"""Issue 24: when and how a page gets its charts (app/plots.py), without a browser.

A page's charts are made only after the page has answered a request sent after its replay (so
they never reach it in the task that applies the replay's theme, where viser's uPlot component
remakes them and freezes a [0, 1] s zoom), always with the fixed padding (a width change then
resizes them instead of remaking them), and a page that left while the viewer pushes data does
not keep the other pages from theirs. The browser side: tests/browser/test_late_page.py.
"""

from __future__ import annotations

import types

import numpy as np
import pytest
import viser

from paraservo_viz.app.plots import PADDING, Plots, attach_when_caught_up, chart_data
from paraservo_viz.live.session import ServoSession
from paraservo_viz.scenario import Scenario


@pytest.fixture(scope="module")
def server():
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


@pytest.fixture
def plots(server):
    return Plots(server.gui, len(Scenario.paper().lines))


class FakePage:
    """A client handle: ``answer`` is what its localStorage read does (None: answers)."""

    def __init__(self, server, client_id: int, plots: Plots, answer: type[Exception] | None = None) -> None:
        self.client_id = client_id
        self.gui = server.gui
        self.charts_when_asked: dict | None = None

        def get_item(key: str, timeout: float | None = None) -> None:
            self.charts_when_asked = plots.charts(client_id)
            self.timeout = timeout
            if answer is not None:
                raise answer("no answer")

        self.local_storage = types.SimpleNamespace(get_item=get_item)


def clients(*pages):
    return types.SimpleNamespace(get_clients=lambda: {p.client_id: p for p in pages})


def test_a_page_gets_its_charts_after_answering_with_the_fixed_padding(server, plots):
    page = FakePage(server, 101, plots)
    attach_when_caught_up(page, clients(page), (plots,))
    assert page.charts_when_asked == {}  # nothing before the page answered
    charts = plots.charts(101)
    assert set(charts) == {"errors", "v", "w", "norm"}
    assert all(h.padding == PADDING for h in charts.values())
    plots.detach(page)


def test_a_page_that_does_not_answer_gets_its_charts_after_the_timeout(server, plots):
    page = FakePage(server, 102, plots, answer=TimeoutError)
    attach_when_caught_up(page, clients(page), (plots,), timeout=0.5)
    assert page.timeout == 0.5 and set(plots.charts(102)) == {"errors", "v", "w", "norm"}
    plots.detach(page)


def test_a_page_that_leaves_gets_no_charts(server, plots):
    gone = FakePage(server, 103, plots, answer=RuntimeError)  # left while the request was out
    attach_when_caught_up(gone, clients(), (plots,))
    assert plots.charts(103) == {}

    late = FakePage(server, 104, plots)  # left just after answering, as its charts were made
    seen = iter([{104: late}, {}])
    attach_when_caught_up(late, types.SimpleNamespace(get_clients=lambda: next(seen)), (plots,))
    assert plots.charts(104) == {} and 104 not in plots._clients


def test_a_page_that_just_left_does_not_keep_the_others_from_their_data(server, plots):
    session = ServoSession(Scenario.paper())
    for _ in range(3):
        session.step()
    a, b = FakePage(server, 105, plots), FakePage(server, 106, plots)
    plots.attach(a)
    plots.attach(b)
    for h in plots.charts(105).values():  # viser removes a leaving page's handles before its detach
        h.remove()
    plots.update(session)  # would raise on a's first chart before the fix, b getting nothing
    want = chart_data(session)
    assert plots.charts(105) == {}
    assert all(np.array_equal(h.data[0], want[name][0]) for name, h in plots.charts(106).items())
    plots.detach(b)
