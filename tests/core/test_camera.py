import numpy as np
import pytest

from paraservo_viz import ParaCatadioptricCamera, ScenarioError


def test_project_metric_closed_form(camera, rng):
    X = rng.normal(size=(500, 3)) * rng.uniform(0.1, 10, size=(500, 1))
    xy = camera.project_metric(X)
    rho = np.sqrt(X[:, 0] ** 2 + X[:, 1] ** 2 + X[:, 2] ** 2)
    for i in range(20):  # scalar reference, eq. (3): x = a_p X / (Z + rho)
        x_ref = 2 * camera.p * X[i, 0] / (X[i, 2] + rho[i])
        y_ref = 2 * camera.p * X[i, 1] / (X[i, 2] + rho[i])
        assert xy[i, 0] == pytest.approx(x_ref, rel=1e-12)
        assert xy[i, 1] == pytest.approx(y_ref, rel=1e-12)


def test_horizon_and_axis(camera):
    # Z = 0 images on the circle of radius a_p; +Z at the centre; -Z has no image.
    xy = camera.project_metric(np.array([[1.0, 0, 0], [0, 3.0, 0], [0, 0, 2.0], [0, 0, -1.0]]))
    assert np.hypot(*xy[0]) == pytest.approx(camera.a_p)
    assert np.hypot(*xy[1]) == pytest.approx(camera.a_p)
    assert np.allclose(xy[2], 0)
    assert np.all(np.isnan(xy[3]))


def test_default_K_puts_horizon_at_300px(camera):
    uv = camera.project(np.array([[1.0, 0, 0], [0, -1.0, 0]]))
    c = np.array([(camera.image_size[0] - 1) / 2, (camera.image_size[1] - 1) / 2])
    assert np.linalg.norm(uv - c, axis=1) == pytest.approx([300, 300])


def test_lift_inverts_project(camera, rng):
    X = rng.normal(size=(1000, 3)) * 3
    X = X[X[:, 2] + np.linalg.norm(X, axis=1) > 1e-3 * np.linalg.norm(X, axis=1)]
    rays = camera.lift(camera.project(X))
    assert np.max(np.abs(rays - X / np.linalg.norm(X, axis=1, keepdims=True))) < 1e-9
    assert np.allclose(np.linalg.norm(rays, axis=1), 1.0)


def test_lift_round_trip_with_general_K(rng):
    K = np.array([[310.0, 2.5, 401.0], [0.0, 290.0, 388.0], [0, 0, 1]])
    cam = ParaCatadioptricCamera(p=0.3, K=K, image_size=(640, 480))
    X = rng.normal(size=(200, 3))
    X[:, 2] = np.abs(X[:, 2])
    rays = cam.lift(cam.project(X))
    assert np.max(np.abs(rays - X / np.linalg.norm(X, axis=1, keepdims=True))) < 1e-9


@pytest.mark.parametrize(
    "kwargs, where",
    [
        ({"p": 0.0}, "camera.p"),
        ({"p": -1.0}, "camera.p"),
        ({"p": float("nan")}, "camera.p"),
        ({"K": np.zeros((3, 3))}, "camera.K"),
        ({"K": np.array([[300.0, 0, 400], [5.0, 300, 400], [0, 0, 1]])}, "camera.K"),
        ({"image_size": (0, 800)}, "camera.image_size"),
        ({"image_size": (100000, 800)}, "camera.image_size"),
    ],
)
def test_bad_camera(kwargs, where):
    with pytest.raises(ScenarioError) as exc:
        ParaCatadioptricCamera(**kwargs)
    assert exc.value.where == where
