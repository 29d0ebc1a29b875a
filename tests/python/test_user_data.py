"""A user's own arrays: (N, 7) poses, scipy Rotations, scipy's quaternion order and rotation vectors."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import qdmp
from qdmp import quat

Rotation = pytest.importorskip("scipy.spatial.transform").Rotation


@pytest.fixture(scope="module")
def demo():
    return qdmp.default_demo(samples=201)


def test_cartesian_fit_takes_poses_and_gives_poses_back(demo):
    poses = np.hstack([demo.y, demo.q])
    from_poses = qdmp.CartesianDMP(30).fit(demo.t, poses).rollout(dt=0.01)
    from_parts = qdmp.CartesianDMP(30).fit(demo.t, demo.y, demo.q).rollout(dt=0.01)
    assert np.array_equal(from_poses.poses, from_parts.poses)
    assert from_poses.poses.shape == (len(from_poses.t), 7)
    assert np.array_equal(from_poses.poses[:, :3], from_poses.y) and np.array_equal(from_poses.poses[:, 3:], from_poses.q)
    assert np.array_equal(demo.poses, poses)


def test_poses_in_scipy_order_and_several_demos_of_poses(demo):
    xyzw = np.hstack([demo.y, quat.to_scipy(demo.q)])
    a = qdmp.CartesianDMP(30).fit(demo.t, xyzw, order="xyzw").rollout(dt=0.01)
    b = qdmp.CartesianDMP(30).fit(demo.t, demo.poses).rollout(dt=0.01)
    assert np.abs(a.poses - b.poses).max() == 0.0
    several = qdmp.CartesianDMP(30).fit([demo.t, demo.t], [demo.poses, demo.poses])
    assert several.model.position.tau == pytest.approx(1.0)
    with pytest.raises(ValueError, match=r"demos\[1\].poses: must be poses of shape \(N, 7\)"):
        qdmp.CartesianDMP(30).fit([demo.t, demo.t], [demo.poses, demo.y])
    with pytest.raises(ValueError, match="poses: has 200 rows, t has 201"):
        qdmp.CartesianDMP(30).fit(demo.t, demo.poses[:200])


def test_a_scipy_rotation_is_a_quaternion_argument_everywhere(demo):
    rotations = Rotation.from_quat(quat.to_scipy(demo.q))
    goal = Rotation.from_rotvec([0.3, -0.2, 0.1]) * rotations[-1]
    goal_wxyz = quat.from_scipy(goal.as_quat())
    with_rotations = qdmp.OrientationDMP(30).fit(demo.t, rotations)
    with_arrays = qdmp.OrientationDMP(30).fit(demo.t, demo.q)
    a = with_rotations.rollout(dt=0.01, goal=goal)
    b = with_arrays.rollout(dt=0.01, goal=goal_wxyz)
    assert np.abs(a.q - b.q).max() < 1e-12  # scipy renormalises: equal to rounding
    for dmp in (with_rotations, with_arrays):
        dmp.reset(q0=rotations[0], goal=goal)
        dmp.set_goal(goal, filter_gain=10.0)
        sample = dmp.step(1e-3, q_robot=rotations[0])
        assert np.all(np.isfinite(sample.q))
    cart = qdmp.CartesianDMP(20).fit(demo.t, demo.y, rotations)
    s = cart.step(1e-3, y_robot=demo.y[0], q_robot=rotations[0])
    assert s.q.shape == (4,)
    assert np.allclose(quat.log(rotations[:3]), quat.log(demo.q[:3]), atol=1e-12)


def test_order_xyzw_reorders_raw_arrays_and_is_checked(demo):
    a = qdmp.OrientationDMP(20).fit(demo.t, quat.to_scipy(demo.q), order="xyzw")
    b = qdmp.OrientationDMP(20).fit(demo.t, demo.q)
    assert np.array_equal(a.model.weights, b.model.weights)
    g = quat.exp([0.1, 0.2, 0.3])
    assert np.array_equal(a.rollout(goal=quat.to_scipy(g), order="xyzw").q, b.rollout(goal=g).q)
    with pytest.raises(ValueError, match="order: must be 'wxyz' or 'xyzw'"):
        b.reset(goal=g, order="WXZY")
    with pytest.raises(ValueError, match=r"q0: must be one quaternion of shape \(4,\), got 2"):
        b.reset(q0=Rotation.from_quat(quat.to_scipy(demo.q[:2])))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3))
def test_rotvec_is_scipys_full_angle_convention(v):
    rotvec = np.array(v)
    q = quat.from_rotvec(rotvec)
    expected = quat.from_scipy(Rotation.from_rotvec(rotvec).as_quat())
    assert np.abs(quat.same_hemisphere(q, expected) - expected).max() < 1e-12
    back = quat.to_rotvec(q)
    assert np.abs(back - Rotation.from_quat(quat.to_scipy(q)).as_rotvec()).max() < 1e-9
    assert np.allclose(quat.from_rotvec(rotvec), quat.exp(rotvec / 2.0), atol=1e-15)


def test_the_half_angle_exp_is_not_scipys_rotvec():
    # exp([0, 0, pi/2]) turns by pi (the paper's half-angle map); from_rotvec by pi/2.
    half, full = quat.exp([0.0, 0.0, np.pi / 2]), quat.from_rotvec([0.0, 0.0, np.pi / 2])
    assert np.allclose(half, [0.0, 0.0, 0.0, 1.0], atol=1e-15)
    assert np.allclose(full, [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    assert np.allclose(quat.to_rotvec(np.stack([half, full])), [[0, 0, np.pi], [0, 0, np.pi / 2]])


def test_samples_and_dmps_say_what_they_are(demo):
    dmp = qdmp.CartesianDMP(20, formulation="ude")
    assert repr(dmp) == "CartesianDMP(n_kernels=20, alpha_z=60, beta_z=15, formulation='ude') <untrained>"
    dmp.fit(demo.t, demo.poses)
    assert repr(dmp).endswith("<trained, tau=1>")
    text = repr(dmp.step(1e-3))
    assert text.startswith("CartesianSample(t=0.001, x=") and "q=[" in text and "domega=[" in text
    assert repr(qdmp.OrientationDMP(10).fit(demo.t, demo.q).sample).startswith("OrientationSample(t=0, x=1, tau=1, q=[")
    assert repr(demo) == "Demo(201 samples of poses over 1 s)"
