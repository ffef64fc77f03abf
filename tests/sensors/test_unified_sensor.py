"""The unified-camera line sensor: features, degeneracies, the noisy measurement for any xi, and
servoing the paper's scenario with it through the existing simulator."""

import numpy as np
import pytest

from paraservo_viz import ControlLaw, DegenerateGeometryError, ScenarioError, Simulator, simulate
from paraservo_viz.control import control_law
from paraservo_viz.core.features import stack_interaction
from paraservo_viz.core.lines import closest_point
from paraservo_viz.core.se3 import integrate_twist, pose_error, pose_to_matrix
from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.sensors import OmniLineSensor
from paraservo_viz.sensors.unified import UnifiedLineSensor

DISTORTION = (-0.3, 0.1, 1e-3, -5e-4)
CAMERAS = [UnifiedCamera(0.0), UnifiedCamera(0.3), UnifiedCamera(0.8), UnifiedCamera(1.0), UnifiedCamera(1.5)]
CAMERAS += [UnifiedCamera(0.8, distortion=DISTORTION)]


def _ids(c):
    return f"xi={c.xi}{'-distorted' if c.distorted else ''}"


def _front_lines(rng, count):
    """Random lines whose closest point P0 is less than 45 deg from +Z (seen by every camera here)."""
    e0 = rng.normal(size=(count, 3)) * [0.4, 0.4, 0.0] + [0.0, 0.0, 1.0]
    e0 /= np.linalg.norm(e0, axis=1, keepdims=True)
    u = rng.normal(size=(count, 3))
    u -= np.sum(u * e0, axis=1, keepdims=True) * e0
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P0 = e0 * rng.uniform(0.5, 2.0, size=(count, 1))
    return np.cross(P0, u), u


@pytest.mark.parametrize("feature_set", ["normal_ratio", "sphere"])
@pytest.mark.parametrize("camera", CAMERAS, ids=_ids)
def test_noise_free_measure_equals_features_and_noise_converges(camera, feature_set, rng):
    sensor = UnifiedLineSensor(camera, feature_set)
    n, u = _front_lines(rng, 12)
    assert sensor.usable(n, u)[0].all()
    s = sensor.features(n, u)
    assert s.shape == (12, sensor.features_per_line)
    exact = sensor.measure(n, u, 0.0, rng)
    assert exact.mask.all()
    assert np.max(np.abs(exact.s - s)) < 1e-9 * max(1.0, np.abs(s).max())
    assert np.allclose(exact.n_hat, n / np.linalg.norm(n, axis=1, keepdims=True), atol=1e-10)
    errors = []
    for noise in (1.0, 1e-2, 1e-4):
        m = sensor.measure(n, u, noise, np.random.default_rng(7), points_per_line=200)
        assert np.all(np.abs(m.pixels[m.mask] - camera.project(camera.lift(m.pixels[m.mask]))) < 1e-6)
        errors.append(np.max(np.abs(m.s - s)))
    assert errors[0] > 0 and errors[1] < 0.05 * errors[0] and errors[2] < 0.05 * errors[1]


def test_interaction_shapes_and_batch(rng):
    n, u = _front_lines(rng, 4)
    for feature_set, k in (("normal_ratio", 2), ("sphere", 3)):
        sensor = UnifiedLineSensor(UnifiedCamera(0.8), feature_set)
        nb, ub = np.stack([n, 2 * n]), np.stack([u, u])
        L = sensor.interaction(nb, ub)
        assert L.shape == (2, 4, k, 6)
        assert np.allclose(L[0], sensor.interaction(n, u))
        ok, near = sensor.usable(nb, ub)
        assert ok.shape == (2, 4) and ok.all() and not near.any()
        assert np.array_equal(sensor.error(sensor.features(n, u), 0 * sensor.features(n, u)), sensor.features(n, u))


def test_degeneracies_are_refused_in_one_line():
    cam = UnifiedCamera(0.8)
    ratio, sphere = UnifiedLineSensor(cam), UnifiedLineSensor(cam, "sphere")
    u = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.6, 0.8]])
    n = np.array([[-1.0, 0.0, -1.0], [0.0, 1.0, -1.0], [0.0, 0.0, 0.0]])  # line 3 through the viewpoint
    with pytest.raises(DegenerateGeometryError, match="line 3: passes through the viewpoint"):
        ratio.check(n, u)
    n[2] = [1.0, 0.0, 0.0]  # plane x = 0: contains the axis
    with pytest.raises(DegenerateGeometryError, match="line 3: interpretation plane contains the mirror axis"):
        ratio.check(n, u)
    assert sphere.check(n, u) == []  # h has no such singularity
    n[2] = [1.0, 0.0, 0.01]
    assert any("line 3: interpretation plane near the mirror axis" in w for w in ratio.check(n, u))
    # a line below the mirror (every point at more than field_deg from +Z) is not seen
    u_below, n_below = np.array([[0.0, 1.0, 0.0]]), np.array([[1.0, 0.0, -1.0]])
    assert np.allclose(closest_point(n_below, u_below), [[-1.0, 0.0, -1.0]])
    cam = UnifiedCamera(0.8, field_deg=80)
    for s in (UnifiedLineSensor(cam), UnifiedLineSensor(cam, "sphere")):
        assert not s.usable(n_below, u_below)[0][0]
        with pytest.raises(DegenerateGeometryError, match="line 1: has no visible image"):
            s.check(n_below, u_below)
    wide = UnifiedLineSensor(UnifiedCamera(0.8, field_deg=140))
    assert wide.check(n_below, u_below) == []
    with pytest.raises(ScenarioError, match="sensor.features: must be one of normal_ratio, sphere"):
        UnifiedLineSensor(cam, "rho_theta")
    with pytest.raises(ScenarioError, match="camera: the unified sensor needs a UnifiedCamera"):
        UnifiedLineSensor("omni")  # type: ignore[arg-type]


