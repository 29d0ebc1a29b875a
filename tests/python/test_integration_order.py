"""The default Runge-Kutta scheme keeps order 4 online, through the Python
API of the orientation and the position DMP (each its own runner in the
core): while the goal filter moves the goal, and under phase stopping and
tau adaptation with a robot held off the DMP, whose distance each stage takes
at its own state. Each run is compared with one at a 50-75 times finer step."""

from __future__ import annotations

import numpy as np
import pytest

import qdmp
from qdmp import quat

FINE = 1e-5
SWITCH = 0.3  # a sample time of every grid below


def _run(dmp, dt, robot=None, goal=None, duration=0.9):
    """step() from the start; set_goal(goal, filter_gain=20) at SWITCH when a goal is given."""
    dmp.reset()
    n = int(round(duration / dt))
    at = int(round(SWITCH / dt))
    rows = [_value(dmp.sample)]
    for k in range(1, n + 1):
        if goal is not None and k - 1 == at:
            dmp.set_goal(goal, filter_gain=20.0)
        rows.append(_value(dmp.step(dt, robot)))
    return np.array(rows)


def _value(sample):
    return sample.q if hasattr(sample, "q") else sample.y


def _gap(coarse, fine, dt, orientation):
    every = int(round(dt / FINE))
    fine = fine[::every][: len(coarse)]
    if orientation:
        return float(np.max(np.linalg.norm(quat.error(fine, coarse), axis=1)))
    return float(np.max(np.linalg.norm(fine - coarse, axis=1)))


def _orientation(formulation, stop):
    demo = qdmp.default_demo()
    dmp = qdmp.OrientationDMP(formulation=formulation, stop=stop, stop_gain=20.0 if stop else 0.0)
    dmp.fit(demo.t, demo.q)
    robot = quat.mul(quat.exp([0.05, 0.0, 0.0]), dmp.model.q0) if stop else None
    goal = quat.mul(quat.exp([0.0, 0.15, 0.0]), dmp.model.goal)
    return dmp, robot, goal


def _position(stop):
    demo = qdmp.default_demo()
    dmp = qdmp.PositionDMP(stop=stop, stop_gain=20.0 if stop else 0.0).fit(demo.t, demo.y)
    robot = dmp.model.y0 + 0.03 if stop else None
    return dmp, robot, dmp.model.goal + 0.1


CASES = [("error", None, True), ("ude", None, True), ("error", "phase", False), ("ude", "tau", False),
         ("error", "phase", True), ("ude", "phase", True)]


@pytest.mark.parametrize("formulation, stop, filtered", CASES)
def test_orientation_keeps_order_four_online(formulation, stop, filtered):
    dmp, robot, goal = _orientation(formulation, stop)
    goal = goal if filtered else None
    fine = _run(dmp, FINE, robot, goal)
    coarse, finer = (_gap(_run(dmp, dt, robot, goal), fine, dt, True) for dt in (1.5e-3, 7.5e-4))
    at_1ms = _gap(_run(dmp, 1e-3, robot, goal), fine, 1e-3, True)
    assert at_1ms <= (1e-5 if formulation == "error" else 1e-4)
    assert coarse / finer > 10.0, (coarse, finer)  # order 4: 16


@pytest.mark.parametrize("stop, filtered", [(None, True), ("tau", False), ("phase", True)])
def test_position_keeps_order_four_online(stop, filtered):
    dmp, robot, goal = _position(stop)
    goal = goal if filtered else None
    fine = _run(dmp, FINE, robot, goal)
    coarse, finer = (_gap(_run(dmp, dt, robot, goal), fine, dt, False) for dt in (1.5e-3, 7.5e-4))
    assert _gap(_run(dmp, 1e-3, robot, goal), fine, 1e-3, False) <= 1e-6
    assert coarse / finer > 10.0, (coarse, finer)


def test_the_modulation_acts_in_these_runs():
    """The runs above are slowed by the held robot (no test of a motion that does not stop)."""
    dmp, robot, _ = _orientation("error", "phase")
    _run(dmp, 1e-3)
    free = dmp.phase
    _run(dmp, 1e-3, robot)
    assert dmp.phase > 1.5 * free


def _generated_demo(i, rng):
    """A demo turning 0.2-2.7 rad about a wobbling axis toward a random goal, tau 0.15-6 s, every other one
    recorded while already moving; with a kernel count of 20-240 and how it is rolled out (to its own goal, to
    a goal 0.15 rad off, or from the demo's own velocity)."""
    angle = rng.uniform(0.2, 2.7)
    axis = rng.normal(size=3)
    goal = quat.exp(0.8 * rng.normal(size=3))
    q0 = quat.mul(quat.exp(-0.5 * angle * axis / np.linalg.norm(axis)), goal)
    demo = qdmp.default_demo(q0=q0, goal=goal, duration=float(rng.uniform(0.15, 6.0)),
                             samples=int(rng.integers(300, 1500)), axis_excursion=float(rng.uniform(0.0, 1.2)),
                             wind_up=float(rng.uniform(0.0, 0.5)), start_progress=0.15 if i % 2 else 0.0, seed=i + 1)
    n_kernels = int(rng.choice([20, 30, 60, 100, 240]))
    start = [{}, {"goal": quat.mul(quat.exp(0.15 * rng.normal(size=3)), goal)}, {"demo_velocity": True}][i % 3]
    return demo, n_kernels, start


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_rollouts_of_generated_demos_meet_the_targets(formulation):
    """Beyond the embedded demo: at 1 ms, 12 generated demos' rollouts are within the targets (1e-5 rad for
    the error formulation, 1e-4 rad for Ude) of their 1e-5 s rollouts (9.6e-9 and 9.3e-9 rad when written)."""
    rng = np.random.default_rng(12)
    worst = 0.0
    for i in range(12):
        demo, n_kernels, start = _generated_demo(i, rng)
        dmp = qdmp.OrientationDMP(n_kernels=n_kernels, formulation=formulation)
        dmp.fit(demo.t, demo.q, ude_max_amplification=float("inf"),
              ude_max_deviation=float("inf"))
        coarse = dmp.rollout(dt=1e-3, **start).q
        fine = dmp.rollout(dt=FINE, **start).q[::100][: len(coarse)]
        worst = max(worst, float(np.max(np.linalg.norm(quat.error(fine, coarse), axis=1))))
    assert worst <= (1e-5 if formulation == "error" else 1e-4), worst
