"""The Cartesian DMP from Python: every capability of the single DMPs, and the
names that mean the same in Python and C++ (``model.*`` trained, the rest the
current run)."""

import copy

import numpy as np
import pytest

import qdmp
from qdmp import quat

NEW_Q = np.array([0.3635, 0.6599, -0.5918, 0.2867]) / np.linalg.norm([0.3635, 0.6599, -0.5918, 0.2867])
NEW_Y = np.array([0.6, 0.05, 0.5])


@pytest.fixture(scope="module")
def cart(demo):
    return {f: qdmp.CartesianDMP(40, formulation=f).fit(demo.t, demo.y, demo.q) for f in ("error", "ude")}


@pytest.mark.parametrize("formulation", ["error", "ude"])
@pytest.mark.parametrize("filter_gain", [0.0, 20.0])
def test_goal_change_mid_run_reaches_both_new_goals(cart, formulation, filter_gain):
    dmp = cart[formulation]
    tr = dmp.rollout(dt=1e-3, duration=3.0, goal_change=(0.4, NEW_Y, NEW_Q), filter_gain=filter_gain)
    assert np.linalg.norm(tr.y[-1] - NEW_Y) < 1e-4
    assert np.linalg.norm(quat.error(NEW_Q, tr.q[-1])) < 1e-3
    assert np.allclose(dmp.y_goal, NEW_Y) and np.allclose(np.abs(dmp.q_goal @ NEW_Q), 1.0)
    assert np.linalg.norm(dmp.model.position.goal - NEW_Y) > 0.05  # the trained goal stays


def test_a_switch_of_one_part_keeps_the_other(cart):
    dmp = cart["error"]
    base = dmp.rollout(dt=1e-3, duration=2.0)
    tr = dmp.rollout(dt=1e-3, duration=2.0, goal_change=(0.3, None, NEW_Q), filter_gain=10.0)
    assert np.abs(tr.y - base.y).max() == 0.0
    assert np.linalg.norm(quat.error(NEW_Q, tr.q[-1])) < 1e-2
    with pytest.raises(ValueError, match="goal_change: needs y_goal, q_goal or both"):
        dmp.rollout(goal_change=(0.3, None, None))
    with pytest.raises(ValueError, match=r"goal_change: must be a triple \(t_switch, y_goal, q_goal\)"):
        dmp.rollout(goal_change=(0.3, NEW_Q))


def test_set_goal_online_matches_the_rollout_switch(cart):
    dmp = cart["error"]
    ref = dmp.rollout(dt=1e-3, duration=1.5, goal_change=(0.5, NEW_Y, NEW_Q), filter_gain=15.0)
    dmp.reset()
    ys, qs = [dmp.sample.y], [dmp.sample.q]
    for k in range(1, len(ref.t)):
        if k == 501:  # the switch at t = 0.5 acts right after the sample at 0.5
            dmp.set_goal(y_goal=NEW_Y, q_goal=NEW_Q, filter_gain=15.0)
        s = dmp.step(1e-3)
        ys.append(s.y)
        qs.append(s.q)
    assert np.abs(np.array(ys) - ref.y).max() == 0.0
    assert np.abs(np.array(qs) - ref.q).max() == 0.0


def test_initial_velocities(cart):
    dmp = cart["ude"]
    tr = dmp.rollout(dt=1e-3, yd0=[0.1, 0.0, -0.2], omega0=[0.3, -0.1, 0.2])
    assert np.allclose(tr.yd[0], [0.1, 0.0, -0.2]) and np.allclose(tr.omega[0], [0.3, -0.1, 0.2])


@pytest.mark.parametrize("name", ["z_c_position", "y_c", "z_c_orientation", "e_c"])
def test_coupling_terms_of_both_parts_push_their_way(demo, name):
    moved = []
    for sign in (1.0, -1.0):
        dmp = qdmp.CartesianDMP(40).fit(demo.t, demo.y, demo.q)
        for _ in range(100):
            s = dmp.step(1e-3, **{name: [sign, 0.0, 0.0]})
        moved.append(s.y[0] if name in ("z_c_position", "y_c") else quat.error(dmp.model.orientation.goal, s.q)[0])
    assert moved[0] - moved[1] > 1e-3


@pytest.mark.parametrize("stop", ["phase", "tau"])
def test_stopping_on_the_pose_distance(demo, stop):
    free = qdmp.CartesianDMP(40).fit(demo.t, demo.y, demo.q)
    held = qdmp.CartesianDMP(40, stop=stop, stop_gain=100.0).fit(demo.t, demo.y, demo.q)
    only_q = qdmp.CartesianDMP(40, stop=stop, stop_gain=100.0, rotation_weight=0.0).fit(demo.t, demo.y, demo.q)
    y0, q0 = held.model.position.y0, held.model.orientation.q0
    for _ in range(400):
        a, b, c = free.step(1e-3), held.step(1e-3, y_robot=y0, q_robot=q0), only_q.step(1e-3, q_robot=q0)
    assert b.x > 1.5 * a.x
    assert c.x == a.x  # rotation_weight 0: the orientation does not count
    if stop == "tau":
        assert b.tau > 1.5 and a.tau == held.tau == 1.0


