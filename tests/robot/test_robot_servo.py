"""The paper's IBVS law servoing the camera through the UR5e (the integration the simulator will do).

Each iteration: cMo = cMw(q) from the arm, the scenario's control law at that pose
(``Simulator.evaluate``, the same computation as a free-camera step), qdot = J_c(q)^+ T
(damped least squares, limits), q integrated over dt."""

from __future__ import annotations

import numpy as np

from paraservo_viz import Scenario, Simulator
from paraservo_viz.core.se3 import inverse, matrix_to_pose, pose_to_matrix
from paraservo_viz.robot import Arm

Q_DESIRED = np.array([0.3, -1.2, 1.5, -1.9, -1.4, 0.4])
EMC = [0.0, 0.0, 0.1, 0.0, 0.0, 0.0]


def arm_at_the_desired_pose(scenario: Scenario) -> Arm:
    """The UR5e with its base placed so that the camera is at the scenario's desired pose for Q_DESIRED."""
    probe = Arm.load("ur5e", eMc=EMC)
    wMc_desired = inverse(pose_to_matrix(scenario.desired_pose))
    bMc = inverse(probe.camera_pose(Q_DESIRED))  # base = world for the probe
    return Arm.load("ur5e", eMc=EMC, base_pose=matrix_to_pose(wMc_desired @ inverse(bMc)))


def test_ibvs_through_the_arm_converges_to_the_desired_pose():
    paper = Scenario.paper().replace(noise_px=0.0)
    arm = arm_at_the_desired_pose(paper)
    q = Q_DESIRED + np.array([0.06, -0.05, 0.08, 0.05, -0.06, 0.1])
    sc = paper.replace(initial_pose=matrix_to_pose(arm.camera_pose(q)))
    sim = Simulator(sc)
    warnings = []
    for _ in range(sc.max_steps):
        cMw, J = arm.camera_state(q)
        sim.cMo = cMw
        st = sim.evaluate()
        if st.error_norm < 1e-9:
            break
        step = arm.servo_step(st.control.T, q, sc.dt, J)
        warnings.extend(step.warnings)
        np.testing.assert_allclose(step.velocities.qdot @ J.T, st.control.T, atol=1e-12)  # the arm follows T
        q = step.q
    assert st.error_norm < 1e-9
    assert warnings == []
    t_err, r_err = sim.pose_error()
    assert t_err < 1e-9 and r_err < 1e-9
    np.testing.assert_allclose(q, Q_DESIRED, atol=1e-8)
    np.testing.assert_allclose(arm.camera_pose(q), pose_to_matrix(paper.desired_pose), atol=1e-9)