def test_segments_leaving_the_field(rng):
    sensor = UnifiedLineSensor(UnifiedCamera(0.8, field_deg=60))
    u = np.array([[0.0, 1.0, 0.0]])
    n = np.cross(np.array([[-1.0, 0.0, 1.0]]), u)  # a line through (-1, y, 1): 45 deg from +Z at y = 0
    near = np.array([[[-1.0, -0.2, 1.0], [-1.0, 0.2, 1.0]]])  # about 45 deg: inside the 60 deg field
    far = np.array([[[-1.0, 3.0, 1.0], [-1.0, 5.0, 1.0]]])  # about 75 deg and more: outside
    assert sensor.check(n, u, near) == []
    with pytest.raises(DegenerateGeometryError, match="no visible image"):
        sensor.check(n, u, far)
    m = sensor.measure(n, u, 0.0, rng, 20, near)
    rays = sensor.camera.lift(m.pixels[0])
    t = -rays[:, 0]  # the points of the segment on these rays: X = t ray with X_x = -1
    assert np.all(np.abs(rays[:, 1] / t) <= 0.2 + 1e-9)


def _paper(paper, **changes):
    return paper.replace(**changes)


@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_hyperbolic_camera_servos_the_paper_scenario_noise_free(paper, mode):
    sensor = UnifiedLineSensor(UnifiedCamera(0.8))
    sc = _paper(paper, noise_px=0.0, control=ControlLaw(interaction=mode))
    tr = simulate(sc, sensor=sensor)
    te, re = tr.final_pose_error
    assert tr.stop_reason.startswith("converged")
    assert te < 1e-6 and re < 1e-6 and tr.rank.min() == 6
    # s and L are those of the paper's sensor times a_p (xi does not enter): the same velocities
    omni = simulate(sc, steps=200)
    assert np.allclose(tr.pose[:200], omni.pose, rtol=0, atol=1e-12)
    assert np.allclose(tr.s[:200], omni.s * paper.camera.a_p, rtol=1e-12, atol=1e-15)


def test_hyperbolic_camera_with_one_pixel_noise(paper):
    sensor = UnifiedLineSensor(UnifiedCamera(0.8))
    sc = _paper(paper, max_steps=2000)
    tr = simulate(sc, sensor=sensor)
    te, re = tr.final_pose_error
    assert te < 2e-3 and np.degrees(re) < 0.1
    assert te > 1e-7  # the noise is really there
    assert np.array_equal(simulate(sc, sensor=sensor).pose, tr.pose)  # reproducible
    sim = Simulator(sc, sensor)
    st = sim.step()
    assert st.measurement is not None and st.measurement.mask.all()
    assert isinstance(sim.sensor, UnifiedLineSensor) and sim.fast_path is None


def _servo_sphere(sc, sensor, steps, noise_px=0.0):
    """The servo loop of the simulator for 3 features per line (Simulator stacks 2 per line)."""
    rng = np.random.default_rng(sc.seed)
    cdMo = pose_to_matrix(sc.desired_pose)
    n_d, u_d = sc.lines.in_camera(cdMo)
    s_star = sensor.features(n_d, u_d).reshape(-1)
    L_star = stack_interaction(sensor.interaction(n_d, u_d))
    cMo = pose_to_matrix(sc.initial_pose)
    for _ in range(steps):
        n, u = sc.lines.in_camera(cMo)
        sensor.check(n, u)
        s = sensor.features(n, u) if noise_px == 0 else sensor.measure(n, u, noise_px, rng).s
        out = control_law(
            sc.control, sensor.error(s.reshape(-1), s_star), stack_interaction(sensor.interaction(n, u)), L_star
        )
        cMo = integrate_twist(cMo, out.T, sc.dt)
    te, re = pose_error(cMo, cdMo)
    return float(te), float(re)


@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_sphere_features_servo(paper, mode):
    sensor = UnifiedLineSensor(UnifiedCamera(0.8), "sphere")
    sc = _paper(paper, noise_px=0.0, control=ControlLaw(interaction=mode))
    te, re = _servo_sphere(sc, sensor, 1500)
    assert te < 1e-6 and re < 1e-6


def test_sphere_features_with_one_pixel_noise(paper):
    te, re = _servo_sphere(paper, UnifiedLineSensor(UnifiedCamera(0.8), "sphere"), 1500, noise_px=1.0)
    assert te < 2e-3 and np.degrees(re) < 0.1 and te > 1e-7


def test_paracatadioptric_as_unified_measures_like_the_paper_sensor(paper, rng):
    """xi = 1 with K diag(a_p, a_p, 1): the same arcs, pixels and fit, so s_unified = a_p s_paper."""
    cam = paper.camera
    unified = UnifiedLineSensor(UnifiedCamera.from_paracatadioptric(cam))
    n, u = _front_lines(rng, 8)
    m_u = unified.measure(n, u, 0.5, np.random.default_rng(3))
    m_o = OmniLineSensor(cam).measure(n, u, 0.5, np.random.default_rng(3))
    assert np.array_equal(m_u.mask, m_o.mask)
    assert np.allclose(m_u.pixels, m_o.pixels, rtol=0, atol=1e-8)
    assert np.allclose(m_u.s, cam.a_p * m_o.s, rtol=1e-6)
