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
