"""Bounded, columnar recording of a servo run: what :func:`~paraservo_viz.sim.simulator.simulate`
and the app's live session keep of each step.

Rows are stored in preallocated numpy arrays (pose as cMo matrices; pose vectors are computed at
export): ``8 (28 + 3 k N)`` bytes per row for N lines of k features (368 bytes with 3 lines of
2), instead of ~8 KB for a :class:`~paraservo_viz.sim.trajectory.Step` object. The sensor's
:class:`~paraservo_viz.sensors.FeatureUnits` (k, units) travel with the recording; a live session
that changes the sensor keeps the rows while k stays (the units become "mixed", each row knows
its sensor, 1 byte more per row from then: :meth:`Recorder.set_features`). The recording keeps at most ``capacity``
rows: when it is full, every second row of the older half is dropped (the newest half stays at
full rate), so a long run keeps its whole history at a decreasing time resolution and memory stays
bounded. ``decimated`` counts the dropped rows and :attr:`Recorder.notice` says so in words; the
run's totals (steps, min rank, max cond) count every step, dropped or not.
"""

from __future__ import annotations

import math

import numpy as np

from ..control import condition_numbers
from ..core.se3 import matrix_to_pose
from ..scenario.scenario import Scenario
from ..sensors import PARACATADIOPTRIC_FEATURES, FeatureUnits, LineSensor, camera_sensor
from .trajectory import RunTotals, Step, Trajectory

#: Default capacity in rows (368 bytes per row with 3 lines of 2 features: 100k rows = 35 MB at most).
DEFAULT_CAPACITY = 100_000
#: Memory a recording may take by default [bytes]: with many lines the capacity in rows shrinks.
MEMORY_BUDGET = 64 << 20
#: Live-change notes (:meth:`Recorder.note`) of one kind this many steps apart or less are one.
NOTE_MERGE_STEPS = 25
#: A recording keeps at most this many events (the first and the latest).
MAX_EVENTS = 1000
#: What a live change of a run is (:meth:`Recorder.note`'s ``kind``), in the words the figures use.
LIVE_CHANGES = ("target", "law", "feature source", "camera")
#: cond(L) of this many steps is computed in one LAPACK call (the steps' reports wait meanwhile).
_COND_BLOCK = 256


def row_bytes(n_lines: int, n_joints: int = 0, per_line: int = 2) -> int:
    """Bytes of one recorded row with ``n_lines`` lines of ``per_line`` features (and an arm of
    ``n_joints`` joints): k, t, cMo (16), twist (6), |e|, rank, cond, gain, s, e, s* (k N each) and
    q, qdot (n each), 8 bytes each (a recording of several sensors holds 1 byte more: each row's)."""
    return 8 * (28 + 3 * per_line * n_lines + 2 * n_joints)