def test_spatial_coupling_pulls_toward_the_robot(demo):
    free = qdmp.CartesianDMP(40).fit(demo.t, demo.y, demo.q)
    coupled = qdmp.CartesianDMP(40, coupling="spatial", coupling_gain=20.0).fit(demo.t, demo.y, demo.q)
    y0, q0 = free.model.position.y0, free.model.orientation.q0
    for _ in range(400):
        a, b = free.step(1e-3, y_robot=y0, q_robot=q0), coupled.step(1e-3, y_robot=y0, q_robot=q0)
    assert np.linalg.norm(b.y - y0) < 0.5 * np.linalg.norm(a.y - y0)
    assert np.linalg.norm(quat.error(q0, b.q)) < 0.6 * np.linalg.norm(quat.error(q0, a.q))


def test_trained_and_run_values_have_distinct_names(small_demo):
    dmp = qdmp.OrientationDMP(20).fit(small_demo.t, small_demo.q)
    goal = quat.mul(quat.exp([0.1, 0.0, 0.0]), dmp.model.goal)
    dmp.reset(tau=2.0, goal=goal)
    assert dmp.tau == 2.0 and dmp.model.tau == pytest.approx(1.0)
    assert np.allclose(dmp.goal, goal) and not np.allclose(dmp.model.goal, goal)
    assert dmp.phase == 1.0 and dmp.sample.t == 0.0
    dmp.step(1e-3)
    assert dmp.phase < 1.0
    dmp.reset()
    assert dmp.tau == dmp.model.tau and np.allclose(dmp.goal, dmp.model.goal)


def test_filter_gain_zero_switches_at_once_in_python_as_in_cpp(small_demo):
    dmp = qdmp.OrientationDMP(20).fit(small_demo.t, small_demo.q)
    goal = quat.mul(quat.exp([0.1, 0.0, 0.0]), dmp.model.goal)
    dmp.set_goal(goal, filter_gain=0.0)
    assert np.allclose(dmp.goal, goal)
    dmp.reset()
    dmp.set_goal(goal, filter_gain=5.0)
    assert np.allclose(dmp.goal, dmp.model.goal)  # the filter starts at the old goal
    dmp.step(1e-3)
    assert 0 < np.linalg.norm(quat.error(goal, dmp.goal)) < np.linalg.norm(quat.error(goal, dmp.model.goal))


def test_samples_models_and_modulation_are_copies(small_demo):
    dmp = qdmp.OrientationDMP(20, stop="phase", stop_gain=5.0).fit(small_demo.t, small_demo.q)
    s0, model, mod = dmp.sample, dmp.model, dmp._core.modulation
    q_before, w_before = np.array(s0.q), np.array(model.weights)
    dmp.step(1e-3)
    dmp.set_modulation()
    dmp.fit(small_demo.t[::-1] * -1 + small_demo.t[-1], small_demo.q[::-1])
    assert np.array_equal(s0.q, q_before) and np.array_equal(model.weights, w_before)
    assert mod.stop_gain == 5.0


def test_a_failed_fit_or_set_modulation_leaves_the_dmp_as_it_was(small_demo):
    dmp = qdmp.CartesianDMP(20).fit(small_demo.t, small_demo.y, small_demo.q)
    before = dmp.rollout(dt=1e-2)
    bad_q = small_demo.q.copy()
    bad_q[3] = [5.0, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="q: row 3 is not a unit quaternion"):
        dmp.fit(small_demo.t, small_demo.y + 1.0, bad_q)
    with pytest.raises(ValueError, match="stop_gain"):
        dmp.set_modulation(stop="tau", stop_gain=-1.0)
    after = dmp.rollout(dt=1e-2)
    assert np.array_equal(before.y, after.y) and np.array_equal(before.q, after.q) and dmp.stop is None


def test_repr_says_kind_formulation_kernels_and_state(small_demo):
    dmp = qdmp.CartesianDMP(12, formulation="ude")
    assert repr(dmp).startswith("CartesianDMP(n_kernels=12") and "'ude'" in repr(dmp) and "untrained" in repr(dmp)
    dmp.fit(small_demo.t, small_demo.y, small_demo.q)
    assert "<trained, tau=1>" in repr(dmp)
    assert "PositionDMP(n_kernels=10" in repr(qdmp.PositionDMP(10))


def test_copies_are_independent(small_demo):
    dmp = qdmp.OrientationDMP(12).fit(small_demo.t, small_demo.q)
    other = copy.deepcopy(dmp._core)
    dmp._core.step(1e-3)
    assert other.sample.t == 0.0 and dmp.sample.t == pytest.approx(1e-3)


def test_a_refused_reset_mid_run_leaves_the_run_where_it_was(small_demo):
    runs = [qdmp.CartesianDMP(20).fit(small_demo.t, small_demo.y, small_demo.q) for _ in range(2)]
    for _ in range(100):
        for dmp in runs:
            dmp.step(1e-3)
    with pytest.raises(ValueError, match="q0"):
        runs[0].reset(q0=[2.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="y0"):
        runs[0].reset(y0=[0.0, np.nan, 0.0])
    refused, untouched = (dmp.step(1e-3) for dmp in runs)
    assert refused.t == untouched.t
    np.testing.assert_array_equal(refused.y, untouched.y)
    np.testing.assert_array_equal(refused.q, untouched.q)
