"""Cost of the eye-in-hand arm per servo iteration, next to the free camera's (issue 15).

Prints microseconds per iteration (best of several repeats, so robust to other jobs) of:
* the arm step alone for the UR5e (and the 7-joint Panda): camera pose cMw(q) and J_c(q) in one
  pass, damped least squares, velocity limits, exact integration with the position limits;
* the free camera's servo step (``Simulator.step`` on the paper's scenario, noise-free);
* the servo iteration with the arm: cMw(q) + J_c(q), the same control law at that pose
  (``Simulator.evaluate``), then the arm step; and its ratio to the free camera's (target: < 2);
the real ``Simulator.step`` of ``assets/robot_scenario.json`` (noise-free) and its ratio to the free
camera's; then the wall time of the arm servo to convergence (|e| < 1e-9) from a q0 near the desired pose.
Run: python bench/robot_step.py
"""

from __future__ import annotations

import time
import timeit
from pathlib import Path

import numpy as np

from paraservo_viz import Scenario, Simulator, load_scenario
from paraservo_viz.core.se3 import inverse, matrix_to_pose, pose_to_matrix
from paraservo_viz.robot import Arm

Q_DESIRED = np.array([0.3, -1.2, 1.5, -1.9, -1.4, 0.4])
Q_OFFSET = np.array([0.06, -0.05, 0.08, 0.05, -0.06, 0.1])
EMC = [0.0, 0.0, 0.1, 0.0, 0.0, 0.0]
ROBOT_SCENARIO = Path(__file__).resolve().parents[1] / "assets" / "robot_scenario.json"


def best_us(fn, number: int, repeat: int = 15) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def arm_for(scenario: Scenario, name: str, q_desired: np.ndarray) -> Arm:
    """The arm with its base placed so that q_desired puts the camera at the scenario's desired pose."""
    probe = Arm.load(name, eMc=EMC)
    wMc = inverse(pose_to_matrix(scenario.desired_pose))
    return Arm.load(name, eMc=EMC, base_pose=matrix_to_pose(wMc @ probe.camera_pose(q_desired)))


class ArmServo:
    """One scenario servoed through the arm; :meth:`iteration` is one full servo iteration."""

    def __init__(self, scenario: Scenario, arm: Arm, q0: np.ndarray) -> None:
        self.arm, self.q, self.dt = arm, q0.copy(), scenario.dt
        self.sim = Simulator(scenario.replace(initial_pose=matrix_to_pose(arm.camera_pose(q0))))

    def iteration(self):
        cMw, J = self.arm.camera_state(self.q)
        self.sim.cMo = cMw
        st = self.sim.evaluate()
        self.q = self.arm.servo_step(st.control.T, self.q, self.dt, J).q
        return st


def main() -> None:
    svd_us = best_us(lambda a=np.random.default_rng(0).normal(size=(6, 6)): np.linalg.svd(a), 20000)
    print(f"reference: one 6x6 SVD = {svd_us:.1f} us\n")
    paper = Scenario.paper().replace(noise_px=0.0)
    T = np.array([0.02, -0.01, 0.03, 0.05, -0.02, 0.04])
    print(f"{'arm':>6} {'joints':>7} {'arm step us':>12} {'x SVD':>6}")
    for name, q in (("ur5e", Q_DESIRED), ("panda", np.array([0.1, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5]))):
        arm = arm_for(paper, name, q)

        def arm_step(arm=arm, q=q):
            cMw, J = arm.camera_state(q)
            return arm.servo_step(T, q, paper.dt, J)

        us = best_us(arm_step, 3000)
        print(f"{name:>6} {arm.n_joints:>7} {us:>12.1f} {us / svd_us:>6.1f}")
    print()
    free = Simulator(paper)
    free_us = best_us(free.step, 2000)
    servo = ArmServo(paper, arm_for(paper, "ur5e", Q_DESIRED), Q_DESIRED + Q_OFFSET)
    arm_us = best_us(servo.iteration, 2000)
    print(f"free camera servo step (paper, noise-free): {free_us:.1f} us/iteration")
    print(f"servo iteration with the UR5e:              {arm_us:.1f} us/iteration")
    print(f"ratio arm / free camera:                    {arm_us / free_us:.2f} (target < 2)")
    robot = Simulator(load_scenario(ROBOT_SCENARIO).replace(noise_px=0.0))
    robot_us = best_us(lambda: robot.step() if robot.k < 1000 else robot.reset(), 2000)
    print(f"Simulator.step, {ROBOT_SCENARIO.name} (noise-free):  {robot_us:.1f} us/iteration")
    print(f"ratio Simulator.step arm / free camera:     {robot_us / free_us:.2f} (target < 2)\n")
    for label, make in (
        ("free camera", lambda: Simulator(paper).step),
        ("UR5e", lambda: ArmServo(paper, arm_for(paper, "ur5e", Q_DESIRED), Q_DESIRED + Q_OFFSET).iteration),
    ):
        times, steps = [], 0
        for _ in range(3):
            t0 = time.perf_counter()
            steps = run_to_convergence(make(), paper.max_steps)
            times.append(time.perf_counter() - t0)
        print(f"{label} to |e| < 1e-9: {steps} steps in {min(times):.3f} s ({min(times) / steps * 1e6:.1f} us/step)")


def run_to_convergence(iteration, max_steps: int) -> int:
    """Iterations until |e| < 1e-9 (or max_steps)."""
    for k in range(1, max_steps + 1):
        if iteration().error_norm < 1e-9:
            return k
    return max_steps


if __name__ == "__main__":
    main()