def default_capacity(n_lines: int, n_joints: int = 0, per_line: int = 2) -> int:
    """Rows a recording of ``n_lines`` lines keeps by default: :data:`DEFAULT_CAPACITY`, fewer
    when that would take more than :data:`MEMORY_BUDGET` (at least 1000)."""
    return int(min(DEFAULT_CAPACITY, max(1000, MEMORY_BUDGET // row_bytes(n_lines, n_joints, per_line))))


class Recorder:
    """Append-only, capacity-bounded store of :class:`Step` rows. Not thread-safe (the session locks).
    ``joint_names`` / ``joint_units``: the arm's joints (rad or m each); with them every row holds
    the step's q and qdot too. ``features``: the sensor's features (k per line, units; default the
    paper's camera)."""

    def __init__(
        self,
        n_lines: int,
        capacity: int = DEFAULT_CAPACITY,
        joint_names: tuple[str, ...] = (),
        joint_units: tuple[str, ...] = (),
        features: FeatureUnits | None = None,
        tracked: bool = False,
    ) -> None:
        if capacity < 4:
            raise ValueError("capacity must be >= 4")
        self.capacity = capacity
        self.n_lines = n_lines
        self.joint_names, self.joint_units = tuple(joint_names), tuple(joint_units)
        #: rows also hold each line's good tracker sites and fit residual [px] (feature source "tracked")
        self.tracked = bool(tracked)
        self._current = features if features is not None else PARACATADIOPTRIC_FEATURES
        self.per_line = self._current.per_line
        self.clear()

    @classmethod
    def for_scenario(
        cls, scenario: Scenario, capacity: int | None = None, sensor: LineSensor | None = None
    ) -> Recorder:
        """A recorder for a scenario's runs with ``sensor`` (its lines, its arm's joints, the
        sensor's features; default sensor: the scenario's omni camera with its ``feature_set``);
        ``capacity`` default: :func:`default_capacity`."""
        if sensor is None:
            sensor = camera_sensor("omni", scenario.camera, feature_set=scenario.feature_set)
        features = sensor.feature_units
        n_lines = len(scenario.lines)
        names: tuple[str, ...] = ()
        units: tuple[str, ...] = ()
        if scenario.robot is not None:
            robot = scenario.robot.arm.robot
            names = robot.joint_names
            units = tuple("m" if kind == "prismatic" else "rad" for kind in robot.joint_types)
        if capacity is None:
            capacity = default_capacity(n_lines, len(names), features.per_line)
        return cls(n_lines, capacity, names, units, features, sensor.feature_source == "tracked")

    @property
    def features(self) -> FeatureUnits:
        """The features of the rows (several sensors in turn: "mixed", :meth:`FeatureUnits.mixed`)."""
        return FeatureUnits.mixed(self._parts)

    def set_features(self, features: FeatureUnits, k: int) -> bool:
        """The sensor now gives ``features`` (from step ``k``): True when the rows can go on (the
        same number per line; new units are noted in :attr:`events`), False when the recording
        cannot hold them (another k per line: the caller starts a new recording)."""
        if features.per_line != self.per_line:
            return False
        self._current = features
        if not self.size:
            self._parts, self._part = [features], 0
            return True
        if features not in self._parts:
            self._parts.append(features)
            if self._kind is None:  # from now on each row says which sensor it is from
                self._kind = np.zeros(self.capacity, dtype=np.int8)
        part = self._parts.index(features)
        if part != self._part:
            self.events.append(f"step {k}: the features from here are {features.definition}")
        self._part = part
        return True

    def note(self, kind: str, k: int, text: str) -> None:
        """An event ``step k: text`` of a live change (``kind``: one of :data:`LIVE_CHANGES`, kept in
        :attr:`changed` in the order of their first change). A note of the same kind within
        :data:`NOTE_MERGE_STEPS` steps of the last event, itself such a note, replaces it (a gizmo
        drag or a slider's burst is one event: its end); the list keeps its first event and its
        last :data:`MAX_EVENTS` - 1 (memory stays bounded)."""
        if kind not in LIVE_CHANGES:
            raise ValueError(f"a live change is one of {LIVE_CHANGES}, got {kind!r}")
        self.changed.setdefault(kind)
        line = f"step {k}: {text}"
        last = self._last_note
        if last is not None and last[0] == kind and k - last[1] <= NOTE_MERGE_STEPS and last[2] == len(self.events):
            self.events[-1] = line
        else:
            self.events.append(line)
        if len(self.events) > MAX_EVENTS:
            self.dropped_events += len(self.events) - MAX_EVENTS
            del self.events[1 : len(self.events) - MAX_EVENTS + 1]
        self._last_note = (kind, k, len(self.events))

    def track_sites(self) -> None:
        """The sensor now tracks (feature source "tracked", from a live switch): the rows hold each
        line's good sites and fit residual [px] from here; the rows before have 0 sites and NaN."""
        if self.tracked:
            return
        self._flush()
        self.tracked = True
        self._good_sites = np.zeros((self.capacity, self.n_lines), dtype=np.int64)
        self._residual_px = np.full((self.capacity, self.n_lines), np.nan)

    def clear(self, tracked: bool | None = None) -> None:
        """Empty (a new recording); ``tracked``: whether its rows hold the tracker's columns (default:
        as before)."""
        if tracked is not None:
            self.tracked = bool(tracked)
        c, n2 = self.capacity, self.per_line * self.n_lines
        self._parts: list[FeatureUnits] = [self._current]
        self._part = 0
        self._kind: np.ndarray | None = None  # each row's index into _parts, once there are several
        self._k = np.zeros(c, dtype=np.int64)
        self._t = np.zeros(c)
        self._cMo = np.zeros((c, 4, 4))
        self._twist = np.zeros((c, 6))
        self._s = np.zeros((c, n2))
        self._error = np.zeros((c, n2))
        self._error_norm = np.zeros(c)
        self._rank = np.zeros(c, dtype=np.int64)
        self._cond = np.zeros(c)
        self._gain = np.zeros(c)
        self._s_star = np.zeros((c, n2))
        self._q = np.zeros((c, len(self.joint_names)))
        self._qdot = np.zeros((c, len(self.joint_names)))
        tracked = self.n_lines if self.tracked else 0
        self._good_sites = np.zeros((c, tracked), dtype=np.int64)
        self._residual_px = np.full((c, tracked), np.nan)
        self._pending: list[tuple[Step, np.ndarray, int]] = []  # rows not written yet (:meth:`_flush`)
        self.size = 0
        self.decimated = 0
        self.appended = 0
        self.min_rank: int | None = None
        self.max_cond = -math.inf
        self.events: list[str] = []
        self.dropped_events = 0  # by :meth:`note`'s bound
        self._last_note: tuple[str, int, int] | None = None  # (kind, step, len(events) after it)
        #: the kinds of the live changes noted (:meth:`note`), in the order of their first
        self.changed: dict[str, None] = {}

    def __len__(self) -> int:
        return self.size

    def _columns(self) -> tuple[np.ndarray, ...]:
        return (
            self._k,
            self._t,
            self._cMo,
            self._twist,
            self._s,
            self._error,
            self._error_norm,
            self._rank,
            self._cond,
            self._gain,
            self._s_star,
            self._q,
            self._qdot,
            self._good_sites,
            self._residual_px,
            *(() if self._kind is None else (self._kind,)),
        )

    def append(self, st: Step, s_star: np.ndarray) -> None:
        """Record one step (``s_star``: the desired features it was servoed to). The step waits,
        with up to :data:`_COND_BLOCK` others, until :meth:`_flush` writes them all at once (one
        numpy call per column and one LAPACK call for cond(L), instead of a dozen small row writes
        per step); every read of the columns flushes first."""
        if self.size == self.capacity:
            self._decimate()
        self._pending.append((st, s_star, self._part))
        self.size += 1
        self.appended += 1
        if len(self._pending) >= _COND_BLOCK:
            self._flush()

    def _flush(self) -> None:
        """Write the rows still waiting (the last ``len(_pending)`` rows), with their cond(L)
        (:func:`condition_numbers`: the same values as each report's ``cond``, many at once)."""
        pending = self._pending
        if not pending:
            return
        n = len(pending)
        rows = slice(self.size - n, self.size)
        steps = [st for st, _, _ in pending]
        controls = [st.control for st in steps]
        self._k[rows] = [st.k for st in steps]
        self._t[rows] = [st.t for st in steps]
        # np.concatenate into the (contiguous) rows: ~2x cheaper than assigning a list of arrays
        np.concatenate([st.cMo for st in steps], out=self._cMo[rows].reshape(-1, 4))
        np.concatenate([c.T for c in controls], out=self._twist[rows].reshape(-1))
        np.concatenate([st.s for st in steps], out=self._s[rows].reshape(-1))
        np.concatenate([st.error for st in steps], out=self._error[rows].reshape(-1))
        self._error_norm[rows] = [st.error_norm for st in steps]
        ranks = [int(c.pinv.rank) for c in controls]
        self._rank[rows] = ranks
        self._gain[rows] = [c.gain for c in controls]
        first = pending[0][1]
        if all(s_star is first for _, s_star, _ in pending):  # the usual case: one target for the block
            self._s_star[rows] = first
        else:
            self._s_star[rows] = [s_star for _, s_star, _ in pending]
        if self._kind is not None:
            self._kind[rows] = [part for _, _, part in pending]
        if self.joint_names:
            self._q[rows] = [st.q for st in steps]
            self._qdot[rows] = [st.qdot for st in steps]
        if self.tracked:
            for i, st in enumerate(steps, rows.start):
                m = st.measurement
                if m is not None and m.good_sites is not None and m.residual_px is not None:
                    self._good_sites[i], self._residual_px[i] = m.good_sites, m.residual_px
                else:
                    self._good_sites[i], self._residual_px[i] = 0, np.nan
        low = min(ranks)
        if self.min_rank is None or low < self.min_rank:
            self.min_rank = low
        cond = condition_numbers([c.pinv for c in controls])
        self._cond[rows] = cond
        self.max_cond = max(self.max_cond, float(np.max(cond)))
        pending.clear()

    def _decimate(self) -> None:
        self._flush()
        half = self.size // 2
        keep = np.concatenate([np.arange(0, half, 2), np.arange(half, self.size)])
        for col in self._columns():
            col[: len(keep)] = col[keep]
        self.decimated += self.size - len(keep)
        self.size = len(keep)

    @property
    def notice(self) -> str | None:
        if not self.decimated:
            return None
        return (
            f"recording full ({self.capacity} rows): {self.decimated} older samples dropped "
            "(older history kept at reduced rate)"
        )

    def series(self, name: str, last: int | None = None) -> np.ndarray:
        """A view of one recorded column: k, t, twist, s, error, error_norm, rank, cond, gain, s_star,
        q, qdot, good_sites, residual_px (tracked features), kind (each row's index into
        :attr:`features` ``.parts``, 0 with one sensor)."""
        self._flush()
        if name == "kind" and self._kind is None:
            return np.zeros(self.size if last is None else min(last, self.size), dtype=np.int8)
        col = getattr(self, f"_{name}")[: self.size]
        return col if last is None else col[-last:]

    def positions(self, max_points: int | None = None) -> np.ndarray:
        """Camera centres in the world frame (size, 3): ``-R^T t`` of each cMo [m]; at most
        ``max_points`` of them, evenly spread over the recording (first and last kept), so that
        the cost does not grow with the recording."""
        self._flush()
        n = self.size
        M = (
            self._cMo[:n]
            if max_points is None or n <= max_points
            else self._cMo[np.linspace(0, n - 1, max_points).astype(int)]
        )
        return -np.einsum("kji,kj->ki", M[:, :3, :3], M[:, :3, 3])

    def trajectory(
        self, final_pose: np.ndarray, desired_pose: np.ndarray, stop_reason: str, end_time: float | None = None
    ) -> Trajectory:
        """The recording as a :class:`Trajectory` (the export formats' input). ``end_time`` [s]:
        the time of ``final_pose`` (default: the last row's time plus the last interval)."""
        self._flush()
        n = self.size
        events = list(self.events) + ([self.notice] if self.notice else [])
        if self.dropped_events:
            events.insert(1, f"({self.dropped_events} events between the first and these were dropped)")
        if end_time is None:
            end_time = float(self._t[n - 1] + (self._t[n - 1] - self._t[n - 2] if n > 1 else 0.0)) if n else 0.0
        totals = RunTotals(
            steps=self.appended,
            time=float(end_time),
            min_rank=self.min_rank if self.min_rank is not None else 0,
            max_cond=self.max_cond if self.appended else math.nan,
            decimated=self.decimated,
        )
        return Trajectory(
            t=self._t[:n].copy(),
            pose=matrix_to_pose(self._cMo[:n]),
            twist=self._twist[:n].copy(),
            s=self._s[:n].copy(),
            error=self._error[:n].copy(),
            error_norm=self._error_norm[:n].copy(),
            rank=self._rank[:n].copy(),
            cond=self._cond[:n].copy(),
            gain=self._gain[:n].copy(),
            s_star=self._s_star[n - 1].copy() if n else np.zeros(self.per_line * self.n_lines),
            final_pose=np.asarray(final_pose, dtype=float),
            desired_pose=np.asarray(desired_pose, dtype=float),
            stop_reason=stop_reason,
            events=events,
            changed=tuple(self.changed),
            totals=totals,
            q=self._q[:n].copy() if self.joint_names else None,
            qdot=self._qdot[:n].copy() if self.joint_names else None,
            joint_names=self.joint_names,
            joint_units=self.joint_units,
            feature_units=self.features,
            feature_kind=self._kind[:n].copy() if self._kind is not None and len(self._parts) > 1 else None,
            good_sites=self._good_sites[:n].copy() if self.tracked else None,
            residual_px=self._residual_px[:n].copy() if self.tracked else None,
        )
