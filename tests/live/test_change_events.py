"""A live recording says what was changed and from which step (the target, the law, the feature
source, the camera): an export of a run whose target moved half-way no longer reads as one run to
the last target; a drag or a slider's burst is one event, and the events stay bounded."""

import numpy as np

from paraservo_viz.cli.plot import changed_of
from paraservo_viz.control import ControlLaw
from paraservo_viz.export import read_export, to_json
from paraservo_viz.imaging.figures import RunInfo
from paraservo_viz.live.session import ServoSession
from paraservo_viz.sim.recording import MAX_EVENTS, NOTE_MERGE_STEPS, Recorder


def _events(session: ServoSession, words: str) -> list[str]:
    return [e for e in session.trajectory().events if words in e]


def test_target_law_and_source_changes_are_events_of_the_recording(paper):
    s = ServoSession(paper.replace(noise_px=0.0))
    for _ in range(10):
        s.step()
    r = np.array(paper.desired_pose)
    for dz in (0.01, 0.02, 0.03):  # a drag: three moves at step 10
        s.update(desired_pose=r + [0, 0, dz, 0, 0, 0])
    for _ in range(NOTE_MERGE_STEPS + 1):
        s.step()
    s.update(desired_pose=r)
    s.update(control=ControlLaw(gain=2.0, interaction="mean", max_linear_speed=0.5))
    s.update(feature_source="image")
    targets = _events(s, "the desired pose is now")
    rot = "theta u* = (0.392699, 0.392699, 0.392699) rad"
    assert targets == [
        f"step 10: the desired pose is now t* = (0.1, 0.1, {1.1 + 0.03:.6g}) m, {rot}",
        f"step 36: the desired pose is now t* = (0.1, 0.1, 1.1) m, {rot}",
    ]
    assert _events(s, "the law is now") == ["step 36: the law is now lambda = 2 1/s, L mean, max |v| 0.5"]
    assert _events(s, "the features are now") == ["step 36: the features are now image"]


def test_the_events_stay_bounded_and_keep_the_first():
    rec = Recorder(3, 16)
    rec.events.append("step 0: the first")
    for k in range(3000):
        rec.note("target" if k % 2 else "law", k * 100, f"change {k}")
    assert len(rec.events) == MAX_EVENTS and rec.events[0] == "step 0: the first"
    assert rec.events[-1] == "step 299900: change 2999" and rec.dropped_events == 3001 - MAX_EVENTS


def test_a_run_whose_law_and_target_changed_says_so_in_its_export_and_its_figures_title(paper, tmp_path):
    """The figures' title gives the scenario's values, the ones at the run's end: a run whose
    gain or target changed says so (the app's figures and ``plot`` of its export), a Reset's
    recording no longer does."""
    s = ServoSession(paper.replace(noise_px=0.0))
    s.step()
    title = lambda tr: RunInfo.from_scenario(s.scenario, tr.stop_reason, tr.changed).title()  # noqa: E731
    assert s.trajectory().changed == () and "\n" not in title(s.trajectory())
    s.update(control=ControlLaw(gain=2.0))
    s.step()
    s.update(desired_pose=np.array(paper.desired_pose) + [0, 0, 0.01, 0, 0, 0])
    s.update(control=ControlLaw(gain=3.0))
    s.step()
    tr = s.trajectory()
    assert tr.changed == ("law", "target")
    assert title(tr).splitlines()[1] == (
        "(the law and the target changed during the run: the values at its end; see the events)"
    )
    assert "lambda = 3 1/s" in title(tr).splitlines()[0]
    path = tmp_path / "run.json"
    path.write_text(to_json(tr, s.scenario))
    meta, _ = read_export(path)
    assert meta["changed"] == ["law", "target"] and changed_of(meta) == ("law", "target")
    assert changed_of({"changed": ["camera", {"a": 1}, "sk-live-SECRET", "law", "camera"]}) == ("camera", "law")
    assert changed_of({}) == () and changed_of({"changed": "law"}) == ()  # older exports, or edited
    s.reset()
    s.step()
    assert s.trajectory().changed == ()
